# expect: expression
f = lambda: 0
