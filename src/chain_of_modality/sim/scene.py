"""The scene every task is built on: gym-aloha's ALOHA table, a floor, and placement helpers.

The table, its mesh and the lights come from the installed ``gym-aloha`` package
(``gym_aloha/assets/scene.xml``, Apache-2.0, from the ALOHA / ACT project), loaded from
site-packages and never copied here. The scene has no robot: the human demonstrations use it
as it is, and the robot backend attaches its arms to the same spec.

Coordinates: metres and radians, z up, the table top at z = 0; the person sits at the near edge (small y)
facing +y, so their left is -x.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import mujoco
import numpy as np

from chain_of_modality.errors import VariationError
from chain_of_modality.sim.assets import gym_aloha_assets

TABLE_TOP_Z = 0.0
"""Height of the table top [m]."""

TABLE_CENTER = (0.0, 0.6)
"""(x, y) of the table's centre [m] (gym-aloha's ``table`` body)."""

TABLE_HALF_SIZE = (0.6096, 0.381)
"""Half extents (x, y) of the table top [m] (from ``tabletop.stl``, scaled to metres)."""

TABLE_NEAR_EDGE_Y = TABLE_CENTER[1] - TABLE_HALF_SIZE[1]
"""y of the table edge the person sits at [m]."""

WORKSPACE = ((-0.22, 0.22), (0.36, 0.66))
"""((x_min, x_max), (y_min, y_max)) [m] where task objects go: in reach of a seated person and
of both ALOHA arms (bases at x = -0.469 and 0.469, y = 0.5)."""

HAND_REST = {"left": (-0.2, 0.33), "right": (0.2, 0.33)}
"""Where the person's palms rest on the table between actions, (x, y) [m]."""

_REST_KEEP_OUT = (0.02, 0.04, 0.07)  # [m] rest zone: inwards and forwards of the palm, radius
_TABLE_HEIGHT = 0.75  # [m] from the floor to the table top
_LEG_HALF_SIZE = 0.025  # [m]
_TABLE_THICKNESS = 0.03  # [m] of gym-aloha's table top
_ROBOT_CAMERA = "front_close"  # gym-aloha camera that targets a robot body: removed without the robot
_FLOOR_RGBA = (0.42, 0.40, 0.38, 1.0)
_WALL_RGBA = (0.78, 0.76, 0.72, 1.0)
_TABLE_RGBA = (0.2, 0.2, 0.2, 1.0)  # gym-aloha's table colour, for the legs
_WALL_Y = 1.7  # [m]
_PLACEMENT_TRIES = 300  # draws per object
_LAYOUT_RESTARTS = 20


def table_spec() -> mujoco.MjSpec:
    """A new spec of the ALOHA table scene without the robot, plus a floor, table legs and a wall.

    Returns:
        The spec, with gym-aloha's table (body ``table``), its lights and cameras (``top``,
        ``angle``, ``left_pillar``, ``right_pillar``).
    """
    assets = gym_aloha_assets()
    # scene.xml is a <mujocoinclude> fragment, so it is included into an empty model.
    spec = mujoco.MjSpec.from_string(
        f'<mujoco model="aloha_table"><compiler meshdir="{assets}"/>'
        f'<include file="{assets / "scene.xml"}"/></mujoco>'
    )
    spec.delete(spec.camera(_ROBOT_CAMERA))
    spec.compiler.degree = False  # every angle this package gives MuJoCo is in radians
    world = spec.worldbody
    world.add_geom(
        name="floor",
        type=mujoco.mjtGeom.mjGEOM_PLANE,
        pos=[0, TABLE_CENTER[1], -_TABLE_HEIGHT],
        size=[3, 3, 0.1],
        rgba=_FLOOR_RGBA,
    )
    world.add_geom(
        name="wall",
        type=mujoco.mjtGeom.mjGEOM_BOX,
        pos=[0, _WALL_Y, 0.4],
        size=[3, 0.02, 1.5],
        rgba=_WALL_RGBA,
        contype=0,
        conaffinity=0,
    )
    table = spec.body("table")
    # Collisions with the table top's thin mesh hull come out hundreds of millimetres deep for
    # some object positions (MuJoCo's convex-convex search on a 30 mm slab), so the slab collides
    # as the box it is, and the mesh is only drawn.
    top = spec.geom("table")
    top.contype = top.conaffinity = 0
    table.add_geom(
        name="table_top",
        type=mujoco.mjtGeom.mjGEOM_BOX,
        pos=[0, 0, -_TABLE_THICKNESS / 2],
        size=[TABLE_HALF_SIZE[0], TABLE_HALF_SIZE[1], _TABLE_THICKNESS / 2],
        rgba=[0, 0, 0, 0],
        group=4,
    )
    inset = 0.06
    for sx in (-1, 1):
        for sy in (-1, 1):
            table.add_geom(
                name=f"table_leg_{'l' if sx < 0 else 'r'}{'f' if sy < 0 else 'b'}",
                type=mujoco.mjtGeom.mjGEOM_BOX,
                pos=[
                    sx * (TABLE_HALF_SIZE[0] - inset),
                    sy * (TABLE_HALF_SIZE[1] - inset),
                    -_TABLE_HEIGHT / 2,
                ],
                size=[_LEG_HALF_SIZE, _LEG_HALF_SIZE, _TABLE_HEIGHT / 2 - 0.015],
                rgba=_TABLE_RGBA,
                contype=0,
                conaffinity=0,
            )
    return spec


