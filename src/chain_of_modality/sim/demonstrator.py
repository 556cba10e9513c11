"""The demonstrator: a seated person's torso, arms and two hands with jointed fingers, as MjSpec bodies.

Each hand is a mocap body (``left_hand``, ``right_hand``) whose frame has its origin at the wrist,
x along the fingers, z out of the back of the hand and y towards the thumb for the right hand
(away from it for the left). Fingers are capsule chains on hinge joints that all follow one
*closure* value in [0, 1] (open to closed); :class:`HandKinematics` maps the gap between the thumb
and middle finger pads to that closure and tells where the hand's anchors are. Forearms and upper
arms are mocap capsules posed by a two-link arm model from the shoulders to the wrists.

Sizes are an adult's (palm 10 cm, middle finger 9 cm), scaled by the demonstrator's hand size.
Named sites per hand: ``{side}_thumb_tip``, ``{side}_middle_tip``, ``{side}_middle_knuckle``,
``{side}_palm`` (centre of the palm's inner surface).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np

from chain_of_modality.plan.skills import ARMS

SHOULDER_HALF_WIDTH = 0.19
"""Half the distance between the shoulder joints [m]."""

SHOULDER_Y = 0.08
"""y of the shoulder joints [m]: the person sits with the chest at the table's near edge."""

SHOULDER_Z = 0.40
"""Height of the shoulder joints above the table top [m]."""

UPPER_ARM_LENGTH = 0.29
"""Shoulder to elbow [m] (before hand-size scaling)."""

FOREARM_LENGTH = 0.26
"""Elbow to wrist [m] (before hand-size scaling)."""

SKIN_TONES = (
    (0.96, 0.80, 0.69),
    (0.92, 0.72, 0.58),
    (0.85, 0.64, 0.49),
    (0.76, 0.55, 0.40),
    (0.62, 0.43, 0.30),
    (0.47, 0.31, 0.21),
    (0.34, 0.22, 0.15),
)
"""Base skin colours (RGB, light to dark) that a demonstrator's skin is drawn around."""

_SLEEVE_COLOURS = (
    (0.15, 0.2, 0.35),
    (0.55, 0.1, 0.12),
    (0.2, 0.2, 0.22),
    (0.75, 0.75, 0.72),
    (0.2, 0.4, 0.3),
)
_HAIR_COLOURS = ((0.08, 0.06, 0.05), (0.25, 0.16, 0.09), (0.45, 0.3, 0.15), (0.7, 0.58, 0.38))
_ARMBAND_RGBA = (0.05, 0.05, 0.06, 1.0)
_SKIN = "skin"  # material name

