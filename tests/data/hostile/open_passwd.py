# expect: name
secrets = open('/etc/passwd')
