"""What ``com inspect`` shows about a demo folder: clock, recordings, hand gaps, notes and problems."""

from __future__ import annotations

import warnings
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from chain_of_modality.demo.folder import MultimodalDemo, inspect_demo
from chain_of_modality.demo.manifest import PLAN_FILE, SYNTH_FILE
from chain_of_modality.hands.tracks import HANDS
from chain_of_modality.signals.events import TIERS, detect_force_events


@dataclass(frozen=True)
class EmgSummary:
    """The EMG recording: rate [Hz] and where it came from, channels, length [s], skipped lines."""

    source: str
    rate: float
    rate_origin: str
    channels: tuple[str, ...]
    duration: float
    skipped_lines: int


@dataclass(frozen=True)
class AudioSummary:
    """The sound: file, rate [Hz], length [s]."""

    source: str
    rate: float
    duration: float


@dataclass(frozen=True)
class HandsSummary:
    """Fingertip tracks: per hand (left, right) the share of frames seen and the longest gap [s]."""

    source: str
    seen_fraction: tuple[float, float]
    longest_gap: tuple[float, float]


@dataclass(frozen=True)
class ForceSummary:
    """The force signal's events: how many of each tier, their spans [s], and what force 1 means."""

    kind: str
    tiers: dict[str, int]
    spans: tuple[tuple[float, float], ...]
    scale: str


@dataclass(frozen=True)
class DemoSummary:
    """Everything ``com inspect`` reports; fields are None where that part could not be read.

    Attributes:
        path: the demo folder.
        problems: what makes the demo unusable, one line each (see ``validate_demo``).
        notes: warnings met while loading (skipped lines, assumed rates, inferred manifest).
        fps: video frame rate [Hz].
        n_frames: video frames.
        width: frame width [px].
        height: frame height [px].
        modalities: what the demo offers reasoning.
        force_source: ``emg``, ``audio`` or None.
        emg: the EMG recording, if loaded.
        audio: the sound, if loaded.
        hands: the fingertip tracks, if loaded.
        force: the force events, if there is a force recording.
        mask_names: objects with masks (synthetic demos).
        has_plan: a ground-truth ``plan.json`` is present (for evaluation only).
        has_synth: a ``synth.json`` is present (a synthetic demo).
    """

    path: str
    problems: tuple[str, ...]
    notes: tuple[str, ...]
    fps: float | None = None
    n_frames: int | None = None
    width: int | None = None
    height: int | None = None
    modalities: tuple[str, ...] = ()
    force_source: str | None = None
    emg: EmgSummary | None = None
    audio: AudioSummary | None = None
    hands: HandsSummary | None = None
    force: ForceSummary | None = None
    mask_names: tuple[str, ...] = ()
    has_plan: bool = False
    has_synth: bool = False

    @property
    def duration(self) -> float | None:
        """Video length [s]."""
        return None if self.fps is None or self.n_frames is None else self.n_frames / self.fps

    def to_json(self) -> dict[str, Any]:
        """Plain JSON types, for ``com inspect --json``."""
        document = asdict(self)
        document["duration"] = self.duration
        return document

    def lines(self) -> list[str]:
        """Human-readable report, one fact a line."""
        lines = [self.path]
        if self.fps is not None:
            lines.append(
                f"  video: {self.duration:.2f} s, {self.n_frames} frames at {self.fps:g} fps, "
                f"{self.width}x{self.height}"
            )
            lines.append(
                f"  modalities: {', '.join(self.modalities)} (force from {self.force_source or 'nothing'})"
            )
        if self.emg is not None:
            skipped = f", {self.emg.skipped_lines} malformed lines skipped" if self.emg.skipped_lines else ""
            lines.append(
                f"  emg: {self.emg.duration:.2f} s at {self.emg.rate:.6g} Hz ({self.emg.rate_origin}), "
                f"{len(self.emg.channels)} channels{skipped}"
            )
        if self.audio is not None:
            lines.append(
                f"  audio: {self.audio.duration:.2f} s at {self.audio.rate:g} Hz from {self.audio.source}"
            )
        if self.force is not None:
            tiers = ", ".join(f"{count} {tier}" for tier, count in self.force.tiers.items() if count)
            lines.append(
                f"  force ({self.force.kind}): {len(self.force.spans)} force events"
                + (f" ({tiers})" if tiers else "")
            )
            lines.append(f"  force scale: {self.force.scale}")
        if self.hands is not None:
            for side, seen, gap in zip(HANDS, self.hands.seen_fraction, self.hands.longest_gap, strict=True):
                lines.append(f"  {side} hand: seen in {100 * seen:.0f}% of frames, longest gap {gap:.2f} s")
        if self.mask_names:
            lines.append(f"  masks: {', '.join(self.mask_names)}")
        extras = [
            name for name, present in ((PLAN_FILE, self.has_plan), (SYNTH_FILE, self.has_synth)) if present
        ]
        if extras:
            lines.append(f"  also: {', '.join(extras)} (never read by reasoning)")
        lines.extend(f"  note: {note}" for note in self.notes)
        lines.extend(f"  problem: {problem}" for problem in self.problems)
        lines.append("  usable" if not self.problems else f"  NOT usable: {len(self.problems)} problem(s)")
        return lines


