# expect: attribute
import skills
skills.__dict__
