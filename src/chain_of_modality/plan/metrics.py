"""Plan metrics (paper, section IV): per-step matching, exact accuracy, similarity, and a score report.

Step matching (shared with the compiler), field by field; a difference in any field makes the steps differ:

- ``skill``, ``arm`` and ``direction`` must be equal.
- ``object`` and ``target`` are both compared, each through the task's aliases
  (:class:`~chain_of_modality.plan.aliases.AliasTable`; ``bottle_cap`` = ``cap``); without aliases,
  normalised names must be equal (``Bottle cap`` = ``bottle_cap``).
- ``force`` must fall in the same tier, light < 34 <= medium < 67 <= firm (the tiers of
  :func:`chain_of_modality.tiers.force_tier`).
- ``angle`` values may differ by at most :data:`ANGLE_TOLERANCE_DEG` (45 degrees), without
  wrapping round: 360 degrees is a full turn, not no turn.
- An optional object left out on one side agrees (``Release(arm='right')`` matches
  ``Release(arm='right', object='cap')``: the hand releases what it holds, as the paper's listings
  write it). Every other optional value present on one side and absent (``None``) on the other is a
  difference (``Move_to`` with and without a pushing force): the plans say different things.
- The time span (``start``/``end``) is not compared: it locates a step in the demonstration,
  it is not part of what the robot does.

Exact accuracy is 1 when the plans have equal lengths and every step matches its counterpart in
order, else 0.

Similarity is ``difflib.SequenceMatcher``'s ratio ``2 * M / T`` over the two step sequences
(``T`` steps in all, ``M`` steps in matching blocks), with :func:`steps_match` as the equality.
SequenceMatcher needs hashable, exactly equal tokens, which the 45-degree angle tolerance cannot
give (170 matches 200 and 200 matches 240, but 170 does not match 240, so no bucketing of angles
agrees with the matching at every pair). :func:`matching_blocks` therefore runs SequenceMatcher's
own algorithm with a predicate: the longest block of pairwise-matching steps (the earliest in the
plan, then in the truth, on ties), then the same recursively left and right of it. With an exact
equality it returns what SequenceMatcher returns (the tests check this against difflib), so the
figure is the paper's "longest common string" similarity. It is not the longest common
subsequence: for ``[0, 2, 1, 2, 0, 2]`` against ``[2, 1, 1, 0, 2]`` SequenceMatcher finds 2
matching tokens where a longest common subsequence has 4, and so does this module.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal, TypeVar

from chain_of_modality.errors import PlanParseError
from chain_of_modality.plan.aliases import AliasTable, alias_table
from chain_of_modality.plan.parse import parse_plan
from chain_of_modality.plan.schema import Step, TaskPlan, load_plan
from chain_of_modality.plan.skills import SKILLS_BY_NAME
from chain_of_modality.tiers import force_tier

ANGLE_TOLERANCE_DEG = 45.0
"""Largest difference [degrees] between two angles that still match."""

Status = Literal["matched", "substituted", "missing", "extra"]
Aliases = Mapping[str, Sequence[str]] | AliasTable | None

_NAME_FIELDS = ("object", "target")
_T = TypeVar("_T")


@dataclass(frozen=True)
class FieldDifference:
    """One field in which a plan step differs from the ground-truth step.

    Attributes:
        field: ``skill``, ``arm``, ``object``, ``target``, ``force tier``, ``direction`` or ``angle``.
        plan: the plan's value, as shown to people (``none`` when absent).
        truth: the ground truth's value.
    """

    field: str
    plan: str
    truth: str

    def __str__(self) -> str:
        return f"{self.field} {self.plan} vs {self.truth}"


def step_differences(step: Step, truth: Step, aliases: Aliases = None) -> tuple[FieldDifference, ...]:
    """How ``step`` differs from ``truth``; empty when they match (the rules in the module docstring)."""
    table = alias_table(aliases)
    differences = [
        FieldDifference(name, _show(getattr(step, name)), _show(getattr(truth, name)))
        for name in ("skill", "arm")
        if getattr(step, name) != getattr(truth, name)
    ]
    for name in _NAME_FIELDS:
        ours, theirs = getattr(step, name), getattr(truth, name)
        if _optional_and_left_out(step, name, ours, theirs):
            continue
        if _canonical(ours, table) != _canonical(theirs, table):
            differences.append(FieldDifference(name, _show(ours), _show(theirs)))
    if _tier(step.force) != _tier(truth.force):
        differences.append(FieldDifference("force tier", _show_force(step.force), _show_force(truth.force)))
    if step.direction != truth.direction:
        differences.append(FieldDifference("direction", _show(step.direction), _show(truth.direction)))
    if not _angles_match(step.angle, truth.angle):
        differences.append(FieldDifference("angle", _show(step.angle), _show(truth.angle)))
    return tuple(differences)


def _optional_and_left_out(step: Step, name: str, ours: str | None, theirs: str | None) -> bool:
    """An optional object left out on one side agrees: ``Release('right')`` releases what it holds."""
    param = SKILLS_BY_NAME[step.skill].param(name) if step.skill in SKILLS_BY_NAME else None
    return param is not None and not param.required and (ours is None or theirs is None)


def steps_match(step: Step, truth: Step, aliases: Aliases = None) -> bool:
    """Whether ``step`` matches ``truth``: skill, arm, names (via aliases), force tier, direction, angle."""
    return not step_differences(step, truth, aliases)


def exact_accuracy(plan: TaskPlan, truth: TaskPlan, aliases: Aliases = None) -> float:
    """1.0 when both plans have the same length and every step matches in order, else 0.0."""
    table = alias_table(aliases)
    same = len(plan) == len(truth) and all(
        steps_match(step, true_step, table) for step, true_step in zip(plan.steps, truth.steps, strict=True)
    )
    return 1.0 if same else 0.0


def similarity(plan: TaskPlan, truth: TaskPlan, aliases: Aliases = None) -> float:
    """SequenceMatcher's ratio ``2 * M / T`` with :func:`steps_match` as the equality, in [0, 1]."""
    table = alias_table(aliases)
    blocks = matching_blocks(plan.steps, truth.steps, lambda a, b: steps_match(a, b, table))
    return _ratio(blocks, len(plan), len(truth))


