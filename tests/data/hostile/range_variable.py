# expect: runtime-error
# message: range\(\) of 1000000000 numbers
n = 10**9
x = max(range(n))
