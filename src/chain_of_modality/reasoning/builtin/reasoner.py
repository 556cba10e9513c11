"""The built-in reasoner's entry: the stages in the chain's order, and what fewer modalities leave unknown."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

from chain_of_modality.demo.folder import MultimodalDemo
from chain_of_modality.reasoning.analysis_text import Findings, HandFinding, render_plan, render_stage
from chain_of_modality.reasoning.builtin.carries import carries_seen
from chain_of_modality.reasoning.builtin.force import force_kind_of, force_stage
from chain_of_modality.reasoning.builtin.hands import hand_stage
from chain_of_modality.reasoning.builtin.objects import image_stage
from chain_of_modality.reasoning.builtin.plan import UNMEASURED_FORCE, final_stage
from chain_of_modality.reasoning.config import MODALITY_ORDER, AnalysisConfig
from chain_of_modality.reasoning.result import BUILTIN, FINAL_STAGE, AnalysisResult
from chain_of_modality.signals import ForceEvent


@dataclass(frozen=True)
class BuiltinAnalysis(AnalysisResult):
    """What the built-in reasoner produced for one demo: an analysis result without model calls.

    Attributes:
        findings: the structured findings of every stage.
        notes: what it could not know with the modalities given, one line each.
    """

    findings: Findings | None = None
    notes: tuple[str, ...] = field(default=())


class BuiltinReasoner:
    """Chain-of-Modality by signal processing: the offline default backend.

    The strategy of the config does not apply (one deterministic analyser); its modalities do:
    a modality left out is not read, and the stage texts say what that leaves unknown.
    """

    name = BUILTIN

    def analyze(self, demo: MultimodalDemo, config: AnalysisConfig | None = None) -> BuiltinAnalysis:
        """Analyse one demo with the modalities of ``config``.

        Raises:
            MissingModalityError: ``config`` asks for a modality the demo lacks.
        """
        modalities = (config or AnalysisConfig()).modalities
        notes = []
        force = force_stage(demo) if "force" in modalities else None
        force_kind = force_kind_of(demo)
        if force is None:
            notes.append(f"No force analysed: every force is the unmeasured default {UNMEASURED_FORCE:g}.")
        if "hand" in modalities:
            hands = hand_stage(demo, force)
        elif force is not None:
            hands = _actions_without_hands(force, force_kind, demo)
            notes.append("No hand pose analysed: each force event is read as one action of the hand at it.")
        else:
            hands = []
            notes.append("No hand pose and no force analysed: no action can be told from frames alone.")
        if "image" in modalities and demo.masks is None:
            notes.append(
                "The demo has no object masks: naming objects in raw video needs a model backend; "
                "objects stay unnamed."
            )
        with_pose = "hand" in modalities
        objects = image_stage(demo, hands, with_hand_pose=with_pose) if "image" in modalities else []
        if objects:
            hands, objects = carries_seen(demo, hands, objects)
        if "image" not in modalities:
            notes.append("No images analysed: objects stay unnamed.")
        armband = demo.manifest.armband if force_kind == "emg" else None
        findings = Findings(force_kind, armband, tuple(force or ()), tuple(hands), tuple(objects))
        plan = final_stage(findings)
        stages = {}
        for i, modality in enumerate(m for m in MODALITY_ORDER if m in modalities):
            stages[modality] = render_stage(modality, findings, known=modalities[:i])
        if "image" in modalities and demo.masks is None:
            stages["image"] = notes[-1]
        text = render_plan(plan)
        stages[FINAL_STAGE] = "\n".join([*notes, text]) if notes else text
        return BuiltinAnalysis(plan=plan, stages=stages, findings=findings, notes=tuple(notes))


def _actions_without_hands(
    force: Sequence[ForceEvent], force_kind: str, demo: MultimodalDemo
) -> list[HandFinding]:
    """Without hand pose: each force event is one action of the armband arm (EMG) or a hit (sound)."""
    arm = demo.manifest.armband or "right"
    action = "hit" if force_kind == "audio" else "grasp"
    return [HandFinding(arm, action, f.start, f.end, i) for i, f in enumerate(force)]
