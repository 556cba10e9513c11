"""Plans: the skill vocabulary, the `TaskPlan` / `Step` schema and its canonical text, parsing, metrics."""

from chain_of_modality.plan.aliases import AliasTable, normalise_name
from chain_of_modality.plan.metrics import (
    ScoreReport,
    exact_accuracy,
    score_files,
    score_plans,
    similarity,
    steps_match,
)
from chain_of_modality.plan.parse import ParseResult, looks_like_refusal, parse_plan
from chain_of_modality.plan.schema import Step, TaskPlan, load_plan, save_plan
from chain_of_modality.plan.skills import SKILLS, SKILLS_BY_NAME

__all__ = [
    "SKILLS",
    "SKILLS_BY_NAME",
    "AliasTable",
    "ParseResult",
    "ScoreReport",
    "Step",
    "TaskPlan",
    "exact_accuracy",
    "load_plan",
    "looks_like_refusal",
    "normalise_name",
    "parse_plan",
    "save_plan",
    "score_files",
    "score_plans",
    "similarity",
    "steps_match",
]
