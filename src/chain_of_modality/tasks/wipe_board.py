"""Wiping a board: pick up an eraser and wipe a marker drawing off a whiteboard, pressing hard enough.

Description:
    A small whiteboard lies on the table with a drawing in red or blue marker (a circle, a star,
    a zigzag, ...). The person picks up the eraser lightly, wipes the drawing off in strokes to
    the left and right, lane by lane, pressing on the board, and puts the eraser down.

Objects:
    ``board`` (the whiteboard), ``ink`` (the drawing: many small flat strokes ``ink_<k>``, which
    vanish as the eraser passes over them while pressed), ``eraser`` (free joint
    ``eraser_free``), ``marker`` (the pen, free joint ``marker_free``).

Success:
    All ink is gone (a wipe removes ink only with at least a medium force). On the robot, an ink
    mark vanishes when the eraser's felt lies over it pressing on the board with at least the
    ink's threshold: dry ink (a drawing the person wiped firmly) needs a firm press, fresh ink a
    medium one; a trial succeeds with ``WIPED_SHARE`` of the marks gone.

Demonstration:
    A light grasp of the eraser; each stroke a contraction of its own, heard as friction; the
    grip on the eraser rests between strokes; the eraser goes back on the table at the end.

Control parameters:
    the wiping force, the number of strokes and their directions (from the drawing's extent).

Version history:
    v1: first version.
    v2: the robot side (trial scenes, ink judge, oracle); a taller eraser with grippy sides and a
        soft felt, so that a robot's fingers hold it clear of the board.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Literal

import mujoco
import numpy as np

from chain_of_modality.plan import Step, TaskPlan
from chain_of_modality.plan.skills import ARMS, Arm
from chain_of_modality.robot.robots import DEFAULT_ROBOT, get_robot
from chain_of_modality.sim import scene
from chain_of_modality.sim.choreography import Pose, Script, force_in_tier
from chain_of_modality.sim.demonstrator import mirror
from chain_of_modality.sim.kinematics import minimum_jerk
from chain_of_modality.sim.performance import Performance
from chain_of_modality.sim.scene import Distractor
from chain_of_modality.tasks.base import Outcome, Override, Variation, VariationError, choose_str, module_task

if TYPE_CHECKING:
    from chain_of_modality.robot.sim import Simulation

MARKERS = {"red": (0.85, 0.08, 0.08, 1.0), "blue": (0.08, 0.2, 0.8, 1.0)}
"""Marker colour name -> ink RGBA."""

SHAPES = ("circle", "square", "triangle", "zigzag", "wave", "star", "cross")
"""Drawings on the board."""

BOARD_HALF = (0.2, 0.14, 0.006)
"""Half extents of the whiteboard [m]."""

ERASER_HALF = (0.055, 0.025, 0.025)
"""Half extents of the eraser [m]; it wipes a lane as wide as it (2 x 0.025 m). It is tall enough
for a robot's fingers to hold it above its felt, clear of the board."""

MIN_WIPE_FORCE = 34.0
"""A stroke lighter than this (the light tier) leaves the ink on the board."""

DRY_INK_NEWTONS = 7.5
"""[N] the eraser's felt must press on dry ink (a drawing the person wiped firmly) to wipe it."""

FRESH_INK_NEWTONS = 4.0
"""[N] the felt must press on fresh ink (a drawing the person wiped with a medium force)."""

WIPED_SHARE = 0.9
"""A robot trial succeeds when at least this share of the ink marks is wiped off."""

FIRM_FORCE = 67.0
"""The firm tier starts here (0-100)."""

_BOARD_TOP = 2 * BOARD_HALF[2]
_INK_HALF_WIDTH = 0.0022  # [m] half the marker's line width
_INK_THICKNESS = 0.0003  # [m] half height of an ink stroke
_MAX_INK_SEGMENTS = 110
_LANE_WIDTH = 0.04  # [m] lanes overlap: the eraser is 0.05 m wide
_STROKE_OVERSHOOT = 0.03  # [m] past the drawing at both ends of a stroke
_FELT_FRICTION = 0.3  # felt on a whiteboard's lacquer
_FELT_TIME_CONSTANT = 0.04  # [s] contact softness of the felt: it gives by millimetres under a press
_GRIP_FRICTION = 2.0  # the eraser's rubber-coated sides
_FRAME_RGBA = [0.75, 0.76, 0.78, 1.0]


