# expect: size
x = 2
x **= 100
