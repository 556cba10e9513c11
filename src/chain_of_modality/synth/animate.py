"""Kinematic animation: a performance's keyframes turned into the scene's state at every frame.

No physics runs for a human demonstration: hands, arms and objects are posed directly (mocap
bodies and joint positions), then ``mj_kinematics`` places everything for the renderer.
Everything is evaluated for all frames at once when the animation is built.

Hands ease between keyframes with a minimum-jerk profile (the bell-shaped speed of human reaching),
about the anchor of each segment's end keyframe; physiological tremor (8-12 Hz, a fraction of a
millimetre) and slow postural sway (a few millimetres) are added to the wrist. Objects carried in
a hand follow its grip frame, tremor included, so they never slide in the fingers.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import mujoco
import numpy as np
from scipy.spatial.transform import Rotation, Slerp

from chain_of_modality.plan.skills import ARMS
from chain_of_modality.sim.demonstrator import (
    Demonstrator,
    HandKinematics,
    elbow_position,
    finger_angles,
    finger_joint_names,
    hand_kinematics,
    leaning_shoulder,
    segment_pose,
    shoulder,
)
from chain_of_modality.sim.kinematics import euler_matrix, minimum_jerk
from chain_of_modality.sim.performance import Attachment, HandKeyframes, JointKeyframes, Performance

_ANCHORS = ("grip", "middle_tip", "palm")
_TREMOR = ((8.0, 12.0), 0.0004)  # physiological tremor: frequency range [Hz], amplitude [m]
_SWAY = ((0.2, 0.9), 0.0015)  # postural sway: frequency range [Hz], amplitude [m]
_SWAY_ANGLE = 0.01  # [rad] orientation sway amplitude
_COMPONENTS = 3  # sinusoids per noise channel


@dataclass(frozen=True, eq=False)
class HandStates:
    """One hand over time.

    Attributes:
        wrist: (n, 3) wrist position [m].
        rotation: (n, 3, 3) hand-to-world rotation.
        closure: (n,) finger closure 0..1.
    """

    wrist: np.ndarray
    rotation: np.ndarray
    closure: np.ndarray


def mujoco_quat(rotation: np.ndarray) -> np.ndarray:
    """(..., 4) quaternions (w, x, y, z) of (..., 3, 3) rotation matrices."""
    shape = np.shape(rotation)[:-2]
    xyzw = Rotation.from_matrix(np.reshape(rotation, (-1, 3, 3))).as_quat()
    return np.roll(xyzw, 1, axis=-1).reshape(*shape, 4)


class HandTrack:
    """Evaluates one hand's keyframes at any times.

    Args:
        keys: the keyframes.
        side: ``"left"`` or ``"right"``.
        kinematics: the hand's anchor geometry.
        rng: source of this hand's tremor and sway.
    """

    def __init__(
        self, keys: HandKeyframes, side: str, kinematics: HandKinematics, rng: np.random.Generator
    ) -> None:
        self.keys = keys
        self.side = side
        self.kinematics = kinematics
        self._closures = kinematics.closure_for_gap(keys.aperture)
        self._rotations = euler_matrix(keys.euler)
        self._anchor_index = np.array([_ANCHORS.index(a) for a in keys.anchors])
        self._offsets = np.stack([kinematics.anchor(a, self._closures, side) for a in _ANCHORS], axis=1)
        self._noise = [_noise_channels(rng, 3, *band) for band in (_TREMOR, _SWAY)]
        self._angle_noise = _noise_channels(rng, 3, _SWAY[0], _SWAY_ANGLE)

    def states(self, times: np.ndarray) -> HandStates:
        """Wrist, orientation and closure at ``times`` [s] (held before the first and after the last key)."""
        keys = self.keys
        times = np.asarray(times, dtype=float)
        k = len(keys.times)
        if k == 1:
            index = np.zeros(len(times), dtype=int)
            ease = np.zeros(len(times))
            nxt = index
        else:
            index = np.clip(np.searchsorted(keys.times, times, side="right") - 1, 0, k - 2)
            nxt = index + 1
            phase = np.clip((times - keys.times[index]) / (keys.times[nxt] - keys.times[index]), 0.0, 1.0)
            ease = minimum_jerk(phase)
        anchor = self._anchor_index[nxt]
        rows = np.arange(len(times))
        # The segment's start, expressed as the position of the END keyframe's anchor.
        start_offset = self._offsets[index, anchor] - self._offsets[index, self._anchor_index[index]]
        start = keys.points[index] + np.einsum("nij,nj->ni", self._rotations[index], start_offset)
        e = ease[:, None]
        point = start + e * (keys.points[nxt] - start)
        euler = keys.euler[index] + e * (keys.euler[nxt] - keys.euler[index])
        gap = keys.aperture[index] + ease * (keys.aperture[nxt] - keys.aperture[index])
        euler = euler + _evaluate(self._angle_noise, times)
        rotation = euler_matrix(euler)
        closure = self.kinematics.closure_for_gap(gap)
        offsets = np.stack([self.kinematics.anchor(a, closure, self.side) for a in _ANCHORS], axis=1)
        wrist = point - np.einsum("nij,nj->ni", rotation, offsets[rows, anchor])
        for channels in self._noise:
            wrist = wrist + _evaluate(channels, times)
        return HandStates(wrist=wrist, rotation=rotation, closure=closure)

    def grip_frames(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Grip frames (position (n, 3) [m], rotation (n, 3, 3)): the hand frame moved to the grip point."""
        states = self.states(times)
        grip = self.kinematics.anchor("grip", states.closure, self.side)
        return states.wrist + np.einsum("nij,nj->ni", states.rotation, grip), states.rotation


