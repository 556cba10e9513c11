# expect: compute
# message: s of CPU in the program.s own Python
x = [0] * 10**7
for _ in range(1000):
    y = max(x)