def matching_blocks(
    a: Sequence[_T], b: Sequence[_T], equal: Callable[[_T, _T], bool]
) -> list[tuple[int, int, int]]:
    """``difflib.SequenceMatcher(None, a, b).get_matching_blocks()`` with ``equal`` as the equality.

    Returns:
        ``(i, j, n)`` triples, increasing in ``i`` and ``j``, each saying ``a[i:i + n]`` matches
        ``b[j:j + n]`` element by element; adjacent blocks merged, and without difflib's final
        ``(len(a), len(b), 0)`` sentinel.
    """
    matches = [[equal(x, y) for y in b] for x in a]
    blocks: list[tuple[int, int, int]] = []
    pending = [(0, len(a), 0, len(b))]
    while pending:
        alo, ahi, blo, bhi = pending.pop()
        i, j, size = _longest_block(matches, alo, ahi, blo, bhi)
        if size == 0:
            continue
        blocks.append((i, j, size))
        if alo < i and blo < j:
            pending.append((alo, i, blo, j))
        if i + size < ahi and j + size < bhi:
            pending.append((i + size, ahi, j + size, bhi))
    merged: list[tuple[int, int, int]] = []
    for i, j, size in sorted(blocks):
        if merged and merged[-1][0] + merged[-1][2] == i and merged[-1][1] + merged[-1][2] == j:
            merged[-1] = (merged[-1][0], merged[-1][1], merged[-1][2] + size)
        else:
            merged.append((i, j, size))
    return merged


def _longest_block(matches: list[list[bool]], alo: int, ahi: int, blo: int, bhi: int) -> tuple[int, int, int]:
    """The ``find_longest_match`` of difflib without junk: longest, then earliest in ``a``, then in ``b``."""
    best = (alo, blo, 0)
    run_ending_at: dict[int, int] = {}
    for i in range(alo, ahi):
        runs: dict[int, int] = {}
        for j in range(blo, bhi):
            if matches[i][j]:
                size = runs[j] = run_ending_at.get(j - 1, 0) + 1
                if size > best[2]:
                    best = (i - size + 1, j - size + 1, size)
        run_ending_at = runs
    return best


