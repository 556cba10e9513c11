# expect: size
x = 10 ** 100000