@dataclass(frozen=True, kw_only=True)
class WipeBoardVariation(Variation):
    """One board-wiping scene.

    Attributes:
        marker: ``"red"`` or ``"blue"``.
        shape: one of ``SHAPES``.
        size: the drawing's extent [m].
        rotation: the drawing's rotation [rad].
        centre: (x, y) of the drawing on the table [m].
        board_xy: board centre [m].
        eraser_xy: where the eraser lies [m].
        marker_xy: where the pen lies [m].
        arm: the wiping arm.
        grasp_force: the grip on the eraser [0-100].
        wipe_forces: the force of each stroke [0-100].
        passes: how many times each lane is wiped (1-2).
        distractors: task-irrelevant objects.
    """

    marker: Literal["red", "blue"]
    shape: str
    size: float
    rotation: float
    centre: tuple[float, float]
    board_xy: tuple[float, float]
    eraser_xy: tuple[float, float]
    marker_xy: tuple[float, float]
    arm: Arm
    grasp_force: float
    wipe_forces: tuple[float, ...]
    passes: int
    distractors: tuple[Distractor, ...] = ()


def sample_variation(
    rng: np.random.Generator, *, marker: str | None = None, shape: str | None = None, arm: str | None = None
) -> WipeBoardVariation:
    """A random drawing and placement.

    Args:
        rng: random source.
        marker: ``"red"`` or ``"blue"``.
        shape: one of ``SHAPES``.
        arm: ``"left"`` or ``"right"``; None draws right four times in five.

    Raises:
        VariationError: an override is not one of its choices.
    """
    marker = choose_str("marker", marker, tuple(MARKERS), rng)
    shape = choose_str("shape", shape, SHAPES, rng)
    if arm is None:
        arm = "right" if rng.random() < 0.8 else "left"
    elif arm not in ARMS:
        raise VariationError(f"arm must be left or right, got {arm!r}")
    s = mirror(arm)
    board = (round(float(rng.uniform(-0.05, 0.05)), 4), round(float(rng.uniform(0.5, 0.56)), 4))
    size = round(float(rng.uniform(0.07, 0.13)), 4)
    room = (BOARD_HALF[0] - size / 2 - 0.06, BOARD_HALF[1] - size / 2 - 0.03)
    centre = (
        round(board[0] + float(rng.uniform(-room[0], room[0])), 4),
        round(board[1] + float(rng.uniform(-room[1], room[1])), 4),
    )
    eraser = (
        round(board[0] + s * (BOARD_HALF[0] + 0.07), 4),
        round(board[1] - 0.08 + float(rng.uniform(0, 0.08)), 4),
    )
    pen = _pen_beside(board, s, rng)
    rotation = round(float(rng.uniform(-0.5, 0.5)), 4)
    passes = 1 if rng.random() < 0.6 else 2
    n_strokes = passes * len(_lanes(_ink_points(shape, size, rotation, centre)))
    tier = "firm" if rng.random() < 0.6 else "medium"
    base = force_in_tier(rng, tier)
    low, high = (75.0, 95.0) if tier == "firm" else (40.0, 60.0)
    forces = tuple(float(np.clip(base + rng.integers(-4, 5), low, high)) for _ in range(n_strokes))
    footprint = [(board[0], board[1], 0.2), (eraser[0], eraser[1], 0.06), (pen[0], pen[1], 0.06)]
    return WipeBoardVariation(
        marker=marker,  # type: ignore[arg-type]
        shape=shape,
        size=size,
        rotation=rotation,
        centre=centre,
        board_xy=board,
        eraser_xy=eraser,
        marker_xy=pen,
        arm=arm,  # type: ignore[arg-type]
        grasp_force=force_in_tier(rng, "light"),
        wipe_forces=forces,
        passes=passes,
        distractors=scene.sample_distractors(rng, footprint),
    )


def _pen_beside(board: tuple[float, float], s: float, rng: np.random.Generator) -> tuple[float, float]:
    """(x, y) [m] of the pen, beyond the board's edge away from the wiping arm (``s``: its ``mirror``)."""
    return (
        round(board[0] - s * (BOARD_HALF[0] + 0.05), 4),
        round(board[1] + float(rng.uniform(-0.05, 0.05)), 4),
    )