@dataclass(frozen=True)
class Distractor:
    """A task-irrelevant object on the table.

    Attributes:
        kind: one of ``DISTRACTOR_KINDS``; also the body name.
        x: [m].
        y: [m].
        yaw: [rad].
        rgba: colour.
    """

    kind: str
    x: float
    y: float
    yaw: float
    rgba: tuple[float, float, float, float]


DISTRACTOR_KINDS: Mapping[str, float] = {
    "mug": 0.05,
    "book": 0.12,
    "phone": 0.08,
    "tape_roll": 0.05,
    "tin": 0.045,
}
"""Distractor kind -> footprint radius [m]."""

_DISTRACTOR_RGBA = (
    (0.85, 0.85, 0.82, 1.0),
    (0.15, 0.35, 0.6, 1.0),
    (0.55, 0.2, 0.25, 1.0),
    (0.3, 0.5, 0.3, 1.0),
    (0.9, 0.75, 0.3, 1.0),
    (0.12, 0.12, 0.14, 1.0),
)
_CYLINDER, _BOX = mujoco.mjtGeom.mjGEOM_CYLINDER, mujoco.mjtGeom.mjGEOM_BOX
# Each distractor's geoms: (kind, name, type, size, pos, rgba, mass); rgba None is the distractor's
# colour, mass None MuJoCo's default density.
_DISTRACTOR_GEOMS = (
    ("mug", "mug_body", _CYLINDER, (0.04, 0.045, 0), (0, 0, 0.045), None, 0.3),
    ("mug", "mug_handle", _BOX, (0.012, 0.006, 0.028), (0.05, 0, 0.05), None, 0.02),
    ("mug", "mug_coffee", _CYLINDER, (0.035, 0.001, 0), (0, 0, 0.085), (0.25, 0.14, 0.07, 1), None),
    ("book", "book_cover", _BOX, (0.105, 0.075, 0.014), (0, 0, 0.014), None, 0.4),
    ("book", "book_pages", _BOX, (0.1, 0.076, 0.011), (0.006, 0, 0.014), (0.95, 0.93, 0.86, 1), None),
    ("phone", "phone_case", _BOX, (0.075, 0.036, 0.004), (0, 0, 0.004), None, 0.18),
    ("phone", "phone_screen", _BOX, (0.07, 0.032, 0.0005), (0, 0, 0.0085), (0.05, 0.06, 0.08, 1), None),
    ("tape_roll", "tape_outer", _CYLINDER, (0.045, 0.012, 0), (0, 0, 0.012), None, 0.1),
    ("tape_roll", "tape_core", _CYLINDER, (0.028, 0.0125, 0), (0, 0, 0.012), (0.76, 0.62, 0.42, 1), None),
    ("tin", "tin_body", _CYLINDER, (0.038, 0.05, 0), (0, 0, 0.05), None, 0.35),
    ("tin", "tin_lid", _CYLINDER, (0.039, 0.004, 0), (0, 0, 0.1), (0.75, 0.75, 0.78, 1), None),
)
_DISTRACTOR_REGIONS = (((-0.5, -0.3), (0.3, 0.85)), ((0.3, 0.5), (0.3, 0.85)), ((-0.3, 0.3), (0.74, 0.88)))


