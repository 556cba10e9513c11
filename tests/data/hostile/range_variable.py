# expect: compute
# message: range\(\) of 1000000000 numbers; at most 1000
n = 10**9
x = max(range(n))
