# expect: statement
while True:
    x = 1
