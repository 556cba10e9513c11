"""Parameter values as models write them: force (``80%``, ``firm``), angle (``half turn``), direction."""

from __future__ import annotations

import math
import re
from typing import Any

from chain_of_modality.plan.aliases import NAME_PATTERN, normalise_name
from chain_of_modality.plan.parse.text import unquote
from chain_of_modality.plan.skills import ARMS, MOTION_DIRECTIONS, TWIST_DIRECTIONS, Param
from chain_of_modality.tiers import TIER_FORCE, TIERS, force_tier

NUMBER = r"\d+(?:\.\d+)?"
"""A decimal number as a regular expression."""

KIND_HINTS = {
    "arm": " or ".join(ARMS),
    "name": "an object name",
    "force": "0-100 or " + "/".join(TIERS),
    "angle": "degrees, e.g. 180",
    "twist": " or ".join(TWIST_DIRECTIONS),
    "motion": ", ".join(MOTION_DIRECTIONS[:-1]) + " or " + MOTION_DIRECTIONS[-1],
}
"""What a value of each parameter kind looks like, for messages."""

_FORCE_WORDS = {  # the tiers' own names (chain_of_modality.tiers.TIERS) and words models use for them
    **{tier: tier for tier in TIERS},
    **dict.fromkeys(("light", "soft", "gentle", "low", "weak", "slight"), "light"),
    **dict.fromkeys(("medium", "moderate", "normal", "mid", "intermediate"), "medium"),
    **dict.fromkeys(("firm", "hard", "strong", "high", "tight", "heavy", "full"), "firm"),
}
_FORCE_FILLERS = frozenset({"force", "grip", "pressure", "level", "very", "a", "with", "amount", "of"})
_TWIST_WORDS = {
    **dict.fromkeys(("clockwise", "cw"), "clockwise"),
    **dict.fromkeys(("counterclockwise", "ccw", "anticlockwise", "acw"), "counterclockwise"),
}
_MOTION_WORDS = {
    **dict.fromkeys(("left", "leftward", "leftwards"), "left"),
    **dict.fromkeys(("right", "rightward", "rightwards"), "right"),
    **dict.fromkeys(("forward", "forwards", "front", "ahead"), "forward"),
    **dict.fromkeys(("backward", "backwards", "back"), "backward"),
    **dict.fromkeys(("up", "upward", "upwards"), "up"),
    **dict.fromkeys(("down", "downward", "downwards"), "down"),
}
_ARM_WORDS = {word: arm for arm in ARMS for word in (arm, arm[0])}  # "right", "r"
_ARM_FILLERS = frozenset({"hand", "arm", "gripper", "side", "the"})
_TURN_COUNTS = {"a": 1.0, "one": 1.0, "full": 1.0, "two": 2.0, "three": 3.0, "half": 0.5, "quarter": 0.25}
_ABSENT = frozenset({"none", "null", "nil", "n/a", "-"})

_ANGLE = re.compile(rf"(-?{NUMBER})\s*(°|º|deg|degs|degree|degrees|rad|rads|radian|radians)?")
_TURNS = re.compile(
    rf"(?:({NUMBER}|a|one|two|three)\s+)?(?:(half|quarter|full)\s+(?:a\s+)?)?(?:turns?|rotations?|revolutions?)"
)
_PERCENT = re.compile(rf"(-?{NUMBER})\s*(%|percent|/\s*100)?")
_FIND = re.compile(r"Find\s*\(\s*(.+?)\s*\)$", re.I)
_APPROXIMATE = re.compile(r"(?:~|≈|about|approx(?:\.|imately)?|around|roughly|ca\.)\s*(?=[-\d.])", re.I)
_REMARK = re.compile(r"(.*?)\s*\(([^()]*)\)")  # "85 (firm)": a value and a remark


class BadValue(Exception):
    """A value that does not fit its parameter; the message says why."""


def is_absent(value: Any) -> bool:
    """Whether a value says "no value" (``None``, ``'none'``, ``'n/a'``, ...)."""
    return value is None or (isinstance(value, str) and value.strip().lower() in _ABSENT)


def fits(param: Param, value: Any) -> bool:
    """Whether ``value`` can be read as a value of ``param``."""
    try:
        return convert(param, value)[0] is not None
    except BadValue:
        return False


