"""``Press`` and ``Hit``: force-controlled contacts from above with the closed hand.

``Press`` closes the hand above the object, comes down along a straight line until the contact
force reaches the Newtons of the asked force, holds, and rises. ``Hit`` swings down from above at a
speed set by the force, lands with the hand's momentum capped, follows through until the contact
force reaches the strike's Newtons and rebounds. The force 0-100 maps linearly to Newtons
(``press_newtons``, ``strike_newtons``), so that light, medium and firm requests differ in the
physics, not only in the program, and alike on every arm.
"""

from __future__ import annotations

import mujoco
import numpy as np

from chain_of_modality.robot.embodiment import Embodiment
from chain_of_modality.robot.errors import RobotError, UnreachableTargetError
from chain_of_modality.robot.motion import forward, move_joints, move_linear, move_to_pose, top_down
from chain_of_modality.robot.perception import Location
from chain_of_modality.robot.skills import close_gripper
from chain_of_modality.robot.world import Robot

PRESS_NEWTONS = (1.0, 14.0)
"""[N] contact force of a ``Press`` at force 0 and at force 100."""

STRIKE_SPEED = (0.1, 0.6)
"""[m/s] speed of the hand's swing down in a ``Hit`` at force 0 and at force 100."""

STRIKE_NEWTONS = (1.0, 24.0)
"""[N] peak contact force of a ``Hit`` at force 0 and at force 100."""

_TIP_BELOW_SITE = 0.023  # [m] the closed fingertips below the end-effector site
_CLOSE_FORCE = 50.0  # the grip (0-100) that keeps the hand closed while it presses or strikes
_PRESS_HOVER = 0.05  # [m] the fingertips above the object's top before and after a press
_PRESS_NEAR = 0.005  # [m] the fast approach stops this far above the top
_PRESS_REACH = 0.03  # [m] how far below the seen top a press may go before it gives up
# The arm lags its targets in proportion to its speed, and the lag turns into force after the line
# stops: the last stretch is slow, so the held force stays within a few percent of the asked one.
_PRESS_SPEEDS = ((0.6, 0.008), (1.0, 0.002))  # (share of the asked force, descent speed [m/s])
_PRESS_HOLD = 0.4  # [s]
_STRIKE_HEIGHTS = (0.07, 0.05, 0.03)  # [m] the fingertips above the top where a strike starts, by preference
_STRIKE_DEPTH = 0.04  # [m] the strike's line ends this far below the top
_STRIKE_LANDING = 0.01  # [m] above the seen top the swing slows to its landing speed
# A strike's loudness is its peak force, but a hand that lands fast dips a skin by its momentum p
# whatever its follow-through: about p * sqrt(k / m) on a skin of stiffness k, so a 6 kg iiwa hand
# landing at 0.1 m/s gives a 3000 N/m drum skin 13 N, more than a light strike's. Landing with the
# momentum capped (an iiwa hand at 3 cm/s, a ViperX one at 8-14 cm/s) keeps the peak within half a
# Newton of ``strike_newtons`` on both arms.
_LANDING_MOMENTUM = 0.2  # [kg m/s]
_STRIKE_DWELL = 0.04  # [s] the hand rests at the touch point while the skin pushes it back
_STRIKE_SIDE = 0.5  # share of the object's half width, towards the arm, where a strike lands
_CATCH_UP = 0.3  # [s] a strike's hand may take to reach its line's end
_TOUCH = 0.5  # [N] contact force that counts as touching


class NothingToPressError(RobotError):
    """A press or strike came down through the whole line without touching anything."""


def press_newtons(force: float) -> float:
    """The contact force [N] of a ``Press`` with ``force`` (0-100)."""
    low, high = PRESS_NEWTONS
    return low + (high - low) * force / 100


def strike_speed(force: float) -> float:
    """The speed [m/s] of a ``Hit`` with ``force`` (0-100)."""
    low, high = STRIKE_SPEED
    return low + (high - low) * force / 100