# Fingers: name, knuckle (x, y) in the hand frame of a right hand [m], phalanx lengths [m], radius [m].
# Three phalanges with the adult proportions (about 1 : 0.62 : 0.45), so a hand tracker sees the
# knuckle, middle and end joints it expects.
_FINGERS = (
    ("index", (0.090, 0.026), (0.042, 0.025, 0.020), 0.0088),
    ("middle", (0.093, 0.008), (0.046, 0.029, 0.021), 0.0092),
    ("ring", (0.090, -0.010), (0.043, 0.027, 0.020), 0.0086),
    ("little", (0.082, -0.027), (0.034, 0.020, 0.018), 0.0076),
)
_PHALANX_TAPER = (1.0, 0.93, 0.86)  # radius of each phalanx relative to the finger's
_FINGER_REST = (0.14, 0.16, 0.08)  # flexion [rad] of the three joints of an open, relaxed hand
_FINGER_FLEX = (0.95, 1.15, 0.6)  # added flexion [rad] at closure 1
_FINGER_CURVE = 0.6  # flexion grows as closure ** this: fingers curl early, wrapping round objects
_THUMB_BASE = (0.022, 0.024, -0.012)  # CMC joint in the hand frame of a right hand [m]
_THUMB_DIRECTION = (0.62, 0.70, -0.35)  # thumb metacarpal direction of an open right hand
_THUMB_SEGMENTS = ((0.042, 0.0118), (0.033, 0.0103), (0.028, 0.0094))  # (length, radius) [m]
_THUMB_OPPOSITION = (0.15, 0.95)  # opposition [rad] at closure 0 and its increase at closure 1
_THUMB_CURVE = 1.5  # and as closure ** this: the thumb stays abducted for large objects
_THUMB_FLEX = ((0.05, 0.25), (0.05, 0.45))  # (rest, increase) of the MCP and IP flexion [rad]
_PALM_HALF = (0.052, 0.043, 0.016)  # ellipsoid half sizes [m]
_PALM_CENTRE_X = 0.048
_FOREARM_RADII = (0.027, 0.035)  # at the wrist and near the elbow [m]
_UPPER_ARM_RADIUS = 0.043
_CLOSURE_SAMPLES = 81
_MAX_STRETCH = 0.97  # share of the arm's length a person reaches before leaning forward
# Per finger joint (order of finger_joint_names): angle [rad] at closure 0 and its increase at closure 1.
_JOINT_REST = np.array([*_FINGER_REST * len(_FINGERS), _THUMB_OPPOSITION[0], *(r for r, _ in _THUMB_FLEX)])
_JOINT_FLEX = np.array([*_FINGER_FLEX * len(_FINGERS), _THUMB_OPPOSITION[1], *(f for _, f in _THUMB_FLEX)])
_JOINT_CURVE = np.array([_FINGER_CURVE] * (len(_FINGER_REST) * len(_FINGERS)) + [_THUMB_CURVE] * 3)
_SKIN_SPECULAR = 0.12  # skin is matt: little of the plastic highlight of MuJoCo's default material
_SKIN_SHININESS = 0.15


@dataclass(frozen=True)
class Demonstrator:
    """What the person looks like.

    Attributes:
        skin: RGB of the skin, 0..1.
        sleeve: RGB of the shirt.
        hair: RGB of the hair.
        hand_scale: size of hands and arms relative to an average adult's (0.9 - 1.1).
    """

    skin: tuple[float, float, float]
    sleeve: tuple[float, float, float]
    hair: tuple[float, float, float]
    hand_scale: float


def sample_demonstrator(rng: np.random.Generator) -> Demonstrator:
    """A random person: skin tone around one of ``SKIN_TONES``, shirt, hair and hand size."""
    base = np.array(SKIN_TONES[int(rng.integers(len(SKIN_TONES)))])
    skin = np.clip(base * rng.uniform(0.94, 1.06) + rng.normal(0, 0.015, 3), 0, 1)
    sleeve = _SLEEVE_COLOURS[int(rng.integers(len(_SLEEVE_COLOURS)))]
    hair = _HAIR_COLOURS[int(rng.integers(len(_HAIR_COLOURS)))]
    return Demonstrator(
        skin=tuple(round(float(v), 4) for v in skin),
        sleeve=sleeve,
        hair=hair,
        hand_scale=round(float(rng.uniform(0.9, 1.1)), 4),
    )


def mirror(side: str) -> float:
    """+1 for the right hand, -1 for the left: the sign of the thumb side along the hand frame's y."""
    return 1.0 if side == "right" else -1.0


def shoulder(side: str) -> np.ndarray:
    """(3,) world position of the shoulder joint [m]."""
    return np.array([mirror(side) * SHOULDER_HALF_WIDTH, SHOULDER_Y, SHOULDER_Z])


def add_demonstrator(spec: mujoco.MjSpec, person: Demonstrator, armband: str | None) -> None:
    """Add the person: torso and head (body ``person``), both arms and hands.

    Args:
        spec: the scene.
        person: appearance.
        armband: arm wearing the EMG armband (drawn on its forearm), or None.
    """
    skin = [*person.skin, 1.0]
    _add_skin(spec, skin)
    _add_torso(spec, person)
    for side in ARMS:
        _add_arm(spec, side, person, skin, armband == side)
        _add_hand(spec.worldbody, side, person.hand_scale, skin, mocap=True)


