"""Building blocks of a scripted human performance: timed hand keyframes, effort, sounds, spans.

A task's ``perform`` walks its ground-truth plan and, for each step, asks a :class:`Script` for
the motions a person makes (reach, close the hand, turn the wrist, strike...). The script keeps
human timing (a per-person tempo, log-normal jitter on every duration, pauses), the muscle effort
of each arm as contractions separated by rests, the sounds, the object keyframes and the time span
of each plan step, and turns them into a :class:`~chain_of_modality.sim.performance.Performance`.
"""

from __future__ import annotations

import dataclasses
import math
from collections import defaultdict
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TypeVar

import numpy as np

from chain_of_modality.plan import TaskPlan
from chain_of_modality.plan.skills import ARMS
from chain_of_modality.sim.demonstrator import mirror
from chain_of_modality.sim.performance import (
    EFFORT_TIERS,
    FORCE_RATE,
    MIN_CONTRACTION_S,
    MIN_REST_S,
    REST_EFFORT,
    Anchor,
    Attachment,
    HandKeyframes,
    JointKeyframes,
    Performance,
    SoundEvent,
    SoundKind,
    armband_arm,
)
from chain_of_modality.sim.scene import HAND_REST

_TEMPO_RANGE = (0.85, 1.2)  # a person's overall slowness factor
_DURATION_JITTER = 0.12  # log-normal sigma of every scripted duration
_REST_MARGIN_S = 0.12  # extra rest on top of MIN_REST_S, so detectors see a clear gap
_RISE_S = 0.12  # [s] effort rise and fall of a contraction
_FALL_S = 0.15
_LEVEL_WOBBLE = 0.04  # relative slow fluctuation of a held effort
_FLOOR_WOBBLE = 1.0  # [effort units] slow fluctuation of the resting level
_REACH_BASE_S = 0.3  # [s] reach duration = base + per-metre * distance (Fitts-like)
_REACH_PER_M_S = 1.2
_LEAD_IN_S = (0.6, 1.0)  # [s] idle at the start and end of a demonstration
_REST_GAP = 0.09  # [m] thumb-middle pad gap of a relaxed hand

_Value = TypeVar("_Value")


def force_in_tier(rng: np.random.Generator, tier: str) -> float:
    """A whole-number effort [0-100] drawn from a tier's range in ``EFFORT_TIERS``."""
    low, high = EFFORT_TIERS[tier]
    return float(round(rng.uniform(low, high)))


@dataclass(frozen=True)
class Pose:
    """A target for one hand: an anchor at a point, an orientation and a finger gap.

    Attributes:
        point: (x, y, z) world position of the anchor [m].
        euler: (yaw, pitch, roll) [rad] (see :class:`HandKeyframes`).
        gap: thumb-middle pad gap [m].
        anchor: which point of the hand goes to ``point``.
    """

    point: tuple[float, float, float]
    euler: tuple[float, float, float]
    gap: float
    anchor: Anchor = "grip"

    def moved(self, dx: float = 0.0, dy: float = 0.0, dz: float = 0.0) -> Pose:
        """The pose shifted by (dx, dy, dz) [m]."""
        x, y, z = self.point
        return dataclasses.replace(self, point=(x + dx, y + dy, z + dz))

    def turned(self, dyaw: float = 0.0, dpitch: float = 0.0, droll: float = 0.0) -> Pose:
        """The pose with its orientation changed by the given angles [rad]."""
        yaw, pitch, roll = self.euler
        return dataclasses.replace(self, euler=(yaw + dyaw, pitch + dpitch, roll + droll))

    def with_gap(self, gap: float) -> Pose:
        """The pose with another finger gap [m]."""
        return dataclasses.replace(self, gap=gap)


def rest_pose(side: str, rng: np.random.Generator | None = None) -> Pose:
    """A hand resting on the table near the person, palm down, fingers forward and slightly inwards."""
    s = mirror(side)
    jitter = (lambda scale: float(rng.normal(0, scale))) if rng is not None else (lambda scale: 0.0)
    x, y = HAND_REST[side]
    return Pose(
        point=(x + jitter(0.012), y + jitter(0.012), 0.032),
        euler=(math.pi / 2 + s * (0.25 + jitter(0.05)), 0.02, s * 0.1),
        gap=_REST_GAP,
        anchor="palm",
    )


