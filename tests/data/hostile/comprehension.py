# expect: expression
x = [y for y in range(10)]