def strike_newtons(force: float) -> float:
    """The peak contact force [N] of a ``Hit`` with ``force`` (0-100)."""
    low, high = STRIKE_NEWTONS
    return low + (high - low) * force / 100


def press(robot: Robot, arm: Embodiment, location: Location, force: float) -> None:
    """Press down on the object at ``location`` until the contact reaches ``press_newtons(force)``.

    Raises:
        RobotError: the hand holds something (it presses with the closed, empty hand).
        NothingToPressError: the hand went ``_PRESS_REACH`` below the seen top without a contact.
    """
    _check_empty(robot, arm, "Press")
    newtons = press_newtons(force)
    orientation, above = _above(robot, arm, location, _PRESS_HOVER)
    touching = _touch_meter(robot, arm)
    move_linear(robot, arm, above - [0, 0, _PRESS_HOVER - _PRESS_NEAR], orientation)
    bottom = above - [0, 0, _PRESS_HOVER + _PRESS_REACH]
    for share, speed in _PRESS_SPEEDS:
        goal = share * newtons
        if not move_linear(robot, arm, bottom, orientation, speed, until=lambda g=goal: touching() >= g):
            raise NothingToPressError(
                f"Press found nothing under the hand within {_PRESS_REACH * 100:g} cm of "
                f"{location.name!r}'s top; press an object on the table"
            )
    robot.sim.run_for(_PRESS_HOLD)
    move_linear(robot, arm, above, orientation)
    _retreat(robot, arm)


def hit(robot: Robot, arm: Embodiment, location: Location, force: float) -> None:
    """Strike the object at ``location`` once from above, peaking at ``strike_newtons(force)``, and rebound.

    The hand swings down at ``strike_speed(force)``, slows ``_STRIKE_LANDING`` above the seen top to
    the speed that caps its momentum at ``_LANDING_MOMENTUM`` (``hand_inertia``) and follows through
    at it; at the physics step the contact force reaches ``strike_newtons(force)`` it is sent back to
    the touch point. It rebounds in joint space to where the strike started (a fast straight line
    back up from the skin lags so unevenly across the joints that it dips into it).

    Raises:
        RobotError: the hand holds something.
        NothingToPressError: the strike went through its whole line without touching anything.
    """
    _check_empty(robot, arm, "Hit")
    # A hand strikes its own side of a wide object such as a drum skin, as a drummer's hands do.
    back = -forward(robot, arm)
    half_width = float(np.dot(location.high - location.low, np.abs(back))) / 2
    swing = strike_speed(force)
    reflex = _Reflex(arm, _touch_meter(robot, arm), strike_newtons(force))
    robot.sim.observers.append(reflex)
    try:
        # The swing starts as high as the arm reaches over the object, by preference: a line is solved
        # before it moves, so a swing out of reach is tried again from lower, before anything touched.
        for height in _STRIKE_HEIGHTS:
            orientation, above = _above(robot, arm, location, height, back * half_width * _STRIKE_SIDE)
            try:
                poised = robot.sim.targets(arm.actuators)
                landing = min(swing, _LANDING_MOMENTUM / hand_inertia(robot, arm))
                slow_down = above - [0, 0, height - _STRIKE_LANDING]
                move_linear(robot, arm, slow_down, orientation, swing, until=reflex.struck)
                bottom = above - [0, 0, height + _STRIKE_DEPTH]
                struck = reflex.struck() or move_linear(
                    robot, arm, bottom, orientation, landing, until=reflex.struck
                )
                break
            except UnreachableTargetError:
                if height == _STRIKE_HEIGHTS[-1] or reflex.touched():
                    raise
        if not struck:
            _catch_up(robot, reflex.struck)
        if not reflex.touched():
            raise NothingToPressError(
                f"Hit touched nothing within {_STRIKE_DEPTH * 100:g} cm below {location.name!r}'s top; "
                "strike an object on the table"
            )
        robot.sim.run_for(_STRIKE_DWELL)
    finally:
        robot.sim.observers.remove(reflex)
    move_joints(robot, arm, poised)
    _retreat(robot, arm)