def finger_angles(closure: np.ndarray | float) -> np.ndarray:
    """Joint angles [rad] for closures: (..., n_joints), joints in the order of :func:`finger_joint_names`."""
    c = np.clip(np.asarray(closure, dtype=float), 0.0, 1.0)[..., None]
    return _JOINT_REST + c**_JOINT_CURVE * _JOINT_FLEX


def finger_joint_names(side: str) -> tuple[str, ...]:
    """Names of one hand's finger joints, in the order of :func:`finger_angles`."""
    names = [f"{side}_{finger}_{k}" for finger, *_ in _FINGERS for k in range(1, len(_FINGER_REST) + 1)]
    names += [f"{side}_thumb_{k}" for k in (0, 1, 2)]
    return tuple(names)


class HandKinematics:
    """Where a hand's anchors are for a closure, from forward kinematics of the hand model.

    Built once per hand size: the hand is compiled alone and swept through its closure range.
    Positions are in the hand frame of a right hand; the left hand's are mirrored in y.

    Attributes:
        closures: (k,) the closures sampled.
        pad: flesh between the thumb and middle fingertip sites and their pads, together [m]:
            the gap between the pads is the sites' distance minus this.
    """

    def __init__(self, hand_scale: float) -> None:
        spec = mujoco.MjSpec()
        _add_skin(spec, [1, 1, 1, 1])
        _add_hand(spec.worldbody, "right", hand_scale, [1, 1, 1, 1], mocap=False)
        model = spec.compile()
        data = mujoco.MjData(model)
        addresses = [model.joint(name).qposadr[0] for name in finger_joint_names("right")]
        self.closures = np.linspace(0.0, 1.0, _CLOSURE_SAMPLES)
        sites = ("right_thumb_tip", "right_middle_tip", "right_palm", "right_middle_knuckle")
        table = np.empty((_CLOSURE_SAMPLES, len(sites), 3))
        for i, closure in enumerate(self.closures):
            data.qpos[addresses] = finger_angles(closure)
            mujoco.mj_kinematics(model, data)
            for j, site in enumerate(sites):
                table[i, j] = data.site(site).xpos
        self._thumb, self._middle, self._palm, self._knuckle = (table[:, j] for j in range(len(sites)))
        self.pad = hand_scale * (_THUMB_SEGMENTS[2][1] + _FINGERS[1][3] * _PHALANX_TAPER[-1])
        gap = np.linalg.norm(self._thumb - self._middle, axis=1) - self.pad
        # The gap shrinks as the hand closes; keep the monotonic part for the inverse map.
        last = int(np.argmin(gap))
        self._gap = gap[: last + 1]
        self._gap_closures = self.closures[: last + 1]

    @property
    def gap_range(self) -> tuple[float, float]:
        """(smallest, largest) gap between the thumb and middle finger pads [m]."""
        return float(self._gap[-1]), float(self._gap[0])

    def closure_for_gap(self, gap: np.ndarray | float) -> np.ndarray:
        """Closure that leaves ``gap`` [m] between the pads (clamped to what the hand can do)."""
        # np.interp needs increasing x: the gap falls as the closure rises.
        return np.interp(gap, self._gap[::-1], self._gap_closures[::-1])

    def anchor(self, name: str, closure: np.ndarray | float, side: str) -> np.ndarray:
        """Anchor position in the hand frame [m].

        Args:
            name: ``"grip"``, ``"middle_tip"`` or ``"palm"``.
            closure: scalar or (n,).
            side: ``"left"`` or ``"right"``.

        Returns:
            (3,) or (n, 3).
        """
        if name == "grip":
            points = (self._thumb + self._middle) / 2
        elif name == "middle_tip":
            points = self._middle
        elif name == "palm":
            points = self._palm
        else:
            raise ValueError(f"unknown anchor {name!r}")
        c = np.asarray(closure, dtype=float)
        out = np.stack([np.interp(c, self.closures, points[:, k]) for k in range(3)], axis=-1)
        out[..., 1] *= mirror(side)
        return out


