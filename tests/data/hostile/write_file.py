# expect: name
f = open('TARGET_FILE', 'w')
print('overwritten', file=f)
