# expect: call
from skills import Grasp
leak = f'{Grasp}'
