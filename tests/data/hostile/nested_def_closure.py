# expect: statement
def outer():
    secret = 1

    def inner():
        return secret

    return inner
