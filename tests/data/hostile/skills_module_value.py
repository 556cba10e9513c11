# expect: name
import skills
leak = skills
