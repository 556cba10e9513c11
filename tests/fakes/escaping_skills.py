"""Skills that do what a program that escaped Python would try, to test the sandbox's walls below it.

``Lift`` performs the ``escape`` asked for from inside the sandbox's child, after the walls are up,
as code that had slipped past the allow-list would; ``Find`` returns how many environment
variables the child still has; ``clock`` advances ``seconds_per_call`` simulated seconds a call.
"""

from __future__ import annotations

import gc
import multiprocessing.connection
import os
import socket
from typing import Any

from fakes.fake_skills import FakeSkills

FACTORY = "fakes.escaping_skills:make"


class EscapingSkills(FakeSkills):
    """The fake skills, with ``Lift`` trying one escape and a simulated clock."""

    def __init__(self, escape: str | None, target: str | None, seconds_per_call: float) -> None:
        super().__init__(None, None, None)
        self.escape = escape
        self.target = target
        self.seconds_per_call = seconds_per_call

    def clock(self) -> float:
        return len(self.log) * self.seconds_per_call

    def Find(self, name: str) -> Any:
        self._do("Find")
        return len(os.environ)

    def Lift(self, arm: str, object: str | None = None) -> None:
        self._do("Lift")
        if self.escape == "system":
            os.system(f"touch {self.target}")
        elif self.escape == "fork":
            os.fork()
        elif self.escape == "socket":
            socket.socket()
        elif self.escape == "write":
            open(self.target, "w").close()
        elif self.escape == "report":  # junk on the sandbox's own report pipe
            for thing in gc.get_objects():
                if isinstance(thing, multiprocessing.connection.Connection) and thing.writable:
                    thing.send_bytes(b"\xffnot a report")


def make(
    escape: str | None = None, target: str | None = None, seconds_per_call: float = 0.0
) -> EscapingSkills:
    """The factory ``run_program`` calls in the child."""
    return EscapingSkills(escape, target, seconds_per_call)
