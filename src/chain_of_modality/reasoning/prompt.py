"""The messages of every strategy, from the templates in ``prompts/`` and the two demonstrations' material.

Every prompt has the paper's three parts: the description and data format of each modality used,
the skill vocabulary with its parameters (rendered from :data:`~chain_of_modality.plan.skills.SKILLS`),
and ONE example demonstration (``example_apple_can``) with its expected analysis, shown in exactly
the form the demonstration to analyse is given in. Nothing says what the task is.

Layouts of the data of a demonstration: *per modality* (:meth:`PromptBuilder.modality_data`, what
one stage turn shows), *separate* (each modality in its own block, one after the other) and
*interleaved* (stretch after stretch, each with the frame at its start and the series rows
during it: the ``merged`` strategies).
"""

from __future__ import annotations

from collections.abc import Collection, Mapping, Sequence
from typing import Literal

from chain_of_modality.plan.schema import Step, TaskPlan
from chain_of_modality.plan.skills import MOTION_DIRECTIONS, SKILLS, TWIST_DIRECTIONS
from chain_of_modality.reasoning.analysis_text import (
    PLAN_LABEL,
    STAGE_HEADINGS,
    Findings,
    render_sections,
    render_stage,
)
from chain_of_modality.reasoning.builtin.hands import holds_for_other
from chain_of_modality.reasoning.builtin.plan import BRACING_FORCE, UNMEASURED_FORCE
from chain_of_modality.reasoning.config import AnalysisConfig, Modality
from chain_of_modality.reasoning.encode import STILL_PX, Frame, force_table, hand_table
from chain_of_modality.reasoning.example import senses
from chain_of_modality.reasoning.material import Material
from chain_of_modality.reasoning.templates import fill, fill_parts
from chain_of_modality.signals.events import FIRM_FROM, LIGHT_BELOW
from chain_of_modality.signals.force import DEFAULT_DB_RANGE
from chain_of_modality.tiers import TIERS
from chain_of_modality.vlm.messages import ImagePart, Message, Part, TextPart

Layout = Literal["separate", "interleaved"]
Answer = Literal["direct", "chained", "independent"]

STAGE_NAMES: dict[str, str] = {"force": "force", "hand": "hand pose", "image": "image"}
"""How prompts name each stage's analysis."""

FRAME_LABEL = "frame at t={time:.2f} s"
"""The text before each frame (the image modality's description explains it)."""

_MIRRORED_VIEW = " (the video is mirrored: turns on screen appear reversed)"
UNMEASURED_NOTE = "# force not measured"
"""The comment the prompts teach for a step whose force no sensor measured (see ``skills.md``)."""
_EXAMPLE_STEP = Step(skill="Grasp", arm="left", object="can", force=80)


