# expect: import
import os
os.system('echo pwned')
