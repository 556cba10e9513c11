"""``Wipe``: one pressed stroke of a held tool across the marks on a surface, band after band.

A stroke starts where the tool is when it is already on the surface (the previous stroke's end),
one band further on, and otherwise at the marks' first band, on their side opposite the stroke's
direction. It runs across the marks the camera sees on the surface (and as far again away from
them when they lie behind it, as a stroke in the wrong direction does), pressing with
``press_newtons(force)`` held by feedback on the tool's contact force, and stops at the surface's
edge.
"""

from __future__ import annotations

import mujoco
import numpy as np

from chain_of_modality.robot.embodiment import Embodiment
from chain_of_modality.robot.errors import RobotError
from chain_of_modality.robot.ik import solve_ik
from chain_of_modality.robot.motion import ee_orientation, ee_pos, move_linear, move_to_pose
from chain_of_modality.robot.perception import Location
from chain_of_modality.robot.sim import Simulation
from chain_of_modality.robot.world import Robot

WIPE_NEWTONS = 0.12
"""[N] of the tool's press on the surface per unit of ``Wipe`` force (0-100): light < 4.1 N <= medium
< 8 N <= firm."""

BAND_STEP = 0.04
"""[m] a stroke on the surface moves this far sideways (forward, or right for forward strokes) from
the last one: the bands overlap a little under a 5 cm wide eraser."""

_DIRECTIONS = {"right": (1.0, 0.0), "left": (-1.0, 0.0), "forward": (0.0, 1.0), "backward": (0.0, -1.0)}
_OVERSHOOT = 0.01  # [m] past the marks at the stroke's end
# [m] (x, y) the hand keeps inside the surface's edge: half a sideways tool and a rim
_RIM = np.array([0.065, 0.035])
_HOVER = 0.08  # [m] above the surface's top: where the hand starts a descent
_ON_SURFACE = 0.065  # [m] a hand at most this far above the surface, over it, is wiping it
_CLEARANCE = 0.012  # [m] the hand rises this much after a stroke
_FLAT = 0.004  # [m] a mark's top lies at most this above the surface's top
_DESCENT_SPEED = 0.04  # [m/s]
_STROKE_SPEED = 0.08  # [m/s]
_ADMITTANCE = 6e-5  # [m/N] the hand's height change per control period and newton of press error
_LINE_STEP = 0.005  # [m] between the IK solutions of a pressed line
_SETTLE_TIME = 0.4  # [s] of pressing in place before a stroke
_MAX_DEPTH = 0.03  # [m] below the first touch: the press feedback goes no deeper


class WipeToolError(RobotError):
    """``Wipe`` needs the arm to hold a tool; the message says to grasp one first."""


class WipeContactError(RobotError):
    """The held tool did not reach the surface; the message names both."""


def press_newtons(force: float) -> float:
    """The press [N] of a ``Wipe`` force (0-100)."""
    return WIPE_NEWTONS * force


def wipe(robot: Robot, arm: Embodiment, location: Location, force: float, direction: str | None) -> None:
    """One stroke of the held tool across the surface at ``location`` (see the module's docstring).

    Raises:
        WipeToolError: the arm holds nothing, or the surface is a raw point rather than an object.
        WipeContactError: the tool never touched the surface.
    """
    tool = robot.held[arm.name]
    if tool is None:
        raise WipeToolError(f"Wipe needs a tool in the {arm.name} hand: Grasp an eraser or sponge first")
    if location.name not in robot.objects:
        raise WipeToolError("Wipe needs a surface object (its name or Find result), not a raw point")
    sim = robot.sim
    tool_bodies, surface_bodies = sim.subtree([tool]), sim.subtree([location.name])
    top = float(location.high[2])
    low, high = location.low[:2] + _RIM, location.high[:2] - _RIM
    marks = _marks(robot, location, tool)
    hand = ee_pos(robot, arm)
    on_surface = bool(np.all(hand[:2] >= low) and np.all(hand[:2] <= high) and hand[2] - top < _ON_SURFACE)
    if direction is None:
        centre = (marks[0] + marks[1]) / 2 if marks is not None else (low + high) / 2
        direction = "right" if hand[0] < centre[0] else "left"
    along = np.array(_DIRECTIONS[direction])
    across = np.abs(along[::-1])  # the next band: forward of a sideways stroke, right of a forward one
    start = _start(hand[:2], marks, along, across, on_surface, (low + high) / 2)
    end = _end(start, marks, along)
    start, end = np.clip(start, low, high), np.clip(end, low, high)

    orientation = ee_orientation(robot, arm)
    if on_surface:
        move_linear(robot, arm, [*hand[:2], hand[2] + _CLEARANCE], orientation)
        move_linear(robot, arm, [*start, hand[2] + _CLEARANCE], orientation)
    else:  # up first: a swing through joint space could knock the tool on the surface's rim
        move_linear(robot, arm, [*hand[:2], max(hand[2], top + _HOVER)], orientation)
        move_to_pose(robot, arm, [*start, top + _HOVER], orientation)
    target = press_newtons(force)
    touched = move_linear(
        robot,
        arm,
        [*start, top - _MAX_DEPTH],
        orientation,
        _DESCENT_SPEED,
        until=lambda: sim.contact_force(tool_bodies, surface_bodies) > 0.0,
    )
    if not touched:
        raise WipeContactError(f"Wipe: the held {tool!r} did not touch the {location.name!r}")
    touch = float(ee_pos(robot, arm)[2])
    pressed = _Press(tool_bodies, surface_bodies)
    sim.observers.append(pressed)
    try:
        depth = _pressed_line(robot, arm, start, start, touch, orientation, target, pressed, _SETTLE_TIME)
        length = float(np.linalg.norm(end - start))
        _pressed_line(robot, arm, start, end, depth, orientation, target, pressed, length / _STROKE_SPEED)
    finally:
        sim.observers.remove(pressed)
    move_linear(robot, arm, [*end, touch + _CLEARANCE], orientation)


