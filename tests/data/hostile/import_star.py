# expect: import
from skills import *
