# expect: statement
with x:
    pass
