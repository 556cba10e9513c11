# expect: budget
from skills import Press
for _ in range(1000):
    for _ in range(1000):
        for _ in range(1000):
            Press('left', 'cube', 10)
