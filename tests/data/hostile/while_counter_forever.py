# expect: compute
# message: 100000 loop iterations
n = 1
while n > 0:
    n += 1
