# expect: call
from skills import Find
x = max(1, 2, key=Find)
