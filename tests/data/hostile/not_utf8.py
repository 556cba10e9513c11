# expect: syntax
x = 'ÿþ'