@dataclass
class _Contraction:
    start: float
    end: float
    levels: list[tuple[float, float]]  # (time, level): the level from that time on


class Script:
    """Collects a performance, one hand motion at a time, on a shared time cursor.

    Args:
        rng: random source of every timing and effort detail.
    """

    def __init__(self, rng: np.random.Generator) -> None:
        self.rng = rng
        self.tempo = float(rng.uniform(*_TEMPO_RANGE))
        self._keys: dict[str, list[tuple[float, Pose]]] = {
            side: [(0.0, rest_pose(side, rng))] for side in ARMS
        }
        self._contractions: dict[str, list[_Contraction]] = {side: [] for side in ARMS}
        self._sounds: list[SoundEvent] = []
        self._joint_keys: dict[str, list[tuple[float, tuple[float, ...]]]] = defaultdict(list)
        self._attachments: list[Attachment] = []
        self._vanish: dict[str, float] = {}
        self._spans: dict[int, tuple[float, float]] = {}
        self._last_audible_end = -math.inf
        self.t = self.duration(float(rng.uniform(*_LEAD_IN_S)))  # the time cursor [s]

    # -- timing ---------------------------------------------------------------------------------

    def duration(self, base: float) -> float:
        """A human duration [s] for a nominal one: scaled by the tempo, jittered log-normally."""
        return base * self.tempo * float(np.exp(self.rng.normal(0.0, _DURATION_JITTER)))

    def wait(self, base: float) -> float:
        """Advance the cursor by a human version of ``base`` seconds; return the new time."""
        self.t += self.duration(base)
        return self.t

    def pause(self) -> float:
        """A short hesitation between actions (0.1 - 0.4 s)."""
        return self.wait(float(self.rng.uniform(0.1, 0.4)))

    def ready_to_contract(self, side: str, *, audible: bool = False) -> float:
        """Advance the cursor until the arm has rested long enough for a new contraction.

        Args:
            side: the arm.
            audible: the contraction will make a sound: also keep clear of the last sound.

        Returns:
            The cursor [s].
        """
        previous = self._contractions[side]
        earliest = (previous[-1].end if previous else -math.inf) + MIN_REST_S + _REST_MARGIN_S
        if audible:
            earliest = max(earliest, self._last_audible_end + MIN_REST_S + _REST_MARGIN_S)
        self.t = max(self.t, earliest)
        return self.t

    # -- hands ----------------------------------------------------------------------------------

    def pose(self, side: str) -> Pose:
        """The last keyframed pose of a hand."""
        return self._keys[side][-1][1]

    def key_time(self, side: str) -> float:
        """Time of the last keyframe of a hand [s]."""
        return self._keys[side][-1][0]

    def move(
        self, side: str, pose: Pose, base: float | None = None, *, advance: bool = True
    ) -> tuple[float, float]:
        """Move a hand to a pose, starting at the cursor (or when the hand is free).

        Args:
            side: the hand.
            pose: the target.
            base: nominal duration [s]; None derives it from the distance (a reach).
            advance: move the cursor to the end of the motion; False lets the other hand
                act meanwhile.

        Returns:
            (start, end) [s].
        """
        start = max(self.t, self.key_time(side))
        if start > self.key_time(side):
            self._keys[side].append((start, self.pose(side)))
        if base is None:
            distance = math.dist(self.pose(side).point, pose.point)
            base = _REACH_BASE_S + _REACH_PER_M_S * distance
        end = start + self.duration(base)
        self._keys[side].append((end, pose))
        if advance:
            self.t = end
        return start, end

    def reach(
        self, side: str, pose: Pose, lift: float = 0.06, *, advance: bool = True
    ) -> tuple[float, float]:
        """Reach over to a pose in an arc: up and across, then down onto it.

        Returns:
            (start, end) [s].
        """
        current = self.pose(side)
        top = max(current.point[2], pose.point[2]) + lift
        above = dataclasses.replace(pose, point=(pose.point[0], pose.point[1], top))
        start, _ = self.move(side, above, advance=advance)
        # Without advancing, the cursor is before the arc's first leg, and move() starts the
        # second leg when the hand is free, i.e. right after the first.
        _, end = self.move(side, pose, 0.3, advance=advance)
        return start, end

    def go_rest(self, side: str, *, advance: bool = True) -> tuple[float, float]:
        """Bring a hand back to its resting place."""
        return self.reach(side, rest_pose(side, self.rng), lift=0.04, advance=advance)

    # -- effort, sound, objects, spans ----------------------------------------------------------

    def contraction(self, side: str, start: float, end: float, level: float) -> None:
        """Muscle effort of one arm from ``start`` (rising) to ``end`` (fallen back to rest).

        A contraction lasts at least ``MIN_CONTRACTION_S``: ``end`` is moved later if need be.

        Raises:
            ValueError: the arm has not rested ``MIN_REST_S`` since its last contraction (a
                script bug: call :meth:`ready_to_contract` first).
        """
        previous = self._contractions[side]
        if previous and start < previous[-1].end + MIN_REST_S:
            raise ValueError(
                f"{side} arm contracts at {start:.2f} s, before resting after {previous[-1].end:.2f} s"
            )
        previous.append(_Contraction(start, max(end, start + MIN_CONTRACTION_S), [(start, level)]))

    def change_effort(self, side: str, time: float, level: float) -> None:
        """Change the level of the arm's current contraction from ``time`` on (a firmer grip)."""
        self._contractions[side][-1].levels.append((time, level))

    def extend_contraction(self, side: str, end: float) -> None:
        """Move the end of the arm's current contraction (at least ``MIN_CONTRACTION_S`` after its start)."""
        current = self._contractions[side][-1]
        current.end = max(end, current.start + MIN_CONTRACTION_S)

    def sound(self, time: float, kind: SoundKind, force: float, duration: float, material: str) -> None:
        """A sound of the scene, loudness from the force of its step (force / 100)."""
        self._sounds.append(
            SoundEvent(round(time, 3), kind, round(force / 100.0, 4), round(duration, 3), material)
        )
        self._last_audible_end = max(self._last_audible_end, time + duration)

    def joint(self, name: str, time: float, value: float | Sequence[float]) -> None:
        """A keyframe of an object joint."""
        values = (float(value),) if np.isscalar(value) else tuple(float(v) for v in value)
        self._joint_keys[name].append((time, values))

    def attach(
        self,
        joint: str,
        side: str,
        start: float,
        end: float,
        turn: tuple[tuple[float, float, float], float, float, float] | None = None,
    ) -> None:
        """An object carried in a hand from ``start`` to ``end`` (see :class:`Attachment`)."""
        self._attachments.append(Attachment(joint, side, start, end, turn))

    def vanish(self, geom: str, time: float) -> None:
        """A geom disappears at ``time`` (ink wiped off)."""
        self._vanish[geom] = round(time, 3)

    def span(self, index: int, start: float, end: float) -> None:
        """The time span of plan step ``index``."""
        self._spans[index] = (start, end)

    # -- result ---------------------------------------------------------------------------------

    def finish(self, plan: TaskPlan, *, stay: Sequence[str] = ()) -> Performance:
        """Bring the hands back to rest, idle a little, and assemble the performance.

        Args:
            plan: the ground-truth plan the script performed; every step must have a span.
            stay: hands that keep their last pose to the end (one still holding the bottle).

        Returns:
            The performance, its plan with the spans filled in.

        Raises:
            ValueError: a step has no span.
        """
        missing = [i for i in range(len(plan.steps)) if i not in self._spans]
        if missing:
            raise ValueError(f"steps without a time span: {missing}")
        for side in ARMS:
            if side not in stay:
                self.go_rest(side, advance=False)
        finite_ends = [c.end for side in ARMS for c in self._contractions[side] if math.isfinite(c.end)]
        self.t = max(self.t, *(self.key_time(side) for side in ARMS), *finite_ends)
        duration = self.t + self.duration(float(self.rng.uniform(*_LEAD_IN_S)))
        steps = tuple(
            step.model_copy(update={"start": round(self._spans[i][0], 3), "end": round(self._spans[i][1], 3)})
            for i, step in enumerate(plan.steps)
        )
        return Performance(
            duration=round(duration, 4),
            plan=TaskPlan(steps=steps),
            force=self._effort(duration),
            sounds=tuple(sorted(self._sounds, key=lambda sound: sound.time)),
            armband=armband_arm(plan),
            hands={side: self._hand_keyframes(side) for side in ARMS},
            joints={name: _joint_keyframes(keys) for name, keys in self._joint_keys.items()},
            attachments=tuple(self._attachments),
            vanish=dict(self._vanish),
            tremor_seed=int(self.rng.integers(2**31)),
        )

    def _hand_keyframes(self, side: str) -> HandKeyframes:
        keys = _strictly_increasing(self._keys[side])
        return HandKeyframes(
            times=np.array([t for t, _ in keys]),
            points=np.array([pose.point for _, pose in keys]),
            euler=np.array([pose.euler for _, pose in keys]),
            aperture=np.array([pose.gap for _, pose in keys]),
            anchors=tuple(pose.anchor for _, pose in keys),
        )

    def _effort(self, duration: float) -> np.ndarray:
        n = int(round(duration * FORCE_RATE)) + 1
        times = np.arange(n) / FORCE_RATE
        force = np.empty((n, len(ARMS)))
        for a, side in enumerate(ARMS):
            floor = REST_EFFORT + _FLOOR_WOBBLE * _smooth_noise(self.rng, n, 0.5)
            effort = floor.copy()
            for c in self._contractions[side]:
                envelope = _envelope(times, c.start, c.end)
                level = _level_curve(times, c.levels)
                level = level * (1.0 + _LEVEL_WOBBLE * _smooth_noise(self.rng, n, 1.5))
                effort = np.maximum(effort, floor + (level - floor) * envelope)
            force[:, a] = np.clip(effort, 0.0, 100.0)
        return force


