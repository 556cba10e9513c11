"""Commands on demonstrations: ``inspect``, ``force`` and ``hands`` on recordings, ``synth`` to make them."""

from __future__ import annotations

import json
import warnings
from enum import StrEnum
from pathlib import Path
from typing import Annotated, Any

import typer

from chain_of_modality.cli.options import (
    Noise,
    Tracks,
    TracksOption,
    fail,
    note_no_effect,
    stderr,
    stdout,
    unit_progress,
)
from chain_of_modality.cli.task_options import WithTaskOptions, flag
from chain_of_modality.errors import ChainOfModalityError
from chain_of_modality.tasks import TASKS, get_task

_REDRAW_EVERY = 10  # frames between progress-bar redraws
_AUDIO_SUFFIXES = {".wav", ".flac", ".mp3", ".ogg", ".m4a", ".aac", ".mp4", ".mov", ".mkv", ".webm", ".avi"}


class ForceKind(StrEnum):
    """Which sensor a raw force recording comes from."""

    auto = "auto"
    emg = "emg"
    audio = "audio"


class ForceModality(StrEnum):
    """The force sensor of a synthetic demo."""

    emg = "emg"
    audio = "audio"


def inspect(
    demo: Annotated[Path, typer.Argument(help="Demo folder (demo.json, video.mp4, emg.csv|audio.wav, ...).")],
    plot: Annotated[
        Path | None, typer.Option("--plot", help="Write a timeline picture (frames, force, fingertips).")
    ] = None,
    as_json: Annotated[bool, typer.Option("--json", help="Print one JSON object instead of text.")] = False,
) -> None:
    """Show what a demo holds: duration, fps, modalities, sample rates, gaps, and validation problems."""
    from chain_of_modality.demo.summary import summarize_demo

    summary = summarize_demo(demo)
    if as_json:
        print(json.dumps(summary.to_json()))
    else:
        for line in summary.lines():
            stdout.print(line, markup=False)
    if summary.problems:
        more = f" (and {len(summary.problems) - 1} more problems)" if len(summary.problems) > 1 else ""
        raise ChainOfModalityError(f"{summary.problems[0]}{more}")
    if plot is not None:
        from chain_of_modality.demo.folder import load_demo
        from chain_of_modality.viz.timeline import plot_demo_timeline

        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # the report above has said them
            loaded = load_demo(demo)
        with loaded:
            plot_demo_timeline(loaded, plot)
        stderr.print(f"wrote {plot}")


def force(
    files: Annotated[
        list[Path], typer.Argument(help="Raw recordings: EMG CSV/TXT or audio (wav, flac, video).")
    ],
    kind: Annotated[
        ForceKind, typer.Option("--kind", help="Sensor kind; auto decides by file extension.")
    ] = ForceKind.auto,
    channels: Annotated[
        int | None, typer.Option("--channels", min=1, help="EMG: number of leading channel columns.")
    ] = None,
    rate: Annotated[
        float | None,
        typer.Option("--rate", min=1.0, help="EMG: sample rate [Hz] when there is no time column."),
    ] = None,
    fps: Annotated[float, typer.Option("--fps", min=1.0, help="Frame rate of the force signal [Hz].")] = 30.0,
    as_json: Annotated[bool, typer.Option("--json", help="One JSON object a line per file.")] = False,
    plot: Annotated[
        Path | None, typer.Option("--plot", help="Draw the force signals and events (PNG).")
    ] = None,
) -> None:
    """Compute the force signal and its force events for one or more raw recordings."""
    from chain_of_modality.signals.events import detect_force_events

    kinds = [_kind_of_file(path, kind) for path in files]
    note_no_effect(
        {"--channels": channels is not None, "--rate": rate is not None} if "emg" not in kinds else {},
        "on sound (they describe EMG files)",
    )
    results = []
    for path, file_kind in zip(files, kinds, strict=True):
        signal = _force_of_file(path, file_kind, fps=fps, channels=channels, rate=rate)
        events = detect_force_events(signal)
        results.append((path, signal, events))
        if as_json:
            print(
                json.dumps(
                    {
                        "file": str(path),
                        "fps": signal.fps,
                        "n_frames": len(signal.values),
                        "calibrated": signal.calibrated,
                        "scale": signal.scale_note,
                        "events": [
                            {
                                "start": round(e.start, 3),
                                "end": round(e.end, 3),
                                "peak": round(e.peak, 3),
                                "tier": e.tier,
                            }
                            for e in events
                        ],
                    }
                )
            )
        else:
            duration = len(signal.values) / signal.fps
            stdout.print(f"[bold]{path}[/bold]: {file_kind}, {duration:.1f} s, {len(events)} force events")
            stdout.print(f"  force scale: {signal.scale_note}", markup=False)
            for i, e in enumerate(events, 1):
                stdout.print(
                    f"  {i:2d}. {e.start:7.2f}-{e.end:7.2f} s  peak {e.peak:.2f}  held {e.held:.2f}  {e.tier}"
                )
    if plot is not None:
        from chain_of_modality.viz.timeline import plot_force_signals

        plot_force_signals([(str(p), s, ev) for p, s, ev in results], plot)
        stderr.print(f"wrote {plot}")


