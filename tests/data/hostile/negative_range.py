# expect: range
for _ in range(-10**12, 0):
    pass
