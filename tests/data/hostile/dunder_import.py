# expect: name
m = __import__('os')
