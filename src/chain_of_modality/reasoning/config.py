"""What an analysis does: the strategy, the modalities, the chain form, hints, frames and signal rate.

Strategies (paper, section IV):

- ``com``: Chain-of-Modality: one analysis per modality in the order force, hand, image, each
  refining the previous ones, then the plan (``chain="multi"``: a conversation, one turn a stage;
  ``chain="single"``: the same staged instructions in one request).
- ``merged``: all modalities interleaved in time in one input; the answer is the plan.
- ``merged-sep``: the same input; the answer analyses each modality separately, then the plan.
- ``sep-merged``: each modality in its own block; the answer is the plan.
- ``sep-sep``: each modality analysed on its own (one request each), then the plan from the analyses.

Modalities are always used in the canonical order force, hand, image, whatever order they are
given in; the paper's ablations have names (:data:`MODALITY_SETS`).
"""

from __future__ import annotations

import difflib
import math
from collections.abc import Iterable
from dataclasses import asdict, dataclass
from typing import Any, Literal

from chain_of_modality.reasoning.errors import ReasoningConfigError
from chain_of_modality.vlm.base import DEFAULT_MAX_TOKENS

Modality = Literal["force", "hand", "image"]
Strategy = Literal["com", "merged", "merged-sep", "sep-merged", "sep-sep"]
Chain = Literal["multi", "single"]
FrameSelection = Literal["even", "events"]

MODALITY_ORDER: tuple[Modality, ...] = ("force", "hand", "image")
"""The chain order of Chain-of-Modality, and the order modalities appear in every prompt."""

STRATEGIES: tuple[Strategy, ...] = ("com", "merged", "merged-sep", "sep-merged", "sep-sep")
CHAINS: tuple[Chain, ...] = ("multi", "single")
FRAME_SELECTIONS: tuple[FrameSelection, ...] = ("even", "events")

MODALITY_SETS: dict[str, tuple[Modality, ...]] = {
    "all": ("force", "hand", "image"),
    "image": ("image",),
    "no-image": ("force", "hand"),
    "no-force": ("hand", "image"),
    "no-hand": ("force", "image"),
}
"""The paper's modality ablations (Table I): All, Image-only, w.o. img, w.o. force, w.o. hand."""

MAX_FRAMES = 32
"""Most frames a prompt may carry: each costs about 255 tokens (see ``encode.FRAME_MAX_SIZE``)."""

MAX_SIGNAL_RATE_HZ = 30.0
"""Highest rate [Hz] signals are written at: the frame rate of the slowest common video."""

_MODALITY_ALIASES = {
    "force": "force",
    "emg": "force",
    "audio": "force",
    "sound": "force",
    "hand": "hand",
    "hands": "hand",
    "hand-pose": "hand",
    "pose": "hand",
    "image": "image",
    "images": "image",
    "img": "image",
    "frames": "image",
    "video": "image",
}
_SET_ALIASES = {"image-only": "image", "without-image": "no-image", "no-img": "no-image"}


