# expect: expression
print(n := 10)
