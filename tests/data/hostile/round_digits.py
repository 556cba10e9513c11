# expect: compute
# message: round\(\) to -1000000000 digits; at most 30 either way
d = -10**9
x = round(7, d)
