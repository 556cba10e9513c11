"""``Insert`` and ``Push_towards`` (and ``Move_to`` with a force): pressing a held object on things.

Both are slow straight-line motions that stop as soon as the contact force on the target reaches
the asked force, so the force decides what gives way: the object slipping in the fingers, a sprung
latch in the receptacle, or nothing.

The hand knows where it holds an object only as well as the grasp put it there: across the
fingers the coupled fingers centre it, but how far it sits between the fingertips and the palm
depends on where the fingers closed. Pressing the object down on a flat top in a loose grip lets
it slide up between the fingers until the fingertips touch the top too: its bottom is then flush
with the fingertips, which is where ``Insert`` takes it to be (the overhead camera cannot see
into the hand). The contact forces are averaged over a few control periods: an object sliding in
the fingers chatters.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from chain_of_modality.robot.embodiment import Embodiment
from chain_of_modality.robot.errors import RobotError
from chain_of_modality.robot.motion import ee_orientation, ee_pos, move_linear, move_to_pose
from chain_of_modality.robot.perception import Location
from chain_of_modality.robot.world import Robot

PUSH_NEWTONS_PER_UNIT = 1.5
"""Contact force [N] per unit of ``Push_towards``' 0-100 force: light 20 -> 30 N, firm 85 -> 128 N."""

INSERT_NEWTONS_PER_UNIT = 0.33
"""Contact force [N] per unit of ``Insert``'s 0-100 force: medium 50 -> 16.5 N, firm 85 -> 28 N."""

PUSH_SPEED = 0.02
"""[m/s] of the hand while it pushes: the force is read every 0.4 mm."""

_CLEARANCE = 0.03  # [m] what the hand holds comes this far above a target's top before pressing on it
_DROP = 0.06  # [m] a press goes at most this far down past the target's top
_BACK_OFF = 0.01  # [m] the hand rises after a press, off the target
_STANDOFF = 0.03  # [m] an insertion starts with the held object's tip this far out of the opening
_OVERTRAVEL = 0.03  # [m] an insertion goes at most this far past the opening's mouth
_PUSH_WINDOW = 10  # control periods a push's contact force is averaged over: a sliding object chatters
_INSERT_WINDOW = 3  # and an insertion's: a firm grip does not slide, and a latch must not be overrun
_CORRECTIONS = 4  # straight lines at most to bring the hand onto an insertion's start
_SETTLE = 0.2  # [s] the hand is left to settle before its position is read
_ON_POINT = 0.001  # [m] the hand is on a point when this close to it
_ABOVE = 0.08  # [m] the hand turns and travels this high above the insertion line
_CORNERS = np.array([[i, j, k] for i in (-1, 1) for j in (-1, 1) for k in (-1, 1)], dtype=float)


class NothingHeldError(RobotError):
    """A skill needs the arm to hold an object; the message says to grasp it first."""


class NoOpeningError(RobotError):
    """Insert's target has no opening, or the held object no tip to lead with."""


def push_newtons(force: float) -> float:
    """The contact force [N] that ``Push_towards`` (0-100) stops at."""
    return PUSH_NEWTONS_PER_UNIT * force


def insert_newtons(force: float) -> float:
    """The contact force [N] that ``Insert`` (0-100) stops at."""
    return INSERT_NEWTONS_PER_UNIT * force


def push_towards(robot: Robot, arm: Embodiment, location: Location, force: float) -> None:
    """Press the hand, or what it holds, down on the target's top with at most ``force`` (0-100).

    The hand comes over the target, then goes down until the contact force between the hand
    with what it holds and the target reaches the force, and backs off just clear of the target,
    still holding the object where the push left it.
    """
    sim = robot.sim
    pushing = sim.gripper_bodies(arm)
    held = robot.held.get(arm.name)
    if held is not None:
        pushing = pushing | sim.subtree([held])
    if location.name == "point":
        target = frozenset(range(sim.model.nbody)) - pushing
    else:
        target = sim.subtree([location.name])
    limit = push_newtons(force)
    orientation = ee_orientation(robot, arm)
    hand = ee_pos(robot, arm)
    hang = hand[2] - _lowest(robot, pushing)
    top = float(location.high[2])
    above = np.array([location[0], location[1], top + hang + _CLEARANCE])
    move_linear(robot, arm, [hand[0], hand[1], max(hand[2], above[2])], orientation)
    move_to_pose(robot, arm, above, orientation)
    pressed = move_linear(
        robot,
        arm,
        above - [0, 0, _CLEARANCE + _DROP],
        orientation,
        PUSH_SPEED,
        _Sustained(lambda: sim.contact_force(pushing, target), limit, _PUSH_WINDOW),
    )
    if pressed:
        _hold_here(robot, arm)
    move_linear(robot, arm, ee_pos(robot, arm) + [0, 0, _BACK_OFF], orientation)


