"""The README is the user's guide: every CLI argument and option, every field of every file, has its line.

The command reference (``#### `com CMD` `` tables) is compared with the CLI's own parameters, and the
file formats (``#### `FILE` `` tables) with the pydantic models that read the files, both ways: a
new option or field without its line fails, and so does a line left over after one is removed.
"""

from __future__ import annotations

import ast
import importlib
import re
from pathlib import Path

import pytest
import typer
from pydantic import BaseModel

import chain_of_modality
from chain_of_modality.cli.app import app

README = Path(__file__).resolve().parents[1] / "README.md"
PACKAGE = Path(chain_of_modality.__file__).parent

# Each pydantic model of a file the project writes: (file, prefix of its fields in that file's table).
FILE_MODELS = {
    "chain_of_modality.demo.manifest.DemoManifest": ("demo.json", ""),
    "chain_of_modality.demo.manifest.EmgInfo": ("demo.json", "emg."),
    "chain_of_modality.demo.manifest.AudioInfo": ("demo.json", "audio."),
    "chain_of_modality.demo.manifest.CameraIntrinsics": ("demo.json", "camera."),
    "chain_of_modality.hands.tracks._HandsDocument": ("hands.json", ""),
    "chain_of_modality.hands.tracks._Frame": ("hands.json", "frames[]."),
    "chain_of_modality.hands.tracks._Hands": ("hands.json", "frames[].hands."),
    "chain_of_modality.hands.tracks._Hand": ("hands.json", "frames[].hands.HAND."),
    "chain_of_modality.plan.schema._PlanDocument": ("plan.json", ""),
    "chain_of_modality.plan.schema.Step": ("plan.json", "steps[]."),
    "chain_of_modality.synth.generate.SynthRecord": ("synth.json", ""),
    "chain_of_modality.bench.store._RunOptions": ("run.json", ""),
    "chain_of_modality.bench.store._ResultLine": ("results.jsonl", ""),
}
# Models that are no file of their own, and why.
NOT_FILES = {
    "chain_of_modality.demo.manifest._Strict": "the base of the manifest's models, no fields",
    "chain_of_modality.plan.schema.TaskPlan": "the plan in memory; plan.json is _PlanDocument",
}


def _sections(text: str) -> dict[str, list[str]]:
    """``#### `NAME` `` heading -> the first cells of its table's rows (header and rule left out)."""
    sections: dict[str, list[str]] = {}
    current: list[str] | None = None
    for line in text.splitlines():
        heading = re.match(r"#### `([^`]+)`", line)
        if heading:
            current = sections.setdefault(heading.group(1), [])
        elif line.startswith("#"):
            current = None
        elif current is not None and line.startswith("| `"):
            current.append(line.split("|")[1].strip().strip("`"))
    return sections


def _commands(command, path: str = "com"):
    """(``com bench robot``, its click command) for the app and every command and group under it."""
    yield path, command
    for name, sub in getattr(command, "commands", {}).items():
        yield from _commands(sub, f"{path} {name}")


def _documented_parameters(cells: list[str]) -> set[str]:
    """The arguments (``DEMO``) and option names (``-o``, ``--out``) that a table's rows name."""
    names: set[str] = set()
    for cell in cells:
        options = re.findall(r"(?<![\w-])--?[a-z][\w-]*", cell)
        names.update(options or cell.split()[:1])
    return names


def _cli_parameters(command) -> set[str]:
    names: set[str] = set()
    for param in command.params:
        if param.param_type_name == "argument":
            names.add(param.name.upper())
        else:
            names.update(param.opts)
    return names


def test_every_argument_and_option_of_every_command_has_its_line():
    sections = _sections(README.read_text(encoding="utf-8"))
    checked = 0
    for path, command in _commands(typer.main.get_command(app)):
        if not command.params:
            continue  # a group without options of its own (com bench)
        assert path in sections, f"README: no '#### `{path}`' table in the command reference"
        documented, actual = _documented_parameters(sections[path]), _cli_parameters(command)
        assert actual - documented == set(), f"{path}: not in the README"
        assert documented - actual == set(), f"{path}: in the README, not in the CLI"
        checked += len(actual)
    assert checked > 100


def _file_models() -> dict[str, type[BaseModel]]:
    """Every pydantic model defined in the package, by dotted name (found without importing everything)."""
    found: dict[str, type[BaseModel]] = {}
    for source in PACKAGE.rglob("*.py"):
        text = source.read_text(encoding="utf-8")
        if "BaseModel" not in text:
            continue
        module_name = ".".join(source.relative_to(PACKAGE.parent).with_suffix("").parts)
        classes = [node.name for node in ast.parse(text).body if isinstance(node, ast.ClassDef)]
        module = importlib.import_module(module_name)
        for name in classes:
            value = getattr(module, name)
            if isinstance(value, type) and issubclass(value, BaseModel):
                found[f"{module_name}.{name}"] = value
    return found


def test_every_pydantic_model_is_a_file_of_the_readme_or_says_why_not():
    models = set(_file_models())
    unknown = models - set(FILE_MODELS) - set(NOT_FILES)
    assert not unknown, (
        f"new models: add each to FILE_MODELS (and its fields to the README) or NOT_FILES: {unknown}"
    )
    assert set(FILE_MODELS) | set(NOT_FILES) <= models, "a model listed here no longer exists"


@pytest.mark.parametrize("file", sorted({file for file, _ in FILE_MODELS.values()}))
def test_every_field_of_every_file_has_its_line(file):
    models = _file_models()
    sections = _sections(README.read_text(encoding="utf-8"))
    assert file in sections, f"README: no '#### `{file}`' table in the file formats"
    expected = {
        prefix + (field.alias or name)
        for dotted, (in_file, prefix) in FILE_MODELS.items()
        if in_file == file
        for name, field in models[dotted].model_fields.items()
    }
    documented = {cell.split()[0] for cell in sections[file]}
    assert expected - documented == set(), f"{file}: fields not in the README"
    assert documented - expected == set(), f"{file}: README lines for no field"