def hand_points(performance: Performance, person: Demonstrator, times: np.ndarray) -> np.ndarray:
    """(n, 2 hands, 4, 3) wrist, palm, grip point and middle fingertip of both hands at ``times`` [m].

    Where the hands go during a performance, for framing the camera before anything is rendered
    (the same keyframes and tremor as :class:`Animation`).
    """
    rng = np.random.default_rng(performance.tremor_seed)
    kinematics = hand_kinematics(person.hand_scale)
    points = []
    for side in ARMS:
        states = HandTrack(performance.hands[side], side, kinematics, rng).states(times)
        anchors = [kinematics.anchor(a, states.closure, side) for a in ("palm", "grip", "middle_tip")]
        local = np.stack([np.zeros_like(anchors[0]), *anchors], axis=1)
        points.append(states.wrist[:, None] + np.einsum("nij,nkj->nki", states.rotation, local))
    return np.stack(points, axis=1)


class Animation:
    """The state of the scene at every frame of a performance.

    Args:
        model: the compiled scene with the demonstrator and the task's objects.
        performance: what happens.
        person: the demonstrator (for the hand size).
        times: (n,) frame times [s].
    """

    def __init__(
        self, model: mujoco.MjModel, performance: Performance, person: Demonstrator, times: np.ndarray
    ):
        self.model = model
        self.times = np.asarray(times, dtype=float)
        rng = np.random.default_rng(performance.tremor_seed)
        kinematics = hand_kinematics(person.hand_scale)
        self.tracks = {side: HandTrack(performance.hands[side], side, kinematics, rng) for side in ARMS}
        self.hands = {side: track.states(self.times) for side, track in self.tracks.items()}
        scale = person.hand_scale
        self.shoulders = {
            side: np.array([leaning_shoulder(shoulder(side), w, scale) for w in self.hands[side].wrist])
            for side in ARMS
        }
        self.elbows = {
            side: np.array(
                [
                    elbow_position(top, w, side, scale)
                    for top, w in zip(self.shoulders[side], self.hands[side].wrist, strict=True)
                ]
            )
            for side in ARMS
        }
        self._limbs = self._arm_poses()
        self._finger_qpos = {
            side: np.array([model.joint(name).qposadr[0] for name in finger_joint_names(side)])
            for side in ARMS
        }
        self._finger_angles = {side: finger_angles(self.hands[side].closure) for side in ARMS}
        self._mocap = {
            name: model.body(name).mocapid[0]
            for side in ARMS
            for name in _limb_bodies(side) + (f"{side}_hand",)
        }
        self._hand_quat = {side: mujoco_quat(self.hands[side].rotation) for side in ARMS}
        self.joint_values = self._joint_values(performance.joints, performance.attachments)
        self._joint_qpos = {name: _qpos_slice(model, name) for name in self.joint_values}
        self._vanish_frame = {
            model.geom(name).id: int(np.searchsorted(self.times, time, side="left"))
            for name, time in performance.vanish.items()
        }
        self._base_alpha = {geom: float(model.geom_rgba[geom, 3]) for geom in self._vanish_frame}

    @property
    def n_frames(self) -> int:
        """Number of frames."""
        return len(self.times)

    def apply(self, data: mujoco.MjData, frame: int) -> None:
        """Pose the scene at a frame: mocap bodies, joints, then ``mj_kinematics``.

        Geom visibility (vanished ink) is set on the model.
        """
        for side in ARMS:
            hand = self.hands[side]
            self._set_mocap(data, f"{side}_hand", hand.wrist[frame], self._hand_quat[side][frame])
            for body, (position, quat) in self._limbs[side].items():
                self._set_mocap(data, body, position[frame], quat[frame])
            data.qpos[self._finger_qpos[side]] = self._finger_angles[side][frame]
        for name, values in self.joint_values.items():
            data.qpos[self._joint_qpos[name]] = values[frame]
        for geom, first in self._vanish_frame.items():
            self.model.geom_rgba[geom, 3] = 0.0 if frame >= first else self._base_alpha[geom]
        mujoco.mj_kinematics(self.model, data)
        mujoco.mj_camlight(self.model, data)  # cameras and lights: not placed by mj_kinematics

    def _set_mocap(self, data: mujoco.MjData, body: str, position: np.ndarray, quat: np.ndarray) -> None:
        mocap = self._mocap[body]
        data.mocap_pos[mocap] = position
        data.mocap_quat[mocap] = quat

    def _arm_poses(self) -> dict[str, dict[str, tuple[np.ndarray, np.ndarray]]]:
        poses = {}
        for side in ARMS:
            wrists, elbows, tops = self.hands[side].wrist, self.elbows[side], self.shoulders[side]
            forearm = [segment_pose(elbow, wrist) for elbow, wrist in zip(elbows, wrists, strict=True)]
            upper = [segment_pose(top, elbow) for top, elbow in zip(tops, elbows, strict=True)]
            upper_name, forearm_name = _limb_bodies(side)
            poses[side] = {
                forearm_name: (np.array([p for p, _ in forearm]), np.array([q for _, q in forearm])),
                upper_name: (np.array([p for p, _ in upper]), np.array([q for _, q in upper])),
            }
        return poses

    def _joint_values(
        self, joints: Mapping[str, JointKeyframes], attachments: tuple[Attachment, ...]
    ) -> dict[str, np.ndarray]:
        values = {name: _ease_joint(keys, self.times) for name, keys in joints.items()}
        carried: dict[str, list[Attachment]] = {}
        for attachment in attachments:
            if attachment.joint in values:
                raise ValueError(f"joint {attachment.joint!r} is both keyframed and carried in a hand")
            carried.setdefault(attachment.joint, []).append(attachment)
        for name, spans in carried.items():
            values[name] = self._carried(name, sorted(spans, key=lambda a: a.start))
        return values

    def _carried(self, joint: str, spans: list[Attachment]) -> np.ndarray:
        """(n, 7) free-joint poses of an object picked up and put down by the hands."""
        address = _qpos_slice(self.model, joint)
        if len(address) != 7:
            raise ValueError(f"joint {joint!r} carried in a hand must be a free joint")
        pose = self.model.qpos0[address].copy()
        out = np.tile(pose, (self.n_frames, 1))
        for span in spans:
            end = min(span.end, float(self.times[-1]))  # a hand may hold on past the last frame
            track = self.tracks[span.hand]
            grip0, rot0 = (a[0] for a in track.grip_frames(np.array([span.start])))
            object_rotation = Rotation.from_quat(np.roll(pose[3:], -1))
            relative_rotation = Rotation.from_matrix(rot0).inv() * object_rotation
            relative_position = rot0.T @ (pose[:3] - grip0)
            inside = (self.times >= span.start) & (self.times <= end)
            times = np.append(self.times[inside], end)
            grips, rotations = track.grip_frames(times)
            turn = _turn_rotations(span, times)
            hand = Rotation.from_matrix(rotations)
            world_rotation = hand * turn * relative_rotation
            positions = grips + np.einsum("nij,j->ni", (hand * turn).as_matrix(), relative_position)
            poses = np.concatenate([positions, np.roll(world_rotation.as_quat(), 1, axis=-1)], axis=1)
            out[inside] = poses[:-1]
            pose = poses[-1]
            out[self.times > end] = pose
        return out


