# expect: compute
# message: string formatting with % is not allowed
spec = '%0999999999d'
x = spec % 1
