# expect: expression
x = '%0999999999d' % 1