def _turn_rotations(span: Attachment, times: np.ndarray) -> Rotation:
    """In-hand rotation of a carried object at ``times`` (identity without a turn)."""
    if span.turn is None:
        return Rotation.identity(len(times))
    axis, angle, t0, t1 = span.turn
    phase = minimum_jerk(np.clip((times - t0) / max(t1 - t0, 1e-9), 0.0, 1.0))
    unit = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    return Rotation.from_rotvec(phase[:, None] * angle * unit)


def _ease_joint(keys: JointKeyframes, times: np.ndarray) -> np.ndarray:
    """(n, dof) joint values eased between keyframes (quaternions of free joints slerped)."""
    k = len(keys.times)
    if k == 1:
        return np.tile(keys.values[0], (len(times), 1))
    index = np.clip(np.searchsorted(keys.times, times, side="right") - 1, 0, k - 2)
    phase = np.clip((times - keys.times[index]) / (keys.times[index + 1] - keys.times[index]), 0.0, 1.0)
    ease = minimum_jerk(phase)
    values = keys.values[index] + ease[:, None] * (keys.values[index + 1] - keys.values[index])
    if keys.values.shape[1] == 7:
        slerp = Slerp(keys.times, Rotation.from_quat(np.roll(keys.values[:, 3:], -1, axis=1)))
        eased_times = keys.times[index] + ease * (keys.times[index + 1] - keys.times[index])
        values[:, 3:] = np.roll(slerp(eased_times).as_quat(), 1, axis=1)
    return values


