# expect: compute
# message: \*\* would give a number of about
x = 2
for _ in range(10):
    x = x ** 60
