# expect: statement
while True:
    pass