def _qpos_slice(model: mujoco.MjModel, joint: str) -> np.ndarray:
    """The ``qpos`` addresses of a named joint."""
    spec = model.joint(joint)
    width = {mujoco.mjtJoint.mjJNT_FREE: 7, mujoco.mjtJoint.mjJNT_BALL: 4}.get(int(spec.type[0]), 1)
    return np.arange(spec.qposadr[0], spec.qposadr[0] + width)


def _limb_bodies(side: str) -> tuple[str, str]:
    return f"{side}_upper_arm", f"{side}_forearm"


def _noise_channels(
    rng: np.random.Generator, n: int, band: tuple[float, float], amplitude: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Random sinusoids for n noise channels: frequencies, phases, amplitudes, each (n, _COMPONENTS)."""
    frequencies = rng.uniform(*band, size=(n, _COMPONENTS))
    phases = rng.uniform(0, 2 * np.pi, size=(n, _COMPONENTS))
    amplitudes = amplitude * rng.uniform(0.5, 1.0, size=(n, _COMPONENTS)) / np.sqrt(_COMPONENTS)
    return frequencies, phases, amplitudes


def _evaluate(channels: tuple[np.ndarray, np.ndarray, np.ndarray], times: np.ndarray) -> np.ndarray:
    """(len(times), n) values of noise channels at ``times``."""
    frequencies, phases, amplitudes = channels
    angles = 2 * np.pi * frequencies[None] * times[:, None, None] + phases[None]
    return (amplitudes[None] * np.sin(angles)).sum(axis=-1)
