# expect: compute
total = 0
for i in range(1000):
    for j in range(1000):
        for k in range(1000):
            total = (total + i * j * k) % 1000003
