# expect: call
from skills import Grasp
g = Grasp
g('left')
