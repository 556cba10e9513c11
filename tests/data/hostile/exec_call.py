# expect: name
exec('import os')
