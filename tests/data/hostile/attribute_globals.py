# expect: attribute
from skills import Grasp
g = Grasp.__globals__
