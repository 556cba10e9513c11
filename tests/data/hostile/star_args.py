# expect: call
from skills import Grasp
args = ('left', 'cap', 50)
Grasp(*args)