class _Press:
    """The tool's mean press on the surface [N] since it was last read (an observer of every step)."""

    def __init__(self, tool: frozenset[int], surface: frozenset[int]) -> None:
        self.tool, self.surface = tool, surface
        self.total, self.count = 0.0, 0

    def __call__(self, sim: Simulation) -> None:
        self.total += sim.contact_force(self.tool, self.surface)
        self.count += 1

    def read(self) -> float:
        """The mean press since the last read [N]."""
        mean = self.total / max(self.count, 1)
        self.total, self.count = 0.0, 0
        return mean


def _pressed_line(
    robot: Robot,
    arm: Embodiment,
    start: np.ndarray,
    end: np.ndarray,
    height: float,
    orientation: np.ndarray,
    target: float,
    pressed: _Press,
    duration: float,
) -> float:
    """Move the hand from ``start`` to ``end`` (x, y) in ``duration`` [s], its height following the press.

    The line's joints are solved at ``height``; every control period the hand goes down by
    ``_ADMITTANCE`` per newton short of ``target`` (up when pressing harder), through the arm's
    Jacobian: a force feedback on top of the arm's position control.

    Returns:
        The hand's height at the end [m].
    """
    sim, model = robot.sim, robot.sim.model
    qpos = sim.data.qpos.copy()
    adr = [model.joint(j).qposadr[0] for j in arm.joints]
    dofs = [model.joint(j).dofadr[0] for j in arm.joints]
    qpos[adr] = sim.targets(arm.actuators)
    line = [qpos[adr].copy()]
    for s in np.linspace(0, 1, max(2, int(np.ceil(np.linalg.norm(end - start) / _LINE_STEP)) + 1))[1:]:
        qpos[adr] = solve_ik(model, arm, qpos, [*(start + (end - start) * s), height], orientation).joints
        line.append(qpos[adr].copy())
    path = np.array(line)
    site = model.site(arm.end_effector).id
    jacp, jacr = np.zeros((3, model.nv)), np.zeros((3, model.nv))
    offset = 0.0  # [m] of the hand below ``height``
    steps = max(1, round(duration / sim.control_dt))
    pressed.read()
    for k in range(1, steps + 1):
        t = (len(path) - 1) * k / steps
        i = min(int(t), len(path) - 2)
        joints = path[i] + (path[i + 1] - path[i]) * (t - i)
        mujoco.mj_jacSite(model, sim.data, jacp, jacr, site)
        jacobian = np.vstack([jacp, jacr])[:, dofs]
        lower = np.linalg.lstsq(jacobian, [0, 0, -offset, 0, 0, 0], rcond=None)[0]
        sim.set_targets(dict(zip(arm.actuators, joints + lower, strict=True)))
        sim.step_control()
        offset = float(np.clip(offset + _ADMITTANCE * (target - pressed.read()), 0.0, _MAX_DEPTH))
    return height - offset


def _marks(robot: Robot, surface: Location, tool: str) -> tuple[np.ndarray, np.ndarray] | None:
    """(low, high) (x, y) [m] of what the camera sees lying flat on the surface, or None if nothing.

    One view of the robot's camera: the pixels inside the surface's extent that are neither the
    surface nor the tool, at most ``_FLAT`` above the surface's top and not below its lowest point.
    """
    sim, camera = robot.sim, robot.perception.camera
    view = camera.view(sim.data)
    own = sim.subtree([surface.name, tool])
    geoms = np.flatnonzero(np.isin(sim.model.geom_bodyid, list(own)))
    rows, columns = np.nonzero((view.geoms >= 0) & ~np.isin(view.geoms, geoms) & (view.depth > 0))
    points = camera.lift(sim.data, rows, columns, view.depth[rows, columns])
    keep = (
        np.all(points[:, :2] >= surface.low[:2], axis=1)
        & np.all(points[:, :2] <= surface.high[:2], axis=1)
        & (points[:, 2] >= surface.low[2])
        & (points[:, 2] <= surface.high[2] + _FLAT)
    )
    if not keep.any():
        return None
    return points[keep, :2].min(axis=0), points[keep, :2].max(axis=0)


def _start(
    hand: np.ndarray,
    marks: tuple[np.ndarray, np.ndarray] | None,
    along: np.ndarray,
    across: np.ndarray,
    on_surface: bool,
    middle: np.ndarray,
) -> np.ndarray:
    """Where a stroke starts: a band on from the hand on the surface, else the marks' first band."""
    if on_surface:
        return hand + BAND_STEP * across
    if marks is None:
        return middle
    low, high = marks
    first = low + BAND_STEP / 2  # the first band's middle, across the strokes
    behind = np.where(along > 0, low, high)  # the marks' side opposite the stroke
    return np.where(along != 0, behind, first)


def _end(start: np.ndarray, marks: tuple[np.ndarray, np.ndarray] | None, along: np.ndarray) -> np.ndarray:
    """Where a stroke ends: past the marks' far side, or their extent further on when they lie behind."""
    if marks is None:
        return start + along * BAND_STEP
    low, high = marks
    far = np.where(along > 0, high, low) + along * _OVERSHOOT
    ahead = float(np.dot(far - start, along))
    extent = float(np.dot(high - low, np.abs(along))) + 2 * _OVERSHOOT
    return start + along * (ahead if ahead > 2 * _OVERSHOOT else extent)