def insert(robot: Robot, arm: Embodiment, location: Location, force: float) -> None:
    """Push the held object's tip into the receptacle's opening nearest the hand with ``force``.

    The openings are the receptacle's sites, each with its z axis pointing out of the opening;
    the held object's tip is its site (a plug's prong tips). The wrist turns about the vertical
    so that the tip leads along the opening's axis, the hand comes in front of the opening at
    the height where the tip would be if the object's bottom were flush with the fingertips
    (correcting where it fell short, from its own position), and pushes along the axis until
    the contact force on the receptacle reaches the force: a sprung latch that needs more stops
    the object short of its seat. The hand then stays there, holding the object in.
    """
    held = robot.held.get(arm.name)
    if held is None:
        raise NothingHeldError(f"Insert needs the {arm.name} arm to hold an object: Grasp it first")
    sim = robot.sim
    mouth, axis = _nearest_opening(robot, arm, location)
    inward = -axis
    tip = _tip(robot, held)
    hand = ee_pos(robot, arm)
    orientation = _leading(ee_orientation(robot, arm), tip - hand, inward)
    along = float(np.linalg.norm((tip - hand)[:2]))
    held_bodies = sim.subtree([held])
    tip_height = tip[2] - _lowest(robot, held_bodies)  # above the object's bottom, wherever it is
    fingertips = hand[2] - _lowest(robot, sim.gripper_bodies(arm))
    start = mouth - inward * (along + _STANDOFF) - [0, 0, tip_height - fingertips]
    high = start + [0, 0, max(_ABOVE, hand[2] + _CLEARANCE - start[2])]
    move_linear(robot, arm, [hand[0], hand[1], high[2]], ee_orientation(robot, arm))
    move_to_pose(robot, arm, high, orientation)
    _reach(robot, arm, start, orientation)
    receptacle = sim.subtree([location.name])
    limit = insert_newtons(force)
    move_linear(
        robot,
        arm,
        start + inward * (_STANDOFF + _OVERTRAVEL),
        orientation,
        PUSH_SPEED,
        _Sustained(lambda: sim.contact_force(held_bodies, receptacle), limit, _INSERT_WINDOW),
    )
    robot.sim.run_for(_SETTLE)  # the hand stays where it stopped, pressing with the force it reached


def _reach(robot: Robot, arm: Embodiment, point: np.ndarray, orientation: np.ndarray) -> None:
    """Bring the hand to ``point`` on a straight line, then correct what it fell short by.

    A hand carrying an object lags its straight-line targets, and each line's targets come
    within the IK's tolerance: the hand's own position, read after it settles, closes the loop.
    """
    aim = np.asarray(point, dtype=float)
    for _ in range(_CORRECTIONS):
        move_linear(robot, arm, aim, orientation)
        robot.sim.run_for(_SETTLE)
        error = point - ee_pos(robot, arm)
        if np.linalg.norm(error) < _ON_POINT:
            return
        aim = aim + error


class _Sustained:
    """A stop test: the contact force, averaged over the last few control periods, reached the limit.

    An object sliding in the fingers or knocking on a target chatters (stick and slip); only a
    force that lasts is the push.
    """

    def __init__(self, reading, limit: float, window: int) -> None:
        self._reading = reading
        self._limit = limit
        self._window = window
        self._recent: list[float] = []

    def __call__(self) -> bool:
        self._recent = [*self._recent[1 - self._window :], self._reading()]
        return len(self._recent) == self._window and sum(self._recent) / self._window >= self._limit


def _hold_here(robot: Robot, arm: Embodiment) -> None:
    """Set the arm's targets to where its joints are, so that it stops pressing further."""
    robot.sim.set_targets(dict(zip(arm.actuators, robot.sim.joint_pos(arm.joints), strict=True)))
    robot.sim.run_for(0.1)


def _lowest(robot: Robot, bodies: frozenset[int]) -> float:
    """The lowest z [m] of the colliding geoms of ``bodies`` (mesh vertices, or bounding boxes)."""
    model, data = robot.sim.model, robot.sim.data
    lowest = math.inf
    for g in range(model.ngeom):
        if model.geom_bodyid[g] not in bodies or not (model.geom_contype[g] or model.geom_conaffinity[g]):
            continue
        if model.geom_type[g] == mujoco.mjtGeom.mjGEOM_MESH:
            start, count = model.mesh_vertadr[model.geom_dataid[g]], model.mesh_vertnum[model.geom_dataid[g]]
            points = model.mesh_vert[start : start + count]
        else:
            centre, half = model.geom_aabb[g, :3], model.geom_aabb[g, 3:]
            points = centre + _CORNERS * half
        z = (points @ data.geom_xmat[g].reshape(3, 3).T)[:, 2] + data.geom_xpos[g][2]
        lowest = min(lowest, float(z.min()))
    return lowest


def _tip(robot: Robot, held: str) -> np.ndarray:
    """World position of the held object's tip: its first site."""
    model = robot.sim.model
    bodies = robot.sim.subtree([held])
    for s in range(model.nsite):
        if model.site_bodyid[s] in bodies:
            return robot.sim.data.site_xpos[s].copy()
    raise NoOpeningError(
        f"Insert cannot lead with {held!r}: it has no tip to insert; Push_towards it instead"
    )


def _nearest_opening(robot: Robot, arm: Embodiment, location: Location) -> tuple[np.ndarray, np.ndarray]:
    """The mouth [m] and outward axis of the receptacle's opening nearest the hand."""
    model, data = robot.sim.model, robot.sim.data
    bodies = robot.sim.subtree([location.name]) if location.name != "point" else frozenset()
    sites = [s for s in range(model.nsite) if model.site_bodyid[s] in bodies]
    if not sites:
        raise NoOpeningError(
            f"Insert: {location.name!r} has no opening to insert into; Push_towards it instead"
        )
    hand = ee_pos(robot, arm)
    site = min(sites, key=lambda s: float(np.linalg.norm(data.site_xpos[s][:2] - hand[:2])))
    return data.site_xpos[site].copy(), data.site_xmat[site].reshape(3, 3)[:, 2].copy()


def _leading(orientation: np.ndarray, lead: np.ndarray, inward: np.ndarray) -> np.ndarray:
    """``orientation`` turned about the vertical so that the horizontal ``lead`` points along ``inward``."""
    turn = math.atan2(lead[0] * inward[1] - lead[1] * inward[0], lead[0] * inward[0] + lead[1] * inward[1])
    spin = np.array([math.cos(turn / 2), 0.0, 0.0, math.sin(turn / 2)])
    quat = np.zeros(4)
    mujoco.mju_mulQuat(quat, spin, np.asarray(orientation, dtype=float))
    return quat