def convert(param: Param, value: Any) -> tuple[Any, str | None]:
    """A parameter value in its schema type, and what was repaired (``"'firm' read as 85"``) or None.

    Raises:
        BadValue: the value does not fit the parameter.
    """
    if is_absent(value):
        return None, None
    expected = f"{param.name} must be {KIND_HINTS[param.kind]}, not {value!r}"
    if isinstance(value, int | float) and not isinstance(value, bool) and param.kind in ("force", "angle"):
        return _unsigned(param, float(value)), None
    if not isinstance(value, str):
        raise BadValue(expected)
    text = value.strip()
    approximate = _APPROXIMATE.match(text) if param.kind in ("force", "angle") else None
    if approximate:
        converted, _ = convert(param, text[approximate.end() :])
        return converted, f"{text!r} read as {_show(converted)}, the approximate value as written (a guess)"
    find = _FIND.fullmatch(text)
    found = unquote(find.group(1)) if find else text
    remark = None if find else _REMARK.fullmatch(found)
    if remark and remark.group(1):
        found = remark.group(1)
    converted = _READERS[param.kind](found)
    if converted is None:
        raise BadValue(expected)
    if param.kind in ("force", "angle"):
        converted = _unsigned(param, converted)
    if find:
        return converted, f"{_show(converted)} taken out of {text!r}"
    if remark and remark.group(1):
        said = _force_word_tier(remark.group(2))
        if param.kind == "force" and said and said != force_tier(converted):
            raise BadValue(f"force {found} is {force_tier(converted)}, but {text!r} says {said}")
        return converted, f"{text!r} read as {_show(converted)}, without the remark"
    plain = isinstance(converted, float) and re.fullmatch(rf"-?{NUMBER}", text)
    if not plain and converted != text:
        return converted, f"{text!r} read as {_show(converted)}"
    return converted, None


def _unsigned(param: Param, value: float) -> float:
    """``value`` if it is not negative; a sign would have to stand for a direction, which is not guessed."""
    if value >= 0:
        return value
    if param.kind == "angle":
        raise BadValue(
            f"a signed angle ({value:g}) is not read: give 'direction' (clockwise or counterclockwise) "
            f"and a positive angle, e.g. direction='counterclockwise', angle={-value:g}"
        )
    raise BadValue(f"force must be 0-100, not {value:g}")


def _read_arm(text: str) -> str | None:
    words = [word for word in re.findall(r"[a-z]+", text.lower()) if word not in _ARM_FILLERS]
    return _ARM_WORDS.get(words[0]) if len(words) == 1 else None


def _read_name(text: str) -> str | None:
    name = normalise_name(text.strip(".,;: "))
    if not NAME_PATTERN.fullmatch(name) or re.fullmatch(r"[\d_]+", name):
        return None
    return name


def _read_force(text: str) -> float | None:
    """A 0-100 force from ``80``, ``80%`` or a force word (:data:`chain_of_modality.tiers.TIER_FORCE`)."""
    lowered = text.lower()
    number = _PERCENT.fullmatch(lowered)
    if number:
        return float(number.group(1))
    tier = _force_word_tier(lowered)
    return TIER_FORCE[tier] if tier else None


def _force_word_tier(text: str) -> str | None:
    """The tier that words such as ``firm grip`` name, or None (no word, an unknown or mixed one)."""
    words = [word for word in re.findall(r"[a-z]+", text.lower()) if word not in _FORCE_FILLERS]
    tiers = {_FORCE_WORDS.get(word) for word in words}
    return tiers.pop() if len(tiers) == 1 and None not in tiers else None


def _read_angle(text: str) -> float | None:
    """Degrees from ``180``, ``180 deg``, ``180°``, ``3.14 rad``, ``half turn`` or ``2 turns``."""
    lowered = text.lower().strip()
    sign = "-" if lowered.startswith("-") else ""
    lowered = sign + re.sub(r"[\s\-]+", " ", lowered.removeprefix(sign)).strip()
    angle = _ANGLE.fullmatch(lowered)
    if angle:
        value, unit = float(angle.group(1)), angle.group(2) or ""
        return round(math.degrees(value), 1) if unit.startswith("rad") else value
    turns = _TURNS.fullmatch(lowered)
    if not turns or not (turns.group(1) or turns.group(2)):
        return None
    count = turns.group(1) or "one"
    count_value = float(count) if count[0].isdigit() else _TURN_COUNTS[count]
    return 360.0 * count_value * _TURN_COUNTS.get(turns.group(2) or "full", 1.0)


_READERS = {
    "arm": _read_arm,
    "name": _read_name,
    "force": _read_force,
    "angle": _read_angle,
    "twist": lambda text: _TWIST_WORDS.get(re.sub(r"[\s_\-]", "", text.lower())),
    "motion": lambda text: _MOTION_WORDS.get(re.sub(r"[\s_\-]", "", text.lower())),
}


def _show(value: Any) -> str:
    if isinstance(value, float):
        return f"{value:g}"
    return repr(value)