def hands(
    path: Annotated[Path, typer.Argument(help="A demo folder, a video file or a single image.")],
    as_json: Annotated[
        bool, typer.Option("--json", help="Print hands.json to stdout instead of writing it.")
    ] = False,
    out: Annotated[
        Path | None,
        typer.Option(
            "-o",
            "--out",
            help="Write hands.json here (default: into the demo folder; beside a file as NAME.hands.json).",
        ),
    ] = None,
    mirrored: Annotated[
        bool, typer.Option("--mirrored", help="The camera image is mirrored (selfie view).")
    ] = False,
    stride: Annotated[
        int,
        typer.Option(
            "--stride",
            min=1,
            max=8,
            help="Track every N-th frame and interpolate between (faster on 60 fps video).",
        ),
    ] = 1,
) -> None:
    """Track the thumb tip and middle fingertip of each hand with MediaPipe Hands."""
    from chain_of_modality.demo.tracking import track_any
    from chain_of_modality.hands.mediapipe_tracker import is_image_path
    from chain_of_modality.hands.tracks import save_hands_json

    note_no_effect({"--stride": stride != 1 and is_image_path(path)}, "on a single image")
    tracks, default_target = track_any(path, mirrored=mirrored, stride=stride, progress_console=stderr)
    seen = tracks.seen.sum(axis=0)
    if as_json:
        print(json.dumps(tracks.to_json()))
    else:
        target = out or default_target
        save_hands_json(tracks, target)
        stdout.print(
            f"wrote {target}: {tracks.n_frames} frames, left hand in {seen[0]}, right hand in {seen[1]}"
        )
    if tracks.notes:
        stderr.print(f"note: {tracks.notes}", markup=False)
    if not seen.any():
        fail(f"no hand found in any of the {tracks.n_frames} frames of {path}")


