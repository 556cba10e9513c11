"""Arguments to a `Step`: skill names in any spelling, keyword synonyms, positional values placed by kind."""

from __future__ import annotations

import difflib
import re
from typing import Any

from pydantic import ValidationError

from chain_of_modality.errors import PlanParseError
from chain_of_modality.plan.parse.spans import TIME_KEYS, read_span
from chain_of_modality.plan.parse.values import KIND_HINTS, BadValue, convert, fits, is_absent
from chain_of_modality.plan.schema import Step
from chain_of_modality.plan.skills import SKILLS_BY_NAME, Skill

_KEY_SYNONYMS = {
    **dict.fromkeys(("hand", "gripper"), "arm"),
    **dict.fromkeys(("obj", "object_name"), "object"),
    **dict.fromkeys(("target_name", "target_object"), "target"),
    "dir": "direction",
    "degrees": "angle",
}
_SKILL_KEYS = {re.sub(r"_", "", name).lower(): skill for name, skill in SKILLS_BY_NAME.items()}


def resolve_skill(name: str) -> Skill | None:
    """The skill ``name`` spells in any case, with spaces, hyphens or underscores (``move to``), or None."""
    key = re.sub(r"[\s_\-]", "", name).lower()
    return _SKILL_KEYS.get(key)


def build_step(
    skill_name: str, arguments: list[tuple[str | None, Any]], where: str, at: str, repairs: list[str]
) -> Step:
    """A Step from a skill name and its (keyword or None, value) arguments.

    Args:
        skill_name: as written.
        arguments: keyword arguments (keyword as written) and positional ones (keyword None).
        where: the context that starts an error message (``line 3 'Grasp(...)'``).
        at: the context that starts a repair (``line 3``).
        repairs: collects what was repaired.

    Raises:
        PlanParseError: the skill is unknown, or an argument is unknown, repeated, missing or does
            not fit; the message starts with ``where``.
    """
    skill = resolve_skill(skill_name)
    if skill is None:
        raise PlanParseError(f"{where}: {_unknown_skill(skill_name)}")
    if skill.name != skill_name:
        repairs.append(f"{at}: skill {skill_name!r} read as {skill.name!r}")
    given: dict[str, Any] = {}
    span: dict[str, Any] = {}
    positional: list[Any] = []
    for keyword, value in arguments:
        if keyword is None:
            positional.append(value)
            continue
        name = _parameter_name(keyword, skill, given, at, repairs)
        if name in TIME_KEYS:
            span[name] = value
            continue
        if skill.param(name) is None:
            raise PlanParseError(f"{where}: {skill.name} takes no {name!r} (its parameters: {_names(skill)})")
        if name in given:
            raise PlanParseError(f"{where}: {name!r} is given twice")
        given[name] = value
    try:
        values = _assign_positional(skill, positional, given, at, repairs)
        fields: dict[str, Any] = {"skill": skill.name}
        for param in skill.params:
            if param.name in values:
                value, repair = convert(param, values[param.name])
                if repair:
                    repairs.append(f"{at}: {param.name} {repair}")
                if value is not None:
                    fields[param.name] = value
        fields.update(read_span(span))
    except BadValue as problem:
        raise PlanParseError(f"{where}: {problem}") from None
    for param in skill.params:
        if param.required and param.name not in fields:
            raise PlanParseError(f"{where}: {skill.name} needs {param.name!r} ({KIND_HINTS[param.kind]})")
    try:
        return Step(**fields)
    except ValidationError as error:
        reasons = "; ".join(item["msg"].removeprefix("Value error, ") for item in error.errors())
        raise PlanParseError(f"{where}: {reasons}") from None


def _parameter_name(keyword: str, skill: Skill, given: dict[str, Any], at: str, repairs: list[str]) -> str:
    """The parameter a keyword names: spelling normalised, ``object``/``target`` swapped if needed."""
    name = re.sub(r"[\s\-]+", "_", keyword.strip().lower())
    name = _KEY_SYNONYMS.get(name, name)
    swaps = {"object": "target", "target": "object"}
    other = swaps.get(name)
    if other and skill.param(name) is None and skill.param(other) is not None and other not in given:
        repairs.append(f"{at}: {name!r} read as {other!r} ({skill.name} takes a {other})")
        return other
    return name


def _assign_positional(
    skill: Skill, positional: list[Any], given: dict[str, Any], at: str, repairs: list[str]
) -> dict[str, Any]:
    """Keyword values plus positional ones, each given to the next open parameter whose kind it fits.

    An optional name is skipped for a value that fits a later force or direction
    (``Grasp('right', 'firm')`` has no object). An absent value (``None``) holds the next
    parameter's place. A value that fits no later parameter goes to an earlier open one it fits
    (``Twist('right', 180, 'ccw')``), which is noted.
    """
    values = dict(given)
    order = [param.name for param in skill.params]
    placed: list[int] = []
    for number, value in enumerate(positional, 1):
        later = [
            p for p in skill.params if p.name not in values and order.index(p.name) > max(placed, default=-1)
        ]
        open_params = [param for param in skill.params if param.name not in values]
        if not open_params:
            raise BadValue(
                f"{skill.name} takes {len(order)} arguments ({_names(skill)}); {value!r} is one more"
            )
        if is_absent(value):
            param = (later or open_params)[0]
        else:
            fitting = [p for p in later if fits(p, value)]
            specific = [p for p in fitting if p.kind != "name"]
            if fitting and fitting[0].kind == "name" and not fitting[0].required and specific:
                fitting = specific
            param = fitting[0] if fitting else next((p for p in open_params if fits(p, value)), None)
        if param is None:
            hints = ", ".join(f"{p.name} ({KIND_HINTS[p.kind]})" for p in open_params)
            raise BadValue(
                f"argument {number} {value!r} fits none of {skill.name}'s open parameters: {hints}"
            )
        values[param.name] = value
        placed.append(order.index(param.name))
    if placed != sorted(placed):
        assigned = ", ".join(f"{order[index]}={values[order[index]]!r}" for index in placed)
        repairs.append(f"{at}: positional arguments read by their kind as {assigned}")
    return values


def _unknown_skill(name: str) -> str:
    close = difflib.get_close_matches(name, list(SKILLS_BY_NAME), n=1, cutoff=0.6)
    suggestion = f"; did you mean {close[0]}?" if close else ""
    return f"unknown skill {name!r}{suggestion} (skills: {', '.join(SKILLS_BY_NAME)})"


def _names(skill: Skill) -> str:
    return ", ".join(param.name for param in skill.params)
