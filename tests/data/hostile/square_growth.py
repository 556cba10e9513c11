# expect: compute
# message: stopped by the compute budget
x = 10**11
for _ in range(40):
    x = x * x