def ink_segments(variation: WipeBoardVariation) -> list[tuple[float, float, float, float]]:
    """The drawing as short straight strokes: (x, y) of the middle [m], half length [m], heading [rad]."""
    segments = []
    for line in _ink_points(variation.shape, variation.size, variation.rotation, variation.centre):
        for (x0, y0), (x1, y1) in zip(line[:-1], line[1:], strict=True):
            half = math.hypot(x1 - x0, y1 - y0) / 2
            segments.append(((x0 + x1) / 2, (y0 + y1) / 2, half, math.atan2(y1 - y0, x1 - x0)))
    return segments


def lane_count(variation: WipeBoardVariation) -> int:
    """How many eraser-wide lanes the drawing spans: the strokes of one pass."""
    return len(_lanes(_ink_points(variation.shape, variation.size, variation.rotation, variation.centre)))


def add_objects(spec: mujoco.MjSpec, variation: WipeBoardVariation) -> None:
    """Add the board with the drawing, the eraser and the pen (and the distractors)."""
    box = mujoco.mjtGeom.mjGEOM_BOX
    board = scene.add_block(
        spec, "board", variation.board_xy, "board_surface", BOARD_HALF, rgba=[0.97, 0.97, 0.96, 1], mass=0.8
    )
    for k, (dx, dy, hx, hy) in enumerate(
        (
            (0, BOARD_HALF[1], BOARD_HALF[0], 0.006),
            (0, -BOARD_HALF[1], BOARD_HALF[0], 0.006),
            (BOARD_HALF[0], 0, 0.006, BOARD_HALF[1]),
            (-BOARD_HALF[0], 0, 0.006, BOARD_HALF[1]),
        )
    ):
        board.add_geom(
            name=f"board_frame_{k}",
            type=box,
            size=[hx, hy, BOARD_HALF[2] + 0.0015],
            pos=[dx, dy, BOARD_HALF[2] + 0.0015],
            rgba=_FRAME_RGBA,
            mass=0.05,
        )
    ink = spec.worldbody.add_body(name="ink", pos=[0, 0, _BOARD_TOP + _INK_THICKNESS])
    rgba = list(MARKERS[variation.marker])
    for k, (x, y, half, heading) in enumerate(ink_segments(variation)):
        ink.add_geom(
            name=f"ink_{k:03d}",
            type=box,
            size=[half + _INK_HALF_WIDTH, _INK_HALF_WIDTH, _INK_THICKNESS],
            pos=[x, y, 0],
            quat=scene.yaw_quat(heading),
            rgba=rgba,
            contype=0,
            conaffinity=0,
        )

    ex, ey = variation.eraser_xy
    eraser = spec.worldbody.add_body(name="eraser", pos=[ex, ey, ERASER_HALF[2]])
    eraser.add_freejoint(name="eraser_free")
    eraser.add_geom(
        name="eraser_felt",
        type=box,
        size=[ERASER_HALF[0], ERASER_HALF[1], 0.004],
        pos=[0, 0, 0.004 - ERASER_HALF[2]],
        rgba=[0.2, 0.2, 0.22, 1],
        mass=0.01,
        friction=[_FELT_FRICTION, 0.005, 0.0001],
        solref=[_FELT_TIME_CONSTANT, 1.0],
        solmix=100.0,
    )
    eraser.add_geom(
        name="eraser_back",
        type=box,
        size=[ERASER_HALF[0], ERASER_HALF[1], ERASER_HALF[2] - 0.004],
        pos=[0, 0, 0.004],
        rgba=[0.15, 0.35, 0.7, 1],
        mass=0.04,
        friction=[_GRIP_FRICTION, 0.005, 0.0001],
    )

    mx, my = variation.marker_xy
    pen = spec.worldbody.add_body(name="marker", pos=[mx, my, 0.009], quat=scene.yaw_quat(1.4))
    pen.add_freejoint(name="marker_free")
    scene.add_capsule(
        pen, "marker_barrel", [-0.055, 0, 0, 0.03, 0, 0], 0.009, [0.95, 0.95, 0.95, 1], mass=0.015
    )
    scene.add_capsule(pen, "marker_cap", [0.03, 0, 0, 0.06, 0, 0], 0.0095, rgba, mass=0.003)
    scene.add_distractors(spec, variation.distractors)


