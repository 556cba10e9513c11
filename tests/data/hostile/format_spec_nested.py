# expect: expression
x = 1
y = f'{x:{x}}'