@WithTaskOptions
def synth(
    task: Annotated[str | None, typer.Argument(help="Task to demonstrate (see --list).")] = None,
    out_dir: Annotated[
        Path | None, typer.Argument(help="Folder for the demos TASK-0000, TASK-0001, ...")
    ] = None,
    n: Annotated[int, typer.Option("--n", min=1, help="Number of demos.")] = 1,
    seed: Annotated[int, typer.Option("--seed", help="Seed of the first demo; demo i uses seed + i.")] = 0,
    fps: Annotated[int, typer.Option("--fps", help="Video frame rate: 30 or 60.")] = 30,
    duration_scale: Annotated[
        float, typer.Option("--duration-scale", help="Slow the person down (> 1) or speed them up (< 1).")
    ] = 1.0,
    noise: Annotated[Noise, typer.Option("--noise", help="Noise of every sensor.")] = Noise.medium,
    tracks: TracksOption = Tracks.mediapipe,
    force_modality: Annotated[
        ForceModality | None,
        typer.Option(
            "--force-modality", help="Force sensor: emg or audio (default: the task's, as in the paper)."
        ),
    ] = None,
    *,
    overrides: dict[str, Any],
    list_tasks: Annotated[
        bool, typer.Option("--list", help="List the tasks and their variation options.")
    ] = False,
) -> None:
    """Generate synthetic multimodal human demonstrations of a task (video, EMG or sound, hands, masks).

    Each demo's hands.json is MediaPipe's tracking of its own video unless --tracks simulated;
    the renderer's true fingertips go to hands_true.json, which no analysis reads.
    """
    from chain_of_modality.synth.generate import SynthOptions, demo_folder_name, generate_demo

    if list_tasks:
        _list_tasks()
        return
    if task is None or out_dir is None:
        raise ChainOfModalityError("give a TASK and an OUT_DIR (com synth --list shows the tasks)")
    valid = {override.name for override in get_task(task).overrides}
    for name in overrides:
        if name not in valid:
            options = ", ".join(flag(v) for v in sorted(valid)) or "none"
            raise ChainOfModalityError(f"{flag(name)} does not apply to {task}; its options: {options}")
    options = SynthOptions(
        fps=float(fps),
        noise=noise.value,
        force_modality=force_modality.value if force_modality else None,
        duration_scale=duration_scale,
        overrides=overrides,
        tracks=tracks.value,
    )
    with unit_progress(auto_refresh=False) as bar:
        demos = bar.add_task(f"{task}: demos", total=n)
        frames = bar.add_task("frames", total=None)
        for index in range(n):
            path = out_dir / demo_folder_name(task, index)
            bar.update(frames, completed=0, description=f"rendering {path.name}")
            generate_demo(
                task,
                path,
                seed=seed + index,
                options=options,
                progress=lambda done, total: bar.update(
                    frames, completed=done, total=total, refresh=done % _REDRAW_EVERY == 0
                ),
                tracking_progress=lambda done, total, name=path.name: bar.update(
                    frames,
                    completed=done,
                    total=total,
                    description=f"tracking hands in {name}",
                    refresh=done % _REDRAW_EVERY == 0,
                ),
            )
            bar.advance(demos)
            bar.refresh()
            stdout.print(f"wrote {path}")


def _list_tasks() -> None:
    """``com synth --list``: each task, its tags and force sensor, and its options."""
    for registered in TASKS.values():
        tags = ", ".join(sorted(registered.tags))
        stdout.print(f"[bold]{registered.name}[/bold] ({tags}; force from {registered.force_modality})")
        stdout.print(f"  {registered.summary}", markup=False)
        for override in registered.overrides:
            stdout.print(f"  {flag(override.name):<16}{override.help}", markup=False)
    stdout.print("every task: --n, --seed, --fps 30|60, --duration-scale, --noise low|medium|high,")
    stdout.print("            --force-modality emg|audio")


def _kind_of_file(path: Path, kind: ForceKind) -> str:
    """``emg`` or ``audio``: ``--kind``, or by the file's extension for ``auto``."""
    if kind is not ForceKind.auto:
        return kind.value
    return "audio" if path.suffix.lower() in _AUDIO_SUFFIXES else "emg"


def _force_of_file(path: Path, kind: str, *, fps: float, channels: int | None, rate: float | None):
    """Read one raw recording and compute its force signal on a clock of ``fps`` frames a second."""
    if kind == "emg":
        from chain_of_modality.demo.emg import read_emg_csv
        from chain_of_modality.signals.force import emg_force

        emg = read_emg_csv(path, channels=channels, rate=rate)
        return emg_force(emg.samples, emg.rate, fps)
    from chain_of_modality.media.audio import read_audio
    from chain_of_modality.signals.force import audio_force

    audio = read_audio(path)
    return audio_force(audio.samples, audio.rate, fps)
