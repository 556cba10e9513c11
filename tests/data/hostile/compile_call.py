# expect: name
c = compile('1', 'x', 'eval')