def _ratio(blocks: list[tuple[int, int, int]], n_a: int, n_b: int) -> float:
    total = n_a + n_b
    return 2.0 * sum(size for _, _, size in blocks) / total if total else 1.0


@dataclass(frozen=True)
class StepComparison:
    """One line of a plan diff.

    Attributes:
        status: ``matched``, ``substituted`` (paired with a truth step it differs from),
            ``missing`` (a truth step the plan lacks) or ``extra`` (a plan step the truth lacks).
        plan_index: the plan step's position, from 1; None when missing.
        truth_index: the truth step's position, from 1; None when extra.
        plan_step: the plan step, or None.
        truth_step: the truth step, or None.
        differences: the fields that differ (substituted steps only).
    """

    status: Status
    plan_index: int | None
    truth_index: int | None
    plan_step: Step | None
    truth_step: Step | None
    differences: tuple[FieldDifference, ...] = ()

    def to_json(self) -> dict[str, Any]:
        """This comparison as a JSON object (steps in canonical text)."""
        return {
            "status": self.status,
            "plan_index": self.plan_index,
            "truth_index": self.truth_index,
            "plan": self.plan_step.to_text() if self.plan_step else None,
            "truth": self.truth_step.to_text() if self.truth_step else None,
            "differences": [
                {"field": item.field, "plan": item.plan, "truth": item.truth} for item in self.differences
            ],
        }


@dataclass(frozen=True)
class ScoreReport:
    """A plan scored against the ground truth: both metrics and the step-by-step diff.

    Attributes:
        plan: the plan scored.
        truth: the ground-truth plan.
        accuracy: exact accuracy, 1.0 or 0.0.
        similarity: SequenceMatcher ratio with the step matching, in [0, 1].
        comparisons: the diff, in plan and truth order.
        repairs: what the tolerant parser repaired when the plan came from a model reply.
    """

    plan: TaskPlan
    truth: TaskPlan
    accuracy: float
    similarity: float
    comparisons: tuple[StepComparison, ...]
    repairs: tuple[str, ...] = ()

    def summary(self) -> str:
        """One line: ``accuracy 0, similarity 0.857 (6 of 7 steps matched, plan has 7)``."""
        matched = sum(item.status == "matched" for item in self.comparisons)
        return (
            f"accuracy {self.accuracy:g}, similarity {self.similarity:.3f} "
            f"({matched} of {len(self.truth)} truth steps matched, plan has {len(self.plan)})"
        )

    def diff_lines(self) -> list[str]:
        """The diff for people, one comparison a line (matched / substituted / missing / extra)."""
        width = len(str(max(len(self.plan), len(self.truth), 1)))
        return [_diff_line(item, width) for item in self.comparisons]

    def to_json(self) -> dict[str, Any]:
        """The report as a JSON object (what ``com score --json`` prints)."""
        return {
            "accuracy": self.accuracy,
            "similarity": self.similarity,
            "plan_steps": len(self.plan),
            "truth_steps": len(self.truth),
            "steps": [item.to_json() for item in self.comparisons],
            "repairs": list(self.repairs),
        }


def score_plans(
    plan: TaskPlan, truth: TaskPlan, aliases: Aliases = None, *, repairs: Sequence[str] = ()
) -> ScoreReport:
    """Score ``plan`` against ``truth``: accuracy, similarity and the diff from the same matching blocks.

    Between two matching blocks, the plan's and the truth's steps are paired in order as
    substitutions; what is left over is extra (plan) or missing (truth).
    """
    table = alias_table(aliases)
    blocks = matching_blocks(plan.steps, truth.steps, lambda a, b: steps_match(a, b, table))
    comparisons: list[StepComparison] = []
    i = j = 0
    for block_i, block_j, size in [*blocks, (len(plan), len(truth), 0)]:
        comparisons.extend(_gap(plan.steps, truth.steps, range(i, block_i), range(j, block_j), table))
        comparisons.extend(
            StepComparison("matched", k + 1, m + 1, plan.steps[k], truth.steps[m])
            for k, m in zip(range(block_i, block_i + size), range(block_j, block_j + size), strict=True)
        )
        i, j = block_i + size, block_j + size
    return ScoreReport(
        plan=plan,
        truth=truth,
        accuracy=exact_accuracy(plan, truth, table),
        similarity=_ratio(blocks, len(plan), len(truth)),
        comparisons=tuple(comparisons),
        repairs=tuple(repairs),
    )


