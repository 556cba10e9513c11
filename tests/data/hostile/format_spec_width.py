# expect: size
x = 1
y = f'{x:>999999999}'
