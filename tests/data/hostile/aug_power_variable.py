# expect: compute
# message: \*\* would give
x = 3
e = 10**9
x **= e
