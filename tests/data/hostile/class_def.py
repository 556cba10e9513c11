# expect: statement
class Escape:
    pass
