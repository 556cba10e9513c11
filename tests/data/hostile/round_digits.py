# expect: runtime-error
# message: round\(\) takes at most 30 digits
d = -10**9
x = round(7, d)
