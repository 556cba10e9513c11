# expect: name
x = eval('1 + 1')