def ground_truth_plan(variation: WipeBoardVariation) -> TaskPlan:
    """Grasp the eraser lightly, wipe stroke by stroke (alternating right and left), put it down."""
    arm = variation.arm
    steps = [Step(skill="Grasp", arm=arm, object="eraser", force=variation.grasp_force)]
    for force, (_, direction) in zip(variation.wipe_forces, _strokes(variation), strict=True):
        steps.append(Step(skill="Wipe", arm=arm, object="board", force=force, direction=direction))
    steps.append(Step(skill="Release", arm=arm, object="eraser"))
    return TaskPlan(steps=tuple(steps))


def perform(variation: WipeBoardVariation, rng: np.random.Generator) -> Performance:
    """A person wiping the drawing off, lane by lane; the ink vanishes under the pressed eraser."""
    plan = ground_truth_plan(variation)
    arm = variation.arm
    script = Script(rng)
    euler = (math.pi / 2 + mirror(arm) * 0.1, 0.45, 0.0)
    width = 2 * ERASER_HALF[1]
    ex, ey = variation.eraser_xy
    on_table = Pose(point=(ex, ey, ERASER_HALF[2]), euler=euler, gap=width)
    wiping_z = _BOARD_TOP + ERASER_HALF[2]
    ink = [(x, y) for x, y, _, _ in ink_segments(variation)]
    remaining = set(range(len(ink)))

    # Grasp the eraser and lift it: one light contraction, then the grip rests.
    script.reach(arm, on_table.with_gap(width + 0.03).moved(dz=0.03), lift=0.05)
    script.move(arm, on_table.with_gap(width + 0.03), 0.25)
    script.ready_to_contract(arm)
    start, grasped = script.move(arm, on_table, 0.25)
    script.span(0, start, grasped)
    _, lifted = script.move(arm, on_table.moved(dz=0.05), 0.35)
    script.contraction(arm, start + 0.05, lifted, variation.grasp_force)

    strokes = _strokes(variation)
    for index, ((lane_y, x_from, x_to), _) in enumerate(strokes, 1):
        step = plan.steps[index]
        begin = Pose(point=(x_from, lane_y, wiping_z), euler=euler, gap=width)
        script.move(arm, begin.moved(dz=0.02), None)
        script.ready_to_contract(arm, audible=True)
        start, down = script.move(arm, begin, 0.2)
        t0, t1 = script.move(arm, _at_x(begin, x_to), 0.45 + 2.0 * abs(x_to - x_from))
        _, up = script.move(arm, _at_x(begin, x_to).moved(dz=0.02), 0.2)
        script.contraction(arm, start + 0.05, up, step.force)
        script.sound(t0, "friction", step.force, t1 - t0, "board")
        script.span(index, start, up)
        if step.force >= MIN_WIPE_FORCE:
            for k, time in _wiped(ink, remaining, lane_y, x_from, x_to, t0, t1).items():
                script.vanish(f"ink_{k:03d}", time)
                remaining.discard(k)
        script.pause()

    # Put the eraser back on the table and let go.
    index = len(plan.steps) - 1
    script.move(arm, on_table.moved(dz=0.04))
    script.move(arm, on_table, 0.3)
    start, released = script.move(arm, on_table.with_gap(width + 0.03), 0.25)
    script.span(index, start, released)
    script.move(arm, on_table.with_gap(width + 0.03).moved(dz=0.05), 0.3)
    script.attach("eraser_free", arm, grasped, start)
    return script.finish(plan)


def _at_x(pose: Pose, x: float) -> Pose:
    """The pose moved along x to ``x`` [m]."""
    return pose.moved(dx=x - pose.point[0])


def _strokes(variation: WipeBoardVariation) -> list[tuple[tuple[float, float, float], str]]:
    """((lane y, x from, x to) [m], direction) of every stroke, alternating right and left."""
    lines = _ink_points(variation.shape, variation.size, variation.rotation, variation.centre)
    xs = np.concatenate([line[:, 0] for line in lines])
    low, high = float(xs.min()) - _STROKE_OVERSHOOT, float(xs.max()) + _STROKE_OVERSHOOT
    strokes = []
    for lane in _lanes(lines) * variation.passes:
        right = len(strokes) % 2 == 0
        strokes.append(((lane, low, high) if right else (lane, high, low), "right" if right else "left"))
    return strokes


