"""Prompt templates: every file is used, every blank filled, parts land where the template puts them."""

from __future__ import annotations

import json
import re
import shutil
from pathlib import Path

import pytest

from chain_of_modality.demo import load_demo
from chain_of_modality.plan.skills import SKILLS
from chain_of_modality.reasoning import STRATEGIES, AnalysisConfig, preview
from chain_of_modality.reasoning.prompt import skills_text
from chain_of_modality.reasoning.templates import fill, fill_parts, template, template_names
from chain_of_modality.tasks import TASKS
from chain_of_modality.vlm.messages import ImagePart, TextPart

DEMO = Path(__file__).parent / "golden" / "prompts" / "demo"
JPEG = b"\xff\xd8\xff\xe0fake"


def test_blanks_and_values_must_match():
    with pytest.raises(ValueError, match=r"'instruction_plan': blanks without a value \['plan_format'\]"):
        fill("instruction_plan")
    with pytest.raises(ValueError, match=r"values without a blank \['extra'\]"):
        fill("instruction_refine", extra="x")


def test_parts_sit_where_the_template_puts_them_and_text_runs_are_joined():
    image = ImagePart(JPEG, "image/jpeg")
    parts = fill_parts(
        "data_image", count="1", width="4", height="3", frames=(TextPart("frame at t=0.00 s"), image)
    )
    assert parts == (TextPart("1 frames of the video (4x3 pixels):\n\nframe at t=0.00 s"), image)


def prompt_texts(folder: Path, configs) -> str:
    """Every text part of every request the ``configs`` build for the demo in ``folder``."""
    with load_demo(folder) as demo:
        return "\n".join(
            part.text
            for config in configs
            for request in preview(demo, config).requests
            for message in request.messages
            for part in message.parts
            if isinstance(part, TextPart)
        )


def test_every_template_is_used_by_some_prompt():
    configs = [AnalysisConfig(strategy=s, hints=True) for s in STRATEGIES] + [AnalysisConfig(chain="single")]
    texts = prompt_texts(DEMO, configs)
    unused = []
    for name in template_names():
        # The template's fixed text up to its first blank must appear in some prompt.
        head = re.split(r"\$\{\w+\}", template(name).template)[0].strip().splitlines()
        if head and head[0] not in texts:
            unused.append(name)
    # The sound templates are used by sound demos (tests/test_reasoning_contracts.py covers one), the
    # uncalibrated EMG's by a demo without calibration (the test below).
    sound = {"modality_force_audio", "modality_list_force_audio", "data_force_audio"}
    assert set(unused) <= sound | {"full_force_emg_uncalibrated"}, unused


def test_the_prompt_says_whether_the_emg_force_is_calibrated(tmp_path):
    uncalibrated = tmp_path / "demo"
    shutil.copytree(DEMO, uncalibrated)
    manifest = json.loads((uncalibrated / "demo.json").read_text())
    del manifest["emg"]["scale"]
    (uncalibrated / "demo.json").write_text(json.dumps(manifest))
    configs = [AnalysisConfig(chain="single")]
    assert fill("full_force_emg_calibrated") in prompt_texts(DEMO, configs)
    texts = prompt_texts(uncalibrated, configs)
    assert fill("full_force_emg_uncalibrated") in texts
    assert fill("full_force_emg_calibrated") not in texts


def test_the_skill_vocabulary_is_generated_from_the_skills():
    text = skills_text()
    for skill in SKILLS:
        line = next(line for line in text.splitlines() if line.startswith(f"- {skill.name}("))
        assert line.startswith(f"- {skill.name}({', '.join(p.name for p in skill.params)}): {skill.meaning}.")
        assert all(param.meaning in line for param in skill.params[1:])


def test_no_prompt_names_a_test_task_or_its_objects():
    names = {
        name for task_name, task in TASKS.items() if task_name != "example_apple_can" for name in task.objects
    }
    names |= {
        alias
        for task_name, task in TASKS.items()
        if task_name != "example_apple_can"
        for alias in task.aliases
    }
    names |= {task_name for task_name in TASKS if task_name != "example_apple_can"}
    words = {word for name in names for word in (name, name.replace("_", " "))}
    for name in template_names():
        text = template(name).template.lower()
        found = [word for word in words if re.search(rf"\b{re.escape(word)}\b", text)]
        assert not found, f"prompts/{name}.md names {found}"
