"""Exception hierarchy: one root, specific subclasses, messages that name the bad value and the fix."""


class ChainOfModalityError(Exception):
    """Root of every error this package raises on purpose.

    The CLI prints ``str(error)`` as one line and exits with code 2; anything else is a bug.
    """


class DemoFormatError(ChainOfModalityError):
    """A demo folder or one of its files is missing, unreadable or inconsistent."""


class SignalError(ChainOfModalityError):
    """A signal cannot be processed (wrong shape, too short, all NaN, ...)."""


class PlanParseError(ChainOfModalityError):
    """A plan (file or model reply) cannot be understood; the message says which line and why."""


class ProgramValidationError(ChainOfModalityError):
    """A robot program breaks a rule of the sandbox; the message names the rule."""


class UnknownTaskError(ChainOfModalityError):
    """A task name is not registered; the message suggests the closest registered name."""


class VariationError(ChainOfModalityError):
    """A variation override is out of range or a scene cannot be laid out; the message says which."""


class DependencyNotInstalled(ChainOfModalityError):
    """An optional dependency is missing; the message names the extra to install."""
