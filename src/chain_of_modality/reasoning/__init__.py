"""Reasoning: Chain-of-Modality and the paper's baselines over modality subsets, and their prompts.

``analyze(demo, backend, AnalysisConfig(strategy="com", modalities=("force", "hand", "image")))``
gives an :class:`AnalysisResult` (plan, stage texts, usage, prompt tokens); ``preview`` shows the
requests without a model. Prompt templates are the files of ``reasoning/prompts/``; the one
example demonstration is bundled in ``reasoning/example/``.
"""

from chain_of_modality.reasoning.analysis_text import (
    Findings,
    HandFinding,
    ObjectFinding,
    render_plan,
    render_sections,
    render_stage,
    split_sections,
)
from chain_of_modality.reasoning.analyze import Preview, analyze, preview
from chain_of_modality.reasoning.config import (
    CHAINS,
    FRAME_SELECTIONS,
    MODALITY_ORDER,
    MODALITY_SETS,
    STRATEGIES,
    AnalysisConfig,
    modality_set_name,
    parse_modalities,
)
from chain_of_modality.reasoning.errors import MissingModalityError, ReasoningConfigError
from chain_of_modality.reasoning.result import BUILTIN, AnalysisResult, Reasoner
from chain_of_modality.reasoning.transcript import render_requests

__all__ = [
    "BUILTIN",
    "CHAINS",
    "FRAME_SELECTIONS",
    "MODALITY_ORDER",
    "MODALITY_SETS",
    "STRATEGIES",
    "AnalysisConfig",
    "AnalysisResult",
    "Findings",
    "HandFinding",
    "MissingModalityError",
    "ObjectFinding",
    "Preview",
    "Reasoner",
    "ReasoningConfigError",
    "analyze",
    "modality_set_name",
    "parse_modalities",
    "preview",
    "render_plan",
    "render_requests",
    "render_sections",
    "render_stage",
    "split_sections",
]