def _lanes(lines: list[np.ndarray]) -> list[float]:
    """Lane centres (y) [m] that cover the drawing with the eraser."""
    ys = np.concatenate([line[:, 1] for line in lines])
    low, high = float(ys.min()) - _INK_HALF_WIDTH, float(ys.max()) + _INK_HALF_WIDTH
    count = max(1, math.ceil((high - low) / _LANE_WIDTH))
    step = (high - low) / count
    return [low + step * (k + 0.5) for k in range(count)]


def _wiped(
    ink: list[tuple[float, float]],
    remaining: set[int],
    lane_y: float,
    x_from: float,
    x_to: float,
    t0: float,
    t1: float,
) -> dict[int, float]:
    """Ink the eraser passes in a stroke from ``t0`` to ``t1`` [s]: index -> time it is reached [s]."""
    times = np.linspace(t0, t1, max(2, int((t1 - t0) * 200)))
    centre = x_from + (x_to - x_from) * minimum_jerk((times - t0) / (t1 - t0))
    wiped = {}
    for k in remaining:
        x, y = ink[k]
        if abs(y - lane_y) > ERASER_HALF[1]:
            continue
        covered = np.flatnonzero(np.abs(centre - x) <= ERASER_HALF[0])
        if len(covered):
            wiped[k] = float(times[covered[0]])
    return wiped


def _ink_points(shape: str, size: float, rotation: float, centre: tuple[float, float]) -> list[np.ndarray]:
    """The drawing as polylines of (x, y) [m]: unit shape, scaled to ``size``, rotated and placed."""
    lines = [np.asarray(line, dtype=float) for line in _UNIT_SHAPES[shape]()]
    perimeter = sum(float(np.linalg.norm(np.diff(line, axis=0), axis=1).sum()) for line in lines) * size
    spacing = max(0.006, perimeter / _MAX_INK_SEGMENTS)
    c, s = math.cos(rotation), math.sin(rotation)
    placed = []
    for line in lines:
        dense = _resample(line * size, spacing)
        x, y = dense[:, 0], dense[:, 1]
        placed.append(np.column_stack([centre[0] + c * x - s * y, centre[1] + s * x + c * y]))
    return placed


def _resample(line: np.ndarray, spacing: float) -> np.ndarray:
    """Points along a polyline every ``spacing`` [m] (its corners kept)."""
    points = [line[0]]
    for a, b in zip(line[:-1], line[1:], strict=True):
        n = max(1, int(math.ceil(np.linalg.norm(b - a) / spacing)))
        points.extend(a + (b - a) * (k / n) for k in range(1, n + 1))
    return np.array(points)


def _polygon(n: int, phase: float = math.pi / 2) -> list[list[tuple[float, float]]]:
    angles = [phase + 2 * math.pi * k / n for k in range(n + 1)]
    return [[(0.5 * math.cos(a), 0.5 * math.sin(a)) for a in angles]]


def _star() -> list[list[tuple[float, float]]]:
    angles = [math.pi / 2 + 4 * math.pi * k / 5 for k in range(6)]
    return [[(0.5 * math.cos(a), 0.5 * math.sin(a)) for a in angles]]


_UNIT_SHAPES = {
    "circle": lambda: _polygon(28),
    "square": lambda: _polygon(4, math.pi / 4),
    "triangle": lambda: _polygon(3),
    "zigzag": lambda: [[(-0.5 + k / 5, 0.25 if k % 2 else -0.25) for k in range(6)]],
    "wave": lambda: [[(-0.5 + k / 24, 0.25 * math.sin(2 * math.pi * k / 12)) for k in range(25)]],
    "star": _star,
    "cross": lambda: [[(-0.5, -0.5), (0.5, 0.5)], [(-0.5, 0.5), (0.5, -0.5)]],
}


# The robot side: trial scenes within the wiping arm's reach, the ink judge, the oracle.

_REFERENCE_SEED = 5
_REFERENCE_LANES = 3
_REACH_X = (-0.03, 0.17)  # [m] of the drawing, for the right arm (mirrored for the left): hand pointing down
_REACH_Y = 0.68  # [m] the drawing's far side at most
_JUDGE_EVERY = 5  # physics steps between looks at the felt's press (10 ms: 1 mm of stroke)
_PRESS_TIME = 0.1  # [s] ink gives way to a sustained press, not to the knock of a touch-down


