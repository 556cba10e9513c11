# expect: expression
from skills import Grasp
leak = f'{Grasp}'