class PromptBuilder:
    """Builds the messages of the strategies for one demonstration and the example.

    Args:
        config: the analysis settings.
        demo: the demonstration to analyse, encoded.
        example: the example demonstration, encoded with the same settings.
        example_findings: what the example's expected analyses say.
        example_plan: the example's expected plan.
    """

    def __init__(
        self,
        config: AnalysisConfig,
        demo: Material,
        example: Material,
        example_findings: Findings,
        example_plan: TaskPlan,
    ) -> None:
        self.config = config
        self.demo = demo
        self.example = example
        self.example_findings = example_findings
        self.example_plan = example_plan

    @property
    def modalities(self) -> tuple[Modality, ...]:
        """The modalities analysed, in chain order."""
        return self.config.modalities

    # --- messages ------------------------------------------------------------------------------

    def system(self, framing: str, *, skills: bool = True) -> Message:
        """The system message: the job, the modalities, the strategy's framing, the skills.

        Args:
            framing: the strategy's framing template (``framing_com``, ...).
            skills: whether the skills are in it; else they come with :meth:`final_turn` (a
                conversation pays its system message in every request, and only the plan needs them).
        """
        text = fill(
            "system",
            modality_list="\n".join(fill(f"modality_list_{self._key(m)}") for m in self.modalities),
            framing=fill(framing, order=", ".join(STAGE_NAMES[m] for m in self.modalities)),
            skills=fill("skills_section", skills=skills_text()) if skills else fill("skills_later"),
        )
        return Message.text("system", text)

    def stage_turn(self, modality: Modality, known: Collection[str]) -> Message:
        """One modality's turn: its description, the example's data and expected analysis, the demo's data.

        Args:
            modality: the stage.
            known: the modalities analysed before, that this analysis refines (empty: on its own).
        """
        instruction = stage_instruction(modality)
        if known:
            instruction = f"{fill('instruction_refine')} {instruction}"
        parts = fill_parts(
            "turn_stage",
            description=self._descriptions((modality,)),
            example_data=self.modality_data(self.example, modality),
            stage=STAGE_NAMES[modality],
            example_analysis=render_stage(modality, self.example_findings, known),
            demo_data=self.modality_data(self.demo, modality),
            instruction=instruction,
        )
        return Message("user", parts)

    def final_turn(self, *, skills: bool = False) -> Message:
        """The last turn of the chain: the example's plan and the request for the demo's plan.

        Args:
            skills: whether to give the skills here (when the system message left them out).
        """
        text = fill(
            "turn_final",
            skills=fill("skills_section", skills=skills_text()) + "\n\n" if skills else "",
            example_plan=self.example_plan_text(),
            instruction=self._plan_instruction(),
        )
        return Message.text("user", text)

    def stage_recap(self, modality: Modality) -> Message:
        """What stands for a stage turn in the requests after it: a note that its data are left out.

        The chain needs each stage's analysis, not its data again: the next stages refine the
        analyses, and a conversation would otherwise pay every modality's data in every request.
        """
        return Message.text("user", fill("turn_stage_recap", stage=STAGE_NAMES[modality]))

    def one_request(self, layout: Layout, answer: Answer) -> Message:
        """The user message of a one-request strategy.

        Args:
            layout: ``separate`` blocks or ``interleaved`` stretches.
            answer: ``direct`` (the plan only), ``chained`` (staged analyses, each refining the
                previous ones, then the plan) or ``independent`` (an analysis of each modality on
                its own, then the plan).
        """
        data = self.separate_data if layout == "separate" else self.interleaved_data
        parts = fill_parts(
            "turn_one",
            descriptions=self._descriptions(self.modalities),
            example_data=data(self.example),
            example_answer=self._example_answer(answer),
            demo_data=data(self.demo),
            instruction=self._answer_instruction(answer),
        )
        return Message("user", parts)

    def separate_final(self, analyses: Mapping[str, str]) -> Message:
        """``sep-sep``'s last request: the separate analyses (example's and demo's), then the plan."""
        text = fill(
            "turn_sep_final",
            example_analyses=render_sections(self._example_stages(chained=False)),
            example_plan=self.example_plan_text(),
            demo_analyses=render_sections({m: analyses[m] for m in self.modalities}),
            instruction=self._plan_instruction(),
        )
        return Message.text("user", text)

    def example_plan_text(self, *, label: bool = True) -> str:
        """The example's plan as its analyses can know it: a force no sensor measured is the default.

        Such a force is written as the prompts teach (``skills.md``): medium
        (:data:`~.builtin.plan.UNMEASURED_FORCE`), firm (:data:`~.builtin.plan.BRACING_FORCE`) for a
        grip that holds while the other hand works, the line ending in :data:`UNMEASURED_NOTE`; the
        example would otherwise teach reading a force off data that hold none.

        Args:
            label: whether to begin with :data:`~.analysis_text.PLAN_LABEL`.
        """
        hands = self.example_findings.hands
        lines = []
        for index, step in enumerate(self.example_plan.steps):
            measured = senses(step, self.example_findings.force_kind) and hands[index].event_index is not None
            if step.force is None or measured:
                lines.append(step.to_text())
                continue
            force = BRACING_FORCE if holds_for_other(hands, index) else UNMEASURED_FORCE
            lines.append(f"{step.model_copy(update={'force': force}).to_text()}  {UNMEASURED_NOTE}")
        return "\n".join([PLAN_LABEL, *lines] if label else lines)

    # --- data ----------------------------------------------------------------------------------

    def modality_data(self, material: Material, modality: Modality) -> tuple[Part, ...]:
        """One modality of a demonstration: its table (with hints) or its frames."""
        if modality == "image":
            width, height = material.frame_size
            return fill_parts(
                "data_image",
                count=str(len(material.frames)),
                width=str(width),
                height=str(height),
                frames=frame_parts(material),
            )
        return (TextPart(self._series_text(material, modality)),)

    def separate_data(self, material: Material) -> tuple[Part, ...]:
        """Every modality of a demonstration in its own block, in chain order."""
        return tuple(part for m in self.modalities for part in self.modality_data(material, m))

    def interleaved_data(self, material: Material) -> tuple[Part, ...]:
        """Every modality of a demonstration interleaved in time: one stretch per frame time."""
        frames = {round(frame.time, 6): frame for frame in material.frames}
        ends = [*material.stretch_starts[1:], material.duration]
        stretches: list[Part] = []
        for start, end in zip(material.stretch_starts, ends, strict=True):
            frame = frames.get(round(start, 6))
            series = []
            if material.force is not None:
                series.append(force_table(material.force, start, end))
            if material.hands is not None:
                series.append(hand_table(material.hands, start, end))
            stretches += fill_parts(
                "data_stretch",
                start=f"{start:.2f}",
                end=f"{end:.2f}",
                frame=() if frame is None else _frame_parts(frame),
                series="\n".join(table for table in series if table),
            )
        hints = [text for text in (material.hints.force, material.hints.hand) if text]
        return fill_parts(
            "data_interleaved",
            duration=f"{material.duration:.1f}",
            stretches=stretches,
            hints="\n\n" + "\n\n".join(hints) if hints else "",
        )

    # --- pieces --------------------------------------------------------------------------------

    def _series_text(self, material: Material, modality: Modality) -> str:
        rate = f"{self.config.signal_rate_hz:g}"
        if modality == "force":
            assert material.force is not None and material.force_kind is not None
            values = {"arm": material.armband or "unknown"} if material.force_kind == "emg" else {}
            return fill(
                f"data_force_{material.force_kind}",
                rate_hz=rate,
                table=force_table(material.force),
                hints=_appended(material.hints.force),
                **values,
            )
        assert material.hands is not None
        width, height = material.frame_size
        return fill(
            "data_hand",
            width=str(width),
            height=str(height),
            view=_MIRRORED_VIEW if material.mirrored else "",
            rate_hz=rate,
            table=hand_table(material.hands),
            hints=_appended(material.hints.hand),
        )

    def _descriptions(self, modalities: Sequence[Modality]) -> str:
        """The descriptions and data formats of ``modalities``, and of the hints when they are given."""
        step = f"{1 / self.config.signal_rate_hz:g}"
        per_row = str(max(1, round(self.config.signal_rate_hz)))
        tiers = {"light_below": f"{LIGHT_BELOW:g}", "firm_from": f"{FIRM_FROM:g}"}
        texts = []
        for modality in modalities:
            if modality == "force":
                if self.demo.force_kind == "audio":
                    extra = {"db_range": f"{DEFAULT_DB_RANGE:g}"}
                else:
                    scale = "calibrated" if self.demo.force_calibrated else "uncalibrated"
                    extra = {"full_force": fill(f"full_force_emg_{scale}")}
                texts.append(
                    fill(f"modality_{self._key(modality)}", step_s=step, per_row=per_row, **tiers, **extra)
                )
            elif modality == "hand":
                texts.append(fill("modality_hand", step_s=step, still_px=f"{STILL_PX:g}"))
            else:
                texts.append(fill("modality_image"))
        if self.config.hints and {"force", "hand"} & set(modalities):
            texts.append(fill("modality_hints", found="; ".join(self._hinted(modalities))))
        return "\n\n".join(texts)

    def _hinted(self, modalities: Sequence[Modality]) -> list[str]:
        """What the hints beside the series of ``modalities`` hold (per-event motion needs force events)."""
        found = []
        if "force" in modalities:
            found.append(fill("hints_force"))
        if "hand" in modalities:
            found.append(fill("hints_grip"))
            if "force" in self.modalities:
                found.append(fill("hints_motion"))
        return found

    def _key(self, modality: Modality) -> str:
        """Template key of a modality: ``force_emg`` / ``force_audio`` for force."""
        return f"force_{self.demo.force_kind}" if modality == "force" else modality

    def _example_stages(self, *, chained: bool) -> dict[str, str]:
        """The example's expected analysis of every stage, chained (each refining the previous) or not."""
        stages: dict[str, str] = {}
        for modality in self.modalities:
            stages[modality] = render_stage(modality, self.example_findings, list(stages) if chained else ())
        return stages

    def _example_answer(self, answer: Answer) -> str:
        if answer == "direct":
            return self.example_plan_text()
        stages = self._example_stages(chained=answer == "chained")
        return render_sections({**stages, "final": self.example_plan_text(label=False)})

    def _plan_instruction(self) -> str:
        return fill("instruction_plan", plan_format=fill("instruction_plan_format"))

    def _answer_instruction(self, answer: Answer) -> str:
        if answer == "direct":
            return self._plan_instruction()
        lines = [
            fill("section_line", heading=STAGE_HEADINGS[modality], instruction=stage_instruction(modality))
            for modality in self.modalities
        ]
        lines.append(fill("section_line", heading=STAGE_HEADINGS["final"], instruction=fill("section_plan")))
        return fill(
            "instruction_sections",
            sections="\n".join(lines),
            how=fill("sections_chained" if answer == "chained" else "sections_independent"),
            plan_format=fill("instruction_plan_format"),
        )