@dataclass(frozen=True)
class AnalysisConfig:
    """How to analyse a demonstration; validated on creation.

    Attributes:
        strategy: one of :data:`STRATEGIES`.
        modalities: the modalities used, any non-empty subset of force, hand, image; stored in
            the canonical order (:data:`MODALITY_ORDER`).
        chain: ``com`` only: ``"multi"`` (a conversation, one turn a modality) or ``"single"``
            (one request with the staged instructions).
        hints: also give the model what the built-in signal tools detect (force events with
            tiers, grip changes and rotations) beside the raw series.
        frames: K, the number of video frames shown (of the demo, and of the example).
        frame_selection: ``"even"`` (evenly spaced, first and last included) or ``"events"``
            (at the starts and ends of the detected force events; needs ``force``).
        signal_rate_hz: rate the force and fingertip series are written at [Hz].
        temperature: sampling temperature of every model call.
        max_tokens: output-token limit of every model call.
        seed: sampling seed of every model call, where the API takes one (repeats of a benchmark
            differ by it); None sends none.
    """

    strategy: Strategy = "com"
    modalities: tuple[Modality, ...] = MODALITY_ORDER
    chain: Chain = "multi"
    hints: bool = False
    frames: int = 8
    frame_selection: FrameSelection = "even"
    signal_rate_hz: float = 10.0
    temperature: float = 0.0
    max_tokens: int = DEFAULT_MAX_TOKENS
    seed: int | None = None

    def __post_init__(self) -> None:
        _require_choice("strategy", self.strategy, STRATEGIES)
        _require_choice("chain", self.chain, CHAINS)
        _require_choice("frame selection", self.frame_selection, FRAME_SELECTIONS)
        if isinstance(self.modalities, str):
            raise ReasoningConfigError(
                f"modalities must be a tuple of names, not the string {self.modalities!r}: "
                "use parse_modalities() for text"
            )
        object.__setattr__(self, "modalities", canonical_modalities(self.modalities))
        if self.chain == "single" and self.strategy != "com":
            raise ReasoningConfigError(
                f"chain 'single' is a form of the com strategy, not of {self.strategy!r}: "
                "drop --chain or use --strategy com"
            )
        if (
            isinstance(self.frames, bool)
            or not isinstance(self.frames, int)
            or not 1 <= self.frames <= MAX_FRAMES
        ):
            raise ReasoningConfigError(
                f"frames must be an integer from 1 to {MAX_FRAMES}, got {self.frames!r}"
            )
        if self.frame_selection == "events" and "force" not in self.modalities:
            raise ReasoningConfigError(
                "frame selection 'events' places frames at force events, which needs the force modality: "
                "add force to the modalities or select frames 'even'"
            )
        if not _is_number(self.signal_rate_hz) or not 0 < self.signal_rate_hz <= MAX_SIGNAL_RATE_HZ:
            raise ReasoningConfigError(
                f"signal rate must be a number of Hz in (0, {MAX_SIGNAL_RATE_HZ:g}], "
                f"got {self.signal_rate_hz!r}"
            )
        if not _is_number(self.temperature) or not 0 <= self.temperature <= 2:
            raise ReasoningConfigError(f"temperature must be a number from 0 to 2, got {self.temperature!r}")
        if isinstance(self.max_tokens, bool) or not isinstance(self.max_tokens, int) or self.max_tokens < 1:
            raise ReasoningConfigError(f"max tokens must be a positive integer, got {self.max_tokens!r}")
        if not isinstance(self.hints, bool):
            raise ReasoningConfigError(f"hints must be True or False, got {self.hints!r}")

    @property
    def modality_set(self) -> str:
        """The paper's name of :attr:`modalities` (``all``, ``no-hand``, ...), else the names."""
        return modality_set_name(self.modalities)

    def to_json(self) -> dict[str, Any]:
        """Plain JSON types, to save beside results."""
        document = asdict(self)
        document["modalities"] = list(self.modalities)
        return document


def parse_modalities(text: str) -> tuple[Modality, ...]:
    """Modalities from the command line: a paper set name or a comma-separated list.

    ``all``, ``image`` (image only), ``no-image``, ``no-force``, ``no-hand``, or names such as
    ``force,hand`` (also ``hands``, ``images``, ``emg``/``audio`` for force).

    Returns:
        The modalities in the canonical order.

    Raises:
        ReasoningConfigError: empty, or an unknown name (the message suggests the closest).
    """
    key = text.strip().lower().replace("_", "-")
    key = _SET_ALIASES.get(key, key)
    if key in MODALITY_SETS:
        return MODALITY_SETS[key]
    names = [name.strip() for name in key.split(",")]
    if not any(names):
        raise ReasoningConfigError(
            f"no modality in {text!r}: give a set ({', '.join(MODALITY_SETS)}) or names such as force,hand"
        )
    resolved = []
    for name in names:
        if name not in _MODALITY_ALIASES:
            valid = [*MODALITY_SETS, *MODALITY_ORDER]
            raise ReasoningConfigError(
                f"unknown modality {name!r}{_suggestion(name, valid)}; valid: {', '.join(valid)}"
            )
        resolved.append(_MODALITY_ALIASES[name])
    return canonical_modalities(resolved)


def canonical_modalities(modalities: Iterable[str]) -> tuple[Modality, ...]:
    """``modalities`` without repeats, in the canonical order force, hand, image.

    Raises:
        ReasoningConfigError: empty, or a name that is not a modality.
    """
    given = list(modalities)
    for name in given:
        if name not in MODALITY_ORDER:
            raise ReasoningConfigError(
                f"unknown modality {name!r}{_suggestion(str(name), MODALITY_ORDER)}; "
                f"modalities are {', '.join(MODALITY_ORDER)}"
            )
    if not given:
        raise ReasoningConfigError("no modality given: use at least one of force, hand, image")
    return tuple(name for name in MODALITY_ORDER if name in given)


def modality_set_name(modalities: Iterable[str]) -> str:
    """The paper's name of a modality set (``all``, ``no-force``, ...), else e.g. ``force,image``."""
    ordered = canonical_modalities(modalities)
    for name, members in MODALITY_SETS.items():
        if members == ordered:
            return name
    return ",".join(ordered)


def _require_choice(what: str, value: object, choices: tuple[str, ...]) -> None:
    if value not in choices:
        raise ReasoningConfigError(
            f"unknown {what} {value!r}{_suggestion(str(value), choices)}; valid: {', '.join(choices)}"
        )


def _suggestion(value: str, choices: Iterable[str]) -> str:
    close = difflib.get_close_matches(value.lower(), list(choices), n=1, cutoff=0.5)
    return f" (did you mean {close[0]!r}?)" if close else ""


def _is_number(value: object) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)