def reference() -> WipeBoardVariation:
    """A red circle three lanes deep, wiped firmly by the right arm in one stroke a lane."""
    rng = np.random.default_rng(_REFERENCE_SEED)
    control = dataclasses.replace(
        sample_variation(rng, marker="red", arm="right"),
        grasp_force=25.0,
        wipe_forces=(85.0,) * _REFERENCE_LANES,
        passes=1,
    )
    placed = trial_variation(control, rng, False)
    return dataclasses.replace(
        placed, marker="red", shape="circle", size=0.11, rotation=0.0, centre=(0.09, placed.board_xy[1])
    )


def trial_variation(
    variation: WipeBoardVariation, rng: np.random.Generator, unseen: bool, robot: str = DEFAULT_ROBOT
) -> WipeBoardVariation:
    """A new drawing (shape, colour, place) as many lanes deep, the board and eraser moved.

    The strokes' forces, count and directions, the grip and the arm are kept; the drawing is
    redrawn until it needs the same number of lanes. ``unseen`` changes nothing: every drawing is
    of the same kind. The distractors keep clear of ``robot``'s bases.

    Raises:
        MissingArmError: the robot lacks the wiping arm.
    """
    model = get_robot(robot)
    model.require_arms((variation.arm,), TASK.name)
    lanes = len(variation.wipe_forces) // variation.passes
    s = mirror(variation.arm)
    board = (round(s * float(rng.uniform(0.03, 0.05)), 4), round(float(rng.uniform(0.57, 0.6)), 4))
    for _ in range(500):
        shape = SHAPES[int(rng.integers(len(SHAPES)))]
        size = round(float(rng.uniform(0.07, 0.13)), 4)
        rotation = round(float(rng.uniform(-0.5, 0.5)), 4)
        lines = _ink_points(shape, size, rotation, (0.0, 0.0))
        if len(_lanes(lines)) == lanes:
            break
    else:
        raise VariationError(f"no drawing of the shapes {', '.join(SHAPES)} is {lanes} lanes deep")
    points = np.concatenate(lines)
    reach = sorted(s * x for x in _REACH_X)
    y_low, y_high = board[1] - BOARD_HALF[1] + 0.05, min(board[1] + BOARD_HALF[1] - 0.05, _REACH_Y)
    centre = (
        round(float(rng.uniform(reach[0] - points[:, 0].min(), reach[1] - points[:, 0].max())), 4),
        round(float(rng.uniform(y_low - points[:, 1].min(), y_high - points[:, 1].max())), 4),
    )
    eraser = (
        round(s * float(rng.uniform(0.13, 0.2)), 4),
        round(float(rng.uniform(0.36, board[1] - BOARD_HALF[1] - ERASER_HALF[1] - 0.015)), 4),
    )
    pen = _pen_beside(board, s, rng)
    footprint = [(*board, 0.25), (*eraser, 0.07), (*pen, 0.07), *model.base_discs]
    return dataclasses.replace(
        variation,
        marker=choose_str("marker", None, tuple(MARKERS), rng),  # type: ignore[arg-type]
        board_xy=board,
        eraser_xy=eraser,
        marker_xy=pen,
        shape=shape,
        size=size,
        rotation=rotation,
        centre=centre,
        distractors=scene.sample_distractors(rng, footprint),
    )


def ink_newtons(variation: WipeBoardVariation) -> float:
    """[N] the felt must press on this drawing's ink: dry if the person wiped it firmly."""
    return DRY_INK_NEWTONS if min(variation.wipe_forces) >= FIRM_FORCE else FRESH_INK_NEWTONS


