"""The skill API as Python stubs, generated from :class:`~chain_of_modality.robot.api.SkillAPI` itself.

A model that writes robot programs is shown the skills as a Python module: the types the
signatures name, then one ``def`` per skill with its real signature and docstring. Everything
comes from the code (``inspect.signature``, the docstrings, the type alias's source), so the
prompt cannot drift from the API the sandbox runs.
"""

from __future__ import annotations

import ast
import builtins
import inspect
from functools import cache

from chain_of_modality.robot import api
from chain_of_modality.robot.api import SKILL_NAMES, SkillAPI

_INDENT = "    "
_DOC_SECTION_END = "Attributes:"  # what follows documents attributes, which programs cannot reach


@cache
def skill_api_text() -> str:
    """The skills of :data:`~chain_of_modality.robot.api.SKILL_NAMES` as Python stubs, types first."""
    functions = [getattr(SkillAPI, name) for name in SKILL_NAMES]
    types = _annotation_names(functions)
    return "\n\n\n".join([*(_type_stub(name) for name in types), *(_function_stub(f) for f in functions)])


def _function_stub(function: object) -> str:
    """``def Name(params) -> result:`` and the docstring, ``self`` left out."""
    signature = inspect.signature(function)  # annotations stay the source's strings
    params = []
    for param in list(signature.parameters.values())[1:]:
        text = param.name if param.annotation is param.empty else f"{param.name}: {param.annotation}"
        if param.default is not param.empty:
            text += f" = {param.default!r}" if param.annotation is not param.empty else f"={param.default!r}"
        params.append(text)
    result = "" if signature.return_annotation is signature.empty else f" -> {signature.return_annotation}"
    header = f"def {function.__name__}({', '.join(params)}){result}:"  # type: ignore[attr-defined]
    return f"{header}\n{_docstring(inspect.getdoc(function) or '', _INDENT)}"


def _type_stub(name: str) -> str:
    """A type the signatures name: an alias as ``Name = <its source>``, a class as its ``class`` line."""
    value = getattr(api, name)
    if inspect.isclass(value):
        bases = ", ".join(base.__name__ for base in value.__bases__ if base is not object)
        doc = (inspect.getdoc(value) or "").split(_DOC_SECTION_END)[0].rstrip()
        return f"class {name}({bases}):\n{_docstring(doc, _INDENT)}"
    source, doc = _alias_source(name)
    return f"{name} = {source}\n{_docstring(doc, '')}"


def _alias_source(name: str) -> tuple[str, str]:
    """The right-hand side of ``name = ...`` in the API module, and the docstring under it."""
    module_source = inspect.getsource(api)
    body = ast.parse(module_source).body
    for statement, following in zip(body, [*body[1:], None], strict=True):
        if isinstance(statement, ast.Assign) and any(
            isinstance(target, ast.Name) and target.id == name for target in statement.targets
        ):
            doc = ""
            if isinstance(following, ast.Expr) and isinstance(following.value, ast.Constant):
                doc = inspect.cleandoc(str(following.value.value))
            return ast.get_source_segment(module_source, statement.value) or "", doc
    raise LookupError(f"{name} is used in a skill signature but not assigned in {api.__name__}")


def _annotation_names(functions: list[object]) -> list[str]:
    """Names in the skills' annotations that are neither builtins nor ``None``, in order of first use."""
    names: dict[str, None] = {}
    for function in functions:
        signature = inspect.signature(function)
        annotations = [p.annotation for p in signature.parameters.values()] + [signature.return_annotation]
        for annotation in annotations:
            if not isinstance(annotation, str):
                continue
            for node in ast.walk(ast.parse(annotation, mode="eval")):
                if isinstance(node, ast.Name) and not hasattr(builtins, node.id):
                    names[node.id] = None
    return list(names)


def _docstring(text: str, indent: str) -> str:
    """``text`` as a triple-quoted docstring indented by ``indent``."""
    lines = text.splitlines() or [""]
    if len(lines) == 1:
        return f'{indent}"""{lines[0]}"""'
    body = "\n".join(f"{indent}{line}" if line else "" for line in lines[1:])
    return f'{indent}"""{lines[0]}\n{body}\n{indent}"""'