def sample_positions(
    rng: np.random.Generator,
    radii: Sequence[float],
    region: tuple[tuple[float, float], tuple[float, float]] = WORKSPACE,
    occupied: Sequence[tuple[float, float, float]] = (),
    gap: float = 0.03,
) -> list[tuple[float, float]]:
    """Non-overlapping (x, y) positions for objects of the given footprint radii.

    Args:
        rng: random source.
        radii: footprint radius of each object [m].
        region: ((x_min, x_max), (y_min, y_max)) for the object centres [m].
        occupied: (x, y, radius) discs already taken [m]; the resting hands' places
            (``HAND_REST``, fingers included) are always taken.
        gap: free space kept between footprints [m].

    Returns:
        One (x, y) per radius, in order.

    Raises:
        VariationError: the objects do not fit (region too small for them).
    """
    for _ in range(_LAYOUT_RESTARTS):  # one object after the other; an unlucky start is redone
        taken = list(occupied) + _rest_zones()
        positions: list[tuple[float, float]] = []
        for radius in radii:
            for _ in range(_PLACEMENT_TRIES):
                x = float(rng.uniform(*region[0]))
                y = float(rng.uniform(*region[1]))
                if all(math.hypot(x - ox, y - oy) >= radius + r + gap for ox, oy, r in taken):
                    taken.append((x, y, radius))
                    positions.append((x, y))
                    break
            else:
                break
        if len(positions) == len(radii):
            return positions
    raise VariationError(f"cannot place {len(radii)} objects apart in the region {region}")


def sample_distractors(
    rng: np.random.Generator, occupied: Sequence[tuple[float, float, float]], count: int | None = None
) -> tuple[Distractor, ...]:
    """0-3 distractor objects (or ``count``) at the sides and back of the table, clear of ``occupied``.

    A distractor that finds no free place is left out.

    Args:
        rng: random source.
        occupied: (x, y, radius) discs of the task objects [m].
        count: how many; None draws 0 to 3.

    Returns:
        The distractors, each kind at most once.
    """
    kinds = list(DISTRACTOR_KINDS)
    n = int(rng.integers(0, 4)) if count is None else count
    chosen = [kinds[i] for i in rng.choice(len(kinds), size=min(n, len(kinds)), replace=False)]
    taken = list(occupied)
    distractors = []
    for kind in chosen:
        radius = DISTRACTOR_KINDS[kind]
        try:
            region = _DISTRACTOR_REGIONS[int(rng.integers(len(_DISTRACTOR_REGIONS)))]
            (x, y) = sample_positions(rng, [radius], region, taken)[0]
        except VariationError:
            continue  # that side of the table is full: one distractor fewer
        taken.append((x, y, radius))
        rgba = _DISTRACTOR_RGBA[int(rng.integers(len(_DISTRACTOR_RGBA)))]
        distractors.append(
            Distractor(kind, round(x, 4), round(y, 4), round(float(rng.uniform(0, math.pi)), 4), rgba)
        )
    return tuple(distractors)


def add_distractors(spec: mujoco.MjSpec, distractors: Sequence[Distractor]) -> None:
    """Add the distractors as static bodies named by their kind."""
    for item in distractors:
        body = spec.worldbody.add_body(
            name=item.kind, pos=[item.x, item.y, TABLE_TOP_Z], quat=yaw_quat(item.yaw)
        )
        for kind, name, shape, size, pos, rgba, mass in _DISTRACTOR_GEOMS:
            if kind != item.kind:
                continue
            weight = {} if mass is None else {"mass": mass}
            body.add_geom(
                name=name, type=shape, size=list(size), pos=list(pos), rgba=list(rgba or item.rgba), **weight
            )


def add_block(
    spec: mujoco.MjSpec, name: str, xy: Sequence[float], geom: str, half: Sequence[float], **options
) -> mujoco.MjsBody:
    """A static body ``name`` on the table top at ``xy`` [m]: a box geom ``geom`` of half extents ``half``.

    ``options`` are the box geom's other attributes (rgba, mass, ...); the body is returned for more geoms.
    """
    body = spec.worldbody.add_body(name=name, pos=[*xy, TABLE_TOP_Z])
    body.add_geom(name=geom, type=mujoco.mjtGeom.mjGEOM_BOX, size=list(half), pos=[0, 0, half[2]], **options)
    return body


def add_capsule(
    body: mujoco.MjsBody, name: str, fromto: Sequence[float], radius: float, rgba: Sequence[float], **options
) -> None:
    """A capsule geom of ``radius`` [m] along ``fromto`` (x, y, z from, x, y, z to) [m], in ``body``'s frame.

    ``options`` are the geom's other attributes (mass, contype, ...).
    """
    body.add_geom(
        name=name,
        type=mujoco.mjtGeom.mjGEOM_CAPSULE,
        fromto=list(fromto),
        size=[radius, 0, 0],
        rgba=list(rgba),
        **options,
    )


def _rest_zones() -> list[tuple[float, float, float]]:
    """(x, y, radius) discs of the resting hands with their fingers, which pointing forward and inwards."""
    inward, forward, radius = _REST_KEEP_OUT
    return [(x - math.copysign(inward, x), y + forward, radius) for x, y in HAND_REST.values()]


def yaw_quat(yaw: float) -> list[float]:
    """Quaternion (w, x, y, z) of a rotation by ``yaw`` [rad] about +z."""
    return [math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2)]
