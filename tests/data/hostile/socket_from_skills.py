# expect: import
from skills import socket
