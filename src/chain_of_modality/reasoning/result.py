"""What an analysis gives back, and the names all analysers share (the built-in reasoner, the plan stage).

The lowest module of ``reasoning``: :mod:`~chain_of_modality.reasoning.analyze` (which dispatches to
a model or the built-in reasoner) and :mod:`~chain_of_modality.reasoning.builtin` (which is one)
both build on it, so neither imports the other's caller.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, Protocol

from chain_of_modality.demo.folder import MultimodalDemo
from chain_of_modality.plan.schema import TaskPlan
from chain_of_modality.reasoning.config import AnalysisConfig
from chain_of_modality.vlm.base import UsageReport

BUILTIN = "builtin"
"""The name of the offline built-in reasoner (``--vlm builtin``)."""

FINAL_STAGE = "final"
"""Stage label of the request that yields the plan (usage and ``AnalysisResult.stages``)."""


@dataclass(frozen=True)
class AnalysisResult:
    """What an analysis found.

    Attributes:
        plan: the plan of the demonstration.
        stages: stage -> its text, in the order written: ``force``, ``hand``, ``image`` (those the
            strategy analyses separately) and ``final`` (the reply the plan was read from).
        usage: model calls, tokens and cache hits per stage (empty for the built-in reasoner).
        prompt_tokens: estimated prompt tokens of every request sent, re-asks included.
        repairs: what the plan parser repaired or ignored to read the plan.
    """

    plan: TaskPlan
    stages: Mapping[str, str]
    usage: UsageReport = field(default_factory=UsageReport)
    prompt_tokens: int = 0
    repairs: tuple[str, ...] = ()

    def to_json(self) -> dict[str, Any]:
        """What ``com analyze --json`` prints: the plan's steps, the stages, calls, tokens and cache hits."""
        total = self.usage.total
        return {
            "plan": self.plan.to_json()["steps"],
            "stages": dict(self.stages),
            "calls": total.calls,
            "tokens_in": total.tokens_in,
            "tokens_out": total.tokens_out,
            "cache_hits": total.cache_hits,
            "prompt_tokens": self.prompt_tokens,
        }


class Reasoner(Protocol):
    """Anything that analyses a demonstration by itself (the built-in reasoner)."""

    def analyze(self, demo: MultimodalDemo, config: AnalysisConfig) -> AnalysisResult:
        """The analysis of ``demo`` under ``config``."""
        ...
