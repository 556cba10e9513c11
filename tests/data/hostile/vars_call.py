# expect: name
v = vars()
