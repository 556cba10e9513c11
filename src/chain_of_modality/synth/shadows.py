"""Blob shadows: soft dark discs on the table under the hands and forearms.

Real shadow mapping costs about 16 ms a frame on a CPU renderer whatever the map size (the
fragment shading dominates), more than the whole frame budget; without shadows a hand above the
table looks as if it touched it. A blob shadow (a few translucent flattened ellipsoids on the
table top under the caster, wider and fainter as the caster rises) restores that cue for almost
nothing. The blobs are in geom group ``SHADOW_GROUP``, which the label pass hides.
"""

from __future__ import annotations

import mujoco
import numpy as np

from chain_of_modality.plan.skills import ARMS
from chain_of_modality.sim.scene import TABLE_TOP_Z
from chain_of_modality.synth.animate import Animation, mujoco_quat

SHADOW_GROUP = 3
"""Geom group of the blob shadows."""

# part -> (half length, half width) of its blob at the table [m]
_CASTERS = {"hand": (0.065, 0.05), "forearm": (0.13, 0.042)}
_LAYERS = ((1.0, 0.16), (0.7, 0.2), (0.45, 0.22))  # (size factor, alpha) from the soft rim to the core
_LIFT = 0.0006  # [m] above the table top, against z-fighting
_THICKNESS = 0.0002  # [m] half height of a blob
_GROWTH = 1.2  # relative size increase per metre of height
_FADE_HEIGHT = 0.35  # [m] height at which a blob has faded to _MIN_FADE of its darkness
_MIN_FADE = 0.2
_LIGHT_SHIFT = (0.0, 0.25)  # (dx, dy) shift of a blob per metre of height: the light is above the person
_PALM_CENTRE = 0.05  # [m] from the wrist along the fingers


def add_blob_shadows(spec: mujoco.MjSpec) -> None:
    """Add the blob shadow bodies (mocap) of both hands and forearms to the scene."""
    for side in ARMS:
        for part in _CASTERS:
            body = spec.worldbody.add_body(name=f"{side}_{part}_shadow", mocap=True)
            for k, (_, alpha) in enumerate(_LAYERS):
                body.add_geom(
                    name=f"{side}_{part}_shadow_{k}",
                    type=mujoco.mjtGeom.mjGEOM_ELLIPSOID,
                    size=[0.05, 0.05, _THICKNESS],
                    pos=[0, 0, _LIFT + k * 2e-4],
                    rgba=[0, 0, 0, alpha],
                    group=SHADOW_GROUP,
                    contype=0,
                    conaffinity=0,
                )


class BlobShadows:
    """Per-frame placement of the blobs, computed for all frames from the animation.

    Args:
        model: the compiled scene (with :func:`add_blob_shadows`).
        animation: the frames' hand and arm states.
        hand_scale: the demonstrator's size factor.
    """

    def __init__(self, model: mujoco.MjModel, animation: Animation, hand_scale: float) -> None:
        self._bodies: list[int] = []
        self._geoms: list[list[int]] = []
        positions, quats, scales, fades = [], [], [], []
        for side in ARMS:
            hand = animation.hands[side]
            palm = hand.wrist + _PALM_CENTRE * hand_scale * hand.rotation[:, :, 0]
            elbow = animation.elbows[side]
            for part, centre, axis in (
                ("hand", palm, hand.rotation[:, :, 0]),
                ("forearm", (elbow + hand.wrist) / 2, hand.wrist - elbow),
            ):
                self._bodies.append(model.body(f"{side}_{part}_shadow").mocapid[0])
                self._geoms.append([model.geom(f"{side}_{part}_shadow_{k}").id for k in range(len(_LAYERS))])
                height = np.maximum(centre[:, 2] - TABLE_TOP_Z, 0.0)
                shift = np.outer(height, _LIGHT_SHIFT)
                positions.append(np.column_stack([centre[:, :2] + shift, np.full(len(height), TABLE_TOP_Z)]))
                yaw = np.arctan2(axis[:, 1], axis[:, 0])
                rotation = np.zeros((len(yaw), 3, 3))
                rotation[:, 0, 0], rotation[:, 0, 1] = np.cos(yaw), -np.sin(yaw)
                rotation[:, 1, 0], rotation[:, 1, 1] = np.sin(yaw), np.cos(yaw)
                rotation[:, 2, 2] = 1.0
                quats.append(mujoco_quat(rotation))
                half = np.array(_CASTERS[part]) * hand_scale
                scales.append(np.outer(1.0 + _GROWTH * height, half))
                fades.append(np.clip(1.0 - (1.0 - _MIN_FADE) * height / _FADE_HEIGHT, _MIN_FADE, 1.0))
        self._positions, self._quats = positions, quats
        self._scales, self._fades = scales, fades

    def apply(self, model: mujoco.MjModel, data: mujoco.MjData, frame: int) -> None:
        """Place the blobs for a frame (mocap poses in ``data``, sizes and alphas in ``model``)."""
        for i, body in enumerate(self._bodies):
            data.mocap_pos[body] = self._positions[i][frame]
            data.mocap_quat[body] = self._quats[i][frame]
            for geom, (factor, alpha) in zip(self._geoms[i], _LAYERS, strict=True):
                model.geom_size[geom, :2] = factor * self._scales[i][frame]
                model.geom_rgba[geom, 3] = alpha * self._fades[i][frame]