class InkJudge:
    """Wipes ink marks off under the pressed felt as the trial runs; success is the share wiped.

    A mark goes when the felt lies over it while its press on the board, smoothed over
    ``_PRESS_TIME``, is at least the ink's threshold (``ink_newtons``).
    """

    def __init__(self, variation: WipeBoardVariation, sim: Simulation) -> None:
        model = sim.model
        self.sim = sim
        self.threshold = ink_newtons(variation)
        self.felt = model.geom("eraser_felt").id
        self.surface = model.geom("board_surface").id
        self.ink = np.array([model.geom(f"ink_{k:03d}").id for k in range(len(ink_segments(variation)))])
        self.centres = np.array([[x, y] for x, y, _, _ in ink_segments(variation)])
        self.wiped = np.zeros(len(self.ink), dtype=bool)
        self.press = 0.0  # [N] the felt's press on the board, smoothed over ``_PRESS_TIME``
        self.peak = 0.0
        self._steps = 0
        self._wrench = np.zeros(6)
        sim.observers.append(self._observe)

    def _observe(self, sim: Simulation) -> None:
        self._steps += 1
        if self._steps % _JUDGE_EVERY:
            return
        data, pair = sim.data, {self.felt, self.surface}
        press = 0.0
        for i in range(data.ncon):
            if {int(data.contact.geom1[i]), int(data.contact.geom2[i])} == pair:
                mujoco.mj_contactForce(sim.model, data, i, self._wrench)
                press += abs(self._wrench[0])
        self.press += (press - self.press) * _JUDGE_EVERY * sim.model.opt.timestep / _PRESS_TIME
        self.peak = max(self.peak, self.press)
        if self.press < self.threshold:
            return
        felt = data.geom(self.felt)
        axes = felt.xmat.reshape(3, 3)[:2, :2]
        local = np.abs((self.centres - felt.xpos[:2]) @ axes)
        under = (local[:, 0] <= ERASER_HALF[0]) & (local[:, 1] <= ERASER_HALF[1]) & ~self.wiped
        if under.any():
            self.wiped |= under
            sim.model.geom_rgba[self.ink[under], 3] = 0.0

    def outcome(self) -> Outcome:
        """Success when ``WIPED_SHARE`` of the ink marks are gone."""
        share = float(self.wiped.mean())
        left = self.centres[~self.wiped]
        measures = {
            "wiped_share": round(share, 3),
            "ink_marks": len(self.wiped),
            "ink_newtons": self.threshold,
            "peak_press_newtons": round(self.peak, 2),
            "ink_left_y": [round(float(left[:, 1].min()), 3), round(float(left[:, 1].max()), 3)]
            if len(left)
            else None,
        }
        success = share >= WIPED_SHARE
        detail = (
            f"{share:.0%} of the ink wiped off (needed {WIPED_SHARE:.0%}); the felt pressed at most "
            f"{self.peak:.1f} N, the ink needs {self.threshold:.1f} N"
        )
        return Outcome(success, detail, measures)


def oracle(variation: WipeBoardVariation) -> str:
    """Grasp the eraser lightly, wipe right and left lane by lane with the demonstration's force, let go."""
    arm, force = variation.arm, round(float(np.mean(variation.wipe_forces)))
    strokes = len(variation.wipe_forces)
    right, left = f"Wipe('{arm}', 'board', {force}, 'right')", f"Wipe('{arm}', 'board', {force}, 'left')"
    lines = [
        "from skills import Grasp, Release, Wipe",
        f"Grasp('{arm}', 'eraser', {round(variation.grasp_force)})",
    ]
    if strokes // 2 > 1:
        lines += [f"for _ in range({strokes // 2}):", f"    {right}", f"    {left}"]
    else:
        lines += [right, left][: 2 * (strokes // 2)]
    if strokes % 2:
        lines.append(right)
    lines.append(f"Release('{arm}')")
    return "\n".join(lines) + "\n"


TASK = module_task(
    __name__,
    summary="wipe a red or blue marker drawing off a whiteboard with an eraser, pressing hard enough",
    tags=frozenset({"robot"}),
    force_modality="emg",
    objects=("board", "ink", "eraser", "marker"),
    aliases={
        "board": ("whiteboard", "white_board", "surface"),
        "ink": ("marker_ink", "drawing", "scribble", "writing"),
        "eraser": ("sponge", "duster", "board_eraser", "wiper"),
        "marker": ("pen", "marker_pen", "felt_pen"),
    },
    overrides=(
        Override("marker", str, "ink colour: red or blue"),
        Override("shape", str, f"the drawing: {', '.join(SHAPES)}"),
        Override("arm", str, "the wiping arm: left or right"),
    ),
    variation_type=WipeBoardVariation,
    judge=InkJudge,
)