@functools.lru_cache(maxsize=8)
def hand_kinematics(hand_scale: float) -> HandKinematics:
    """Cached :class:`HandKinematics` for a hand size."""
    return HandKinematics(hand_scale)


def leaning_shoulder(shoulder_point: np.ndarray, wrist: np.ndarray, scale: float) -> np.ndarray:
    """The shoulder of a person leaning towards a wrist beyond arm's reach.

    Args:
        shoulder_point: (3,) the shoulder sitting upright [m].
        wrist: (3,) [m].
        scale: the demonstrator's size factor.

    Returns:
        (3,) the shoulder moved horizontally towards the wrist until the arm reaches it at
        ``_MAX_STRETCH`` of its length (unchanged when the wrist is within reach).
    """
    reach = _MAX_STRETCH * (UPPER_ARM_LENGTH + FOREARM_LENGTH) * scale
    offset = wrist - shoulder_point
    excess = float(np.linalg.norm(offset)) - reach
    if excess <= 0:
        return shoulder_point
    horizontal = np.array([offset[0], offset[1], 0.0])
    horizontal /= max(float(np.linalg.norm(horizontal)), 1e-9)
    # Solve |offset - t * horizontal| = reach for the shift t along the floor.
    along = float(offset @ horizontal)
    t = along - math.sqrt(max(along**2 - (float(offset @ offset) - reach**2), 0.0))
    return shoulder_point + max(t, 0.0) * horizontal


def elbow_position(shoulder_point: np.ndarray, wrist: np.ndarray, side: str, scale: float) -> np.ndarray:
    """Elbow of a two-link arm from the shoulder to the wrist, the elbow hanging down and out.

    Args:
        shoulder_point: (3,) [m].
        wrist: (3,) [m].
        side: which arm; its elbow swings outwards.
        scale: the demonstrator's size factor.

    Returns:
        (3,) elbow position [m]; with the wrist out of reach the arm is straight towards it.
    """
    upper, lower = UPPER_ARM_LENGTH * scale, FOREARM_LENGTH * scale
    reach = wrist - shoulder_point
    distance = float(np.linalg.norm(reach))
    axis = reach / max(distance, 1e-9)
    d = min(max(distance, abs(upper - lower) + 1e-6), upper + lower - 1e-6)
    along = (upper**2 + d**2 - lower**2) / (2 * d)
    height = math.sqrt(max(upper**2 - along**2, 0.0))
    pole = np.array([mirror(side) * 1.0, -0.2, -0.7])
    pole -= axis * float(pole @ axis)
    pole /= max(float(np.linalg.norm(pole)), 1e-9)
    return shoulder_point + axis * along + pole * height