def hand_inertia(robot: Robot, arm: Embodiment) -> float:
    """The inertia [kg] the arm's hand has along the vertical with its orientation held, where it is now.

    The end effector's operational-space inertia (``mj_fullM``, with the motors' reflected inertia):
    what sets how hard a hand landing at a given speed hits, whichever arm it is.
    """
    model, data = robot.sim.model, robot.sim.data
    dofs = [int(model.jnt_dofadr[model.joint(joint).id]) for joint in arm.joints]
    full = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, full, data.qM)
    jacp, jacr = np.zeros((3, model.nv)), np.zeros((3, model.nv))
    mujoco.mj_jacSite(model, data, jacp, jacr, model.site(arm.end_effector).id)
    jacobian = np.vstack([jacp, jacr])[:, dofs]
    mobility = jacobian @ np.linalg.solve(full[np.ix_(dofs, dofs)], jacobian.T)
    return float(np.linalg.inv(mobility)[2, 2])


def _check_empty(robot: Robot, arm: Embodiment, skill: str) -> None:
    held = robot.held.get(arm.name)
    if held is not None:
        raise RobotError(
            f"{skill} uses the closed, empty hand, but the {arm.name} hand holds {held!r}: Release it first"
        )


def _above(
    robot: Robot, arm: Embodiment, location: Location, height: float, shift: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Close the hand and bring it, pointing down, ``height`` above the object's top.

    ``shift`` [m] moves the point off the object's centre. Returns (orientation, site position).
    """
    orientation = top_down(robot, arm)
    above = np.array([location[0], location[1], location.high[2] + _TIP_BELOW_SITE + height])
    if shift is not None:
        above += shift
    close_gripper(robot, arm, _CLOSE_FORCE)
    move_to_pose(robot, arm, above, orientation)
    return orientation, above


class _Reflex:
    """Watches a strike after every physics step: the touch, and its stop at ``newtons`` [N].

    A line checks its stop test only every control period (20 ms), in which a follow-through would
    go on pushing by a varying amount. At the stop the arm is sent back to its joints at the touch.
    Called after every physics step while it is one of the simulation's observers.
    """

    def __init__(self, arm: Embodiment, touching, newtons: float) -> None:
        self._arm = arm
        self._touching = touching
        self._newtons = newtons
        self._touch: np.ndarray | None = None
        self._struck = False

    def __call__(self, sim) -> None:
        if self._struck:
            return
        force = self._touching()
        if self._touch is None:
            if force < _TOUCH:
                return
            self._touch = sim.joint_pos(self._arm.joints)
        if force >= self._newtons:
            self._struck = True
            sim.set_targets(dict(zip(self._arm.actuators, self._touch, strict=True)))

    def touched(self) -> bool:
        """Whether the hand has touched something."""
        return self._touch is not None

    def struck(self) -> bool:
        """Whether the contact force has reached the strike's Newtons (and the hand is sent back)."""
        return self._struck


def _catch_up(robot: Robot, done) -> None:
    """Let the hand, lagging behind its line's end, go on towards it until ``done()`` (or ``_CATCH_UP``)."""
    for _ in range(round(_CATCH_UP / robot.sim.control_dt)):
        robot.sim.step_control()
        if done():
            return


def _retreat(robot: Robot, arm: Embodiment) -> None:
    """Back to the rest pose: a hand left above the object hides it from the next ``Find``."""
    move_joints(robot, arm, arm.home)


def _touch_meter(robot: Robot, arm: Embodiment):
    """A reading of the normal force [N] between the arm's gripper and everything else."""
    gripper = robot.sim.gripper_bodies(arm)
    rest = frozenset(range(robot.sim.model.nbody)) - gripper
    return lambda: robot.sim.contact_force(gripper, rest)
