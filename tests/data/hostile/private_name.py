# expect: name
_builtins = 1