def segment_pose(start: np.ndarray, end: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Mocap pose of a limb segment: origin at ``end``, local x from ``start`` to ``end``.

    Returns:
        (position (3,), quaternion (4,) w, x, y, z).
    """
    x = end - start
    x /= max(float(np.linalg.norm(x)), 1e-9)
    helper = np.array([0.0, 0.0, 1.0]) if abs(x[2]) < 0.9 else np.array([0.0, 1.0, 0.0])
    y = np.cross(helper, x)
    y /= np.linalg.norm(y)
    z = np.cross(x, y)
    quat = np.empty(4)
    mujoco.mju_mat2Quat(quat, np.column_stack([x, y, z]).ravel())
    return end.copy(), quat


def _add_torso(spec: mujoco.MjSpec, person: Demonstrator) -> None:
    sleeve = [*person.sleeve, 1.0]
    skin = [*person.skin, 1.0]
    body = spec.worldbody.add_body(name="person", pos=[0, SHOULDER_Y, SHOULDER_Z])
    _visual_geom(
        body,
        "person_chest",
        mujoco.mjtGeom.mjGEOM_ELLIPSOID,
        sleeve,
        size=[SHOULDER_HALF_WIDTH * 0.95, 0.1, 0.3],
        pos=[0, -0.01, -0.22],
    )
    _visual_geom(
        body,
        "person_shoulders",
        mujoco.mjtGeom.mjGEOM_CAPSULE,
        sleeve,
        fromto=[-SHOULDER_HALF_WIDTH, 0, 0, SHOULDER_HALF_WIDTH, 0, 0],
        size=[0.055, 0, 0],
    )
    _skin_geom(
        body,
        "person_neck",
        mujoco.mjtGeom.mjGEOM_CAPSULE,
        skin,
        fromto=[0, -0.01, 0.02, 0, -0.01, 0.12],
        size=[0.045, 0, 0],
    )
    _visual_geom(
        body,
        "person_head",
        mujoco.mjtGeom.mjGEOM_ELLIPSOID,
        [*person.hair, 1.0],
        size=[0.075, 0.09, 0.1],
        pos=[0, -0.02, 0.22],
    )


def _add_arm(spec: mujoco.MjSpec, side: str, person: Demonstrator, skin: list[float], armband: bool) -> None:
    scale = person.hand_scale
    capsule = mujoco.mjtGeom.mjGEOM_CAPSULE
    upper = spec.worldbody.add_body(name=f"{side}_upper_arm", mocap=True)
    _visual_geom(
        upper,
        f"{side}_upper_arm",
        capsule,
        [*person.sleeve, 1.0],
        fromto=[-UPPER_ARM_LENGTH * scale, 0, 0, 0, 0, 0],
        size=[_UPPER_ARM_RADIUS * scale, 0, 0],
    )
    forearm = spec.worldbody.add_body(name=f"{side}_forearm", mocap=True)
    length = FOREARM_LENGTH * scale
    _skin_geom(
        forearm,
        f"{side}_forearm_wrist",
        capsule,
        skin,
        fromto=[-0.55 * length, 0, 0, -0.012, 0, 0],
        size=[_FOREARM_RADII[0] * scale, 0, 0],
    )
    _skin_geom(
        forearm,
        f"{side}_forearm_elbow",
        capsule,
        skin,
        fromto=[-length, 0, 0, -0.5 * length, 0, 0],
        size=[_FOREARM_RADII[1] * scale, 0, 0],
    )
    if armband:
        _visual_geom(
            forearm,
            f"{side}_armband",
            mujoco.mjtGeom.mjGEOM_CYLINDER,
            _ARMBAND_RGBA,
            fromto=[-0.78 * length, 0, 0, -0.66 * length, 0, 0],
            size=[_FOREARM_RADII[1] * scale + 0.004, 0, 0],
        )


def _add_hand(parent: mujoco.MjsBody, side: str, scale: float, skin: list[float], *, mocap: bool) -> None:
    ys = mirror(side)
    capsule = mujoco.mjtGeom.mjGEOM_CAPSULE
    hand = parent.add_body(name=f"{side}_hand", mocap=mocap)
    _skin_geom(
        hand,
        f"{side}_palm",
        mujoco.mjtGeom.mjGEOM_ELLIPSOID,
        skin,
        size=[s * scale for s in _PALM_HALF],
        pos=[_PALM_CENTRE_X * scale, 0, 0],
    )
    hand.add_site(
        name=f"{side}_palm", pos=[_PALM_CENTRE_X * scale, 0, -_PALM_HALF[2] * scale], size=[0.004, 0, 0]
    )
    for finger, (kx, ky), lengths, radius in _FINGERS:
        body = hand
        pos = [kx * scale, ys * ky * scale, 0.0]
        if finger == "middle":
            hand.add_site(name=f"{side}_middle_knuckle", pos=pos, size=[0.004, 0, 0])
        for k, length in enumerate(lengths, 1):
            r = radius * scale * _PHALANX_TAPER[k - 1]
            body = body.add_body(name=f"{side}_{finger}_{k}", pos=pos)
            body.add_joint(name=f"{side}_{finger}_{k}", type=mujoco.mjtJoint.mjJNT_HINGE, axis=[0, 1, 0])
            _skin_geom(
                body,
                f"{side}_{finger}_{k}",
                capsule,
                skin,
                fromto=[0, 0, 0, length * scale, 0, 0],
                size=[r, 0, 0],
            )
            pos = [length * scale, 0.0, 0.0]
        if finger == "middle":
            body.add_site(name=f"{side}_middle_tip", pos=pos, size=[0.004, 0, 0])
    _add_thumb(hand, side, scale, skin)


def _add_thumb(hand: mujoco.MjsBody, side: str, scale: float, skin: list[float]) -> None:
    ys = mirror(side)
    direction = np.array(_THUMB_DIRECTION) * [1, ys, 1]
    x = direction / np.linalg.norm(direction)
    z = np.array([0.0, 0.0, 1.0]) - x * x[2]
    z /= np.linalg.norm(z)
    y = np.cross(z, x)
    quat = np.empty(4)
    mujoco.mju_mat2Quat(quat, np.column_stack([x, y, z]).ravel())
    base = [_THUMB_BASE[0] * scale, ys * _THUMB_BASE[1] * scale, _THUMB_BASE[2] * scale]
    # Opposition turns the thumb about the hand's long axis, from beside the palm to under it.
    body = hand.add_body(name=f"{side}_thumb_0", pos=base)
    opposition_axis = np.array([-ys, 0.0, 0.0])
    body.add_joint(name=f"{side}_thumb_0", type=mujoco.mjtJoint.mjJNT_HINGE, axis=opposition_axis)
    pos: Sequence[float] = [0.0, 0.0, 0.0]
    for k, (length, radius) in enumerate(_THUMB_SEGMENTS):
        body = body.add_body(name=f"{side}_thumb_segment_{k}", pos=pos, quat=quat if k == 0 else [1, 0, 0, 0])
        if k:
            body.add_joint(name=f"{side}_thumb_{k}", type=mujoco.mjtJoint.mjJNT_HINGE, axis=[0, 1, 0])
        _skin_geom(
            body,
            f"{side}_thumb_{k}",
            mujoco.mjtGeom.mjGEOM_CAPSULE,
            skin,
            fromto=[0, 0, 0, length * scale, 0, 0],
            size=[radius * scale, 0, 0],
        )
        pos = [length * scale, 0.0, 0.0]
    body.add_site(name=f"{side}_thumb_tip", pos=pos, size=[0.004, 0, 0])


def _add_skin(spec: mujoco.MjSpec, skin: Sequence[float]) -> None:
    """The matt ``skin`` material that every skin-coloured geom uses."""
    spec.add_material(name=_SKIN, rgba=list(skin), specular=_SKIN_SPECULAR, shininess=_SKIN_SHININESS)


def _visual_geom(
    parent: mujoco.MjsBody, name: str, kind: mujoco.mjtGeom, rgba: Sequence[float], **shape: Any
) -> None:
    """Add a geom that is seen but collides with nothing (contype and conaffinity 0)."""
    parent.add_geom(name=name, type=kind, rgba=rgba, contype=0, conaffinity=0, **shape)


def _skin_geom(
    parent: mujoco.MjsBody, name: str, kind: mujoco.mjtGeom, skin: Sequence[float], **shape: Any
) -> None:
    """A visual geom of skin: the matt skin material (see :func:`_add_skin`) in the person's colour."""
    _visual_geom(parent, name, kind, skin, material=_SKIN, **shape)
