# expect: name
g = globals()
