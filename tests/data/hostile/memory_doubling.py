# expect: memory
x = 'ab'
for _ in range(64):
    x = x + x
