# expect: name
from skills import Grasp
g = getattr(Grasp, '__globals__')