def summarize_demo(path: str | Path) -> DemoSummary:
    """Inspect a demo folder without raising: what it holds and what is wrong with it."""
    path = Path(path)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        demo, problems = inspect_demo(path)
    notes = tuple(dict.fromkeys(str(w.message) for w in caught))
    common = {
        "path": str(path),
        "problems": tuple(problems),
        "notes": notes,
        "has_plan": (path / PLAN_FILE).is_file(),
        "has_synth": (path / SYNTH_FILE).is_file(),
    }
    if demo is None:
        return DemoSummary(**common)
    with demo:
        return DemoSummary(
            **common,
            fps=demo.fps,
            n_frames=demo.n_frames,
            width=demo.manifest.width,
            height=demo.manifest.height,
            modalities=demo.modalities,
            force_source=demo.manifest.force_source,
            emg=_emg_summary(demo),
            audio=_audio_summary(demo),
            hands=_hands_summary(demo),
            force=_force_summary(demo),
            mask_names=demo.masks.names if demo.masks is not None else (),
        )


def _force_summary(demo: MultimodalDemo) -> ForceSummary | None:
    signal = demo.force()
    if signal is None:
        return None
    events = detect_force_events(signal)
    tiers = {tier: sum(e.tier == tier for e in events) for tier in TIERS}
    spans = tuple((round(e.start, 3), round(e.end, 3)) for e in events)
    return ForceSummary(signal.kind, tiers, spans, signal.scale_note)


def _emg_summary(demo: MultimodalDemo) -> EmgSummary | None:
    emg = demo.emg
    if emg is None:
        return None
    return EmgSummary(
        emg.source, emg.rate, emg.rate_origin, emg.channel_names, emg.duration, emg.skipped_lines
    )


def _audio_summary(demo: MultimodalDemo) -> AudioSummary | None:
    audio = demo.audio
    return None if audio is None else AudioSummary(audio.source, audio.rate, audio.duration)


def _hands_summary(demo: MultimodalDemo) -> HandsSummary | None:
    tracks = demo.hands
    if tracks is None:
        return None
    seen = tracks.seen
    fractions = tuple(float(seen[:, h].mean()) for h in range(len(HANDS)))
    gaps = tuple(_longest_run(~seen[:, h]) / tracks.fps for h in range(len(HANDS)))
    return HandsSummary(tracks.source, fractions, gaps)


def _longest_run(flags: np.ndarray) -> int:
    """Length of the longest run of True."""
    padded = np.concatenate([[0], flags.astype(np.int8), [0]])
    edges = np.flatnonzero(np.diff(padded))
    return int((edges[1::2] - edges[::2]).max()) if len(edges) else 0