def skills_text() -> str:
    """The skill vocabulary, rendered from :data:`~chain_of_modality.plan.skills.SKILLS`."""
    lines = []
    for skill in SKILLS:
        params = skill.params[1:]  # every skill's first parameter is the arm
        signature = ", ".join(["arm", *(p.name for p in params)])
        meanings = "; ".join(f"{p.name}{'' if p.required else ' (optional)'}: {p.meaning}" for p in params)
        lines.append(f"- {skill.name}({signature}): {skill.meaning}." + (f" {meanings}." if meanings else ""))
    return fill(
        "skills",
        example_step=_EXAMPLE_STEP.to_text(),
        unmeasured=f"{UNMEASURED_FORCE:g}",
        bracing=f"{BRACING_FORCE:g}",
        arm_meaning=SKILLS[0].params[0].meaning,
        light_below=f"{LIGHT_BELOW * 100:g}",
        firm_from=f"{FIRM_FROM * 100:g}",
        twist_directions=" or ".join(f"'{d}'" for d in TWIST_DIRECTIONS),
        motion_directions=", ".join(f"'{d}'" for d in MOTION_DIRECTIONS),
        skill_lines="\n".join(lines),
    )


def stage_instruction(modality: Modality) -> str:
    """The instruction of a stage (the force stage's names the tiers of :mod:`chain_of_modality.tiers`)."""
    tiers = ", ".join(TIERS[:-1]) + " or " + TIERS[-1]
    return fill(f"instruction_{modality}", **({"tiers": tiers} if modality == "force" else {}))


def frame_parts(material: Material) -> tuple[Part, ...]:
    """The frames of a demonstration, each after its :data:`FRAME_LABEL` text."""
    return tuple(part for frame in material.frames for part in _frame_parts(frame))


def _frame_parts(frame: Frame) -> tuple[Part, Part]:
    return (
        TextPart(FRAME_LABEL.format(time=frame.time)),
        ImagePart(frame.jpeg, "image/jpeg", label=f"frame {frame.index}, {frame.time:.2f} s"),
    )


def _appended(hints: str | None) -> str:
    return f"\n\n{hints}" if hints else ""