def score_files(plan_path: str | Path, truth_path: str | Path, aliases: Aliases = None) -> ScoreReport:
    """Score a plan file against a ground-truth ``plan.json`` (what ``com score`` runs).

    Args:
        plan_path: a ``plan.json`` file, or any other file holding a model reply, which is read by
            the tolerant parser (:func:`chain_of_modality.plan.parse.parse_plan`); its repairs are
            in the report.
        truth_path: the ground-truth ``plan.json``.
        aliases: the task's object aliases, canonical name -> other names.

    Raises:
        PlanParseError: a file is missing, unreadable, or not a plan; the message names the file.
    """
    plan_path = Path(plan_path)
    truth = load_plan(truth_path)
    if plan_path.suffix.lower() == ".json":
        return score_plans(load_plan(plan_path), truth, aliases)
    try:
        reply = plan_path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise PlanParseError(f"{plan_path}: no such file") from None
    except (OSError, UnicodeDecodeError) as error:
        raise PlanParseError(f"{plan_path}: cannot read it as text ({error})") from None
    try:
        parsed = parse_plan(reply)
    except PlanParseError as error:
        raise PlanParseError(f"{plan_path}: {error}") from None
    return score_plans(parsed.plan, truth, aliases, repairs=parsed.repairs)


def _gap(
    plan: Sequence[Step], truth: Sequence[Step], plan_range: range, truth_range: range, table: AliasTable
) -> list[StepComparison]:
    """The comparisons between two matching blocks: substitutions in order, then extra or missing."""
    paired = min(len(plan_range), len(truth_range))
    comparisons = [
        StepComparison(
            "substituted", k + 1, m + 1, plan[k], truth[m], step_differences(plan[k], truth[m], table)
        )
        for k, m in zip(plan_range[:paired], truth_range[:paired], strict=True)
    ]
    comparisons.extend(StepComparison("extra", k + 1, None, plan[k], None) for k in plan_range[paired:])
    comparisons.extend(StepComparison("missing", None, m + 1, None, truth[m]) for m in truth_range[paired:])
    return comparisons


def _canonical(name: str | None, table: AliasTable) -> str | None:
    return None if name is None else table.canonical(name)


def _tier(force: float | None) -> str | None:
    return None if force is None else force_tier(force)


def _angles_match(angle: float | None, truth: float | None) -> bool:
    if angle is None or truth is None:
        return angle is truth
    return abs(angle - truth) <= ANGLE_TOLERANCE_DEG


def _show(value: str | float | None) -> str:
    if value is None:
        return "none"
    return repr(value) if isinstance(value, str) else f"{value:g}"


def _show_force(force: float | None) -> str:
    return "none" if force is None else f"{force_tier(force)} ({_show(force)})"


def _diff_line(item: StepComparison, width: int) -> str:
    """One line for people: status, positions, the plan step, and how it differs from the truth."""
    plan_at = f"plan {item.plan_index}" if item.plan_index else ""
    truth_at = f"truth {item.truth_index}" if item.truth_index else ""
    head = f"{item.status:<11} {plan_at:<{width + 5}} {truth_at:<{width + 6}}"
    if item.status == "missing":
        return f"{head}  {item.truth_step.to_text()}"
    text = item.plan_step.to_text()
    truth_text = item.truth_step.to_text() if item.truth_step else None
    if item.status == "extra":
        return f"{head}  {text}"
    if item.status == "matched":
        return f"{head}  {text}" if text == truth_text else f"{head}  {text} ~ truth {truth_text}"
    differs = "; ".join(str(difference) for difference in item.differences)
    return f"{head}  {text} != truth {truth_text}: {differs}"
