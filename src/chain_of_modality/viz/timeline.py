"""Timeline pictures: the first thing a researcher checks about a demonstration.

A frame strip with the fingertips drawn on it, the force signal with its events shaded by tier, and the
fingertip tracks, all on the video's clock.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from chain_of_modality.demo.folder import MultimodalDemo
    from chain_of_modality.signals.events import ForceEvent
    from chain_of_modality.signals.force import ForceSignal

_TIER_COLOURS = {"light": "#9ecae1", "medium": "#fdae6b", "firm": "#e6550d"}
_HAND_COLOURS = {"left": "#1f77b4", "right": "#d62728"}
_TIP_MARKERS = {"thumb_tip": "o", "middle_tip": "^"}
_STRIP_FRAMES = 6


def _pyplot():
    """Matplotlib with a file-only backend (no display needed, safe in CI)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _draw_force(ax, signal: ForceSignal, events: Sequence[ForceEvent]) -> None:
    """Force line with each event shaded in its tier's colour and its peak marked where it occurs."""
    ax.plot(signal.times, signal.values, color="black", linewidth=0.8)
    for event in events:
        colour = _TIER_COLOURS[event.tier]
        ax.axvspan(
            event.start, max(event.end, event.start + 1.0 / signal.fps), color=colour, alpha=0.5, linewidth=0
        )
        first, last = (int(round(t * signal.fps)) for t in (event.start, event.end))
        at = first + int(np.argmax(signal.values[first : last + 1])) if last >= first else first
        ax.plot(
            [at / signal.fps], [event.peak], marker="v", color=colour, markeredgecolor="black", markersize=5
        )
    ax.set_ylim(-0.02, 1.08)
    ax.set_ylabel(f"force ({signal.kind})")
    handles = [_patch(colour, tier) for tier, colour in _TIER_COLOURS.items()]
    ax.legend(
        handles=handles,
        loc="lower right",
        bbox_to_anchor=(1.0, 1.0),
        fontsize=7,
        ncol=3,
        frameon=False,
        borderaxespad=0.1,
    )


def _patch(colour: str, label: str):
    from matplotlib.patches import Patch

    return Patch(color=colour, alpha=0.5, label=label)


def _ensure_parent(path: Path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    return path


def plot_force_signals(items: Sequence[tuple[str, ForceSignal, Sequence[ForceEvent]]], path: Path) -> Path:
    """Draw one force panel per recording, stacked, into a PNG at ``path``."""
    plt = _pyplot()
    fig, axes = plt.subplots(len(items), 1, figsize=(11, 2.2 * len(items) + 0.4), squeeze=False)
    for ax, (label, signal, events) in zip(axes[:, 0], items, strict=True):
        _draw_force(ax, signal, events)
        ax.set_title(f"{label}: {len(events)} force events", fontsize=9, loc="left")
    axes[-1, 0].set_xlabel("time [s]")
    fig.tight_layout()
    path = _ensure_parent(path)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def plot_demo_timeline(demo: MultimodalDemo, path: Path, *, n_frames: int = _STRIP_FRAMES) -> Path:
    """Draw a demo's timeline (frame strip, force with events, fingertip tracks) into a PNG at ``path``."""
    from chain_of_modality.hands.tracks import HANDS, TIPS
    from chain_of_modality.signals.events import detect_force_events

    plt = _pyplot()
    signal = demo.force()
    tracks = demo.hands
    panels = 1 + (signal is not None) + 2 * (tracks is not None)
    fig = plt.figure(figsize=(12, 2.1 + 1.7 * (panels - 1)))
    grid = fig.add_gridspec(panels, n_frames, height_ratios=[1.25] + [1.0] * (panels - 1))

    indices = np.unique(np.linspace(0, demo.n_frames - 1, n_frames).round().astype(int))
    frames = demo.video.frames(indices)
    for column, (k, frame) in enumerate(zip(indices, frames, strict=True)):
        ax = fig.add_subplot(grid[0, column])
        ax.imshow(frame)
        if tracks is not None and k < tracks.n_frames:
            for h, hand in enumerate(HANDS):
                for t, tip in enumerate(TIPS):
                    x, y = tracks.points[k, h, t]
                    if np.isfinite(x):
                        ax.plot(
                            x,
                            y,
                            marker=_TIP_MARKERS[tip],
                            color=_HAND_COLOURS[hand],
                            markersize=4,
                            markeredgecolor="white",
                            markeredgewidth=0.5,
                        )
        ax.set_title(f"{k / demo.fps:.1f} s", fontsize=8)
        ax.axis("off")

    row = 1
    time_axes = []
    if signal is not None:
        ax = fig.add_subplot(grid[row, :])
        _draw_force(ax, signal, detect_force_events(signal))
        time_axes.append(ax)
        row += 1
    if tracks is not None:
        aperture_ax = fig.add_subplot(grid[row, :], sharex=time_axes[0] if time_axes else None)
        position_ax = fig.add_subplot(grid[row + 1, :], sharex=aperture_ax)
        for h, hand in enumerate(HANDS):
            thumb, middle = tracks.points[:, h, 0], tracks.points[:, h, 1]
            aperture = np.linalg.norm(thumb - middle, axis=1)
            aperture_ax.plot(tracks.times, aperture, color=_HAND_COLOURS[hand], linewidth=0.9, label=hand)
            position_ax.plot(
                tracks.times, middle[:, 0], color=_HAND_COLOURS[hand], linewidth=0.9, label=f"{hand} x"
            )
            position_ax.plot(
                tracks.times,
                middle[:, 1],
                color=_HAND_COLOURS[hand],
                linewidth=0.9,
                linestyle="--",
                label=f"{hand} y",
            )
            gaps = tracks.interpolated[:, h]
            if gaps.any():
                aperture_ax.plot(
                    tracks.times[gaps], aperture[gaps], ".", color=_HAND_COLOURS[hand], markersize=2
                )
        aperture_ax.set_ylabel("thumb-middle\naperture [px]")
        aperture_ax.legend(loc="upper right", fontsize=7, frameon=False, ncol=2)
        position_ax.set_ylabel("middle tip [px]")
        position_ax.legend(loc="upper right", fontsize=7, frameon=False, ncol=4)
        time_axes += [aperture_ax, position_ax]
    for ax in time_axes:
        ax.set_xlim(0, demo.n_frames / demo.fps)
    if time_axes:
        time_axes[-1].set_xlabel("time [s]")
    fig.suptitle(f"{demo.path.name}: {demo.n_frames / demo.fps:.1f} s at {demo.fps:g} fps", fontsize=10)
    fig.tight_layout()
    path = _ensure_parent(path)
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path
