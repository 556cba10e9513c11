"""Errors of the robot layer, under the package's one root ``ChainOfModalityError``."""

from __future__ import annotations

from chain_of_modality.errors import ChainOfModalityError


class RobotError(ChainOfModalityError):
    """A skill cannot be carried out on the robot; the message says why and what would work."""


class UnknownArmError(RobotError):
    """An arm name is not one of the robot's; the message lists the valid arms."""


class UnreachableTargetError(RobotError):
    """A target lies outside an arm's reach; the message gives the distance and the reach."""


class SimulationDivergedError(RobotError):
    """The physics became invalid (NaN state or a MuJoCo warning); the message names the warning."""


class UnknownObjectError(RobotError):
    """A name is not one of the scene's objects (nor an alias of one); the message lists the names."""


class ObjectNotVisibleError(RobotError):
    """``Find`` sees no pixel of the object from the robot's camera; the message says which camera."""


class SkillArgumentError(RobotError):
    """A skill's argument is of the wrong kind or out of range; the message gives the valid values."""
