# expect: memory
x = [0] * 10**6
y = x * 10**5