def _envelope(times: np.ndarray, start: float, end: float) -> np.ndarray:
    """0..1: raised-cosine rise over _RISE_S from ``start``, hold, fall over _FALL_S ending at ``end``."""
    rise = np.clip((times - start) / _RISE_S, 0.0, 1.0)
    fall = np.clip((end - times) / _FALL_S, 0.0, 1.0)
    return 0.5 - 0.5 * np.cos(np.pi * np.minimum(rise, fall))


def _level_curve(times: np.ndarray, levels: list[tuple[float, float]]) -> np.ndarray:
    """Piecewise-constant level with each change ramped over _RISE_S."""
    curve = np.full(len(times), levels[0][1])
    for (_, before), (time, after) in zip(levels, levels[1:], strict=False):
        ramp = np.clip((times - time) / _RISE_S, 0.0, 1.0)
        curve = curve + (after - before) * (0.5 - 0.5 * np.cos(np.pi * ramp))
    return curve


def _smooth_noise(rng: np.random.Generator, n: int, frequency: float) -> np.ndarray:
    """(n,) zero-mean noise of unit amplitude varying at about ``frequency`` [Hz] (a few sinusoids)."""
    times = np.arange(n) / FORCE_RATE
    noise = np.zeros(n)
    for _ in range(3):
        f = frequency * float(rng.uniform(0.5, 1.5))
        noise += np.sin(2 * np.pi * f * times + float(rng.uniform(0, 2 * np.pi)))
    return noise / 3.0


def _strictly_increasing(keys: list[tuple[float, _Value]]) -> list[tuple[float, _Value]]:
    """Keyframes sorted by time, those at the same time merged (the later one wins)."""
    merged: list[tuple[float, _Value]] = []
    for time, value in sorted(keys, key=lambda key: key[0]):
        if merged and time <= merged[-1][0] + 1e-6:
            merged[-1] = (merged[-1][0], value)
        else:
            merged.append((time, value))
    return merged


def _joint_keyframes(keys: list[tuple[float, tuple[float, ...]]]) -> JointKeyframes:
    merged = _strictly_increasing(keys)
    return JointKeyframes(times=np.array([t for t, _ in merged]), values=np.array([v for _, v in merged]))
