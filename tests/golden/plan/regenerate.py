"""Rewrite the expected results of the golden model replies in this folder.

Each ``<name>.reply.md`` is a model reply written the way GPT-4o or Gemini answer a
Chain-of-Modality prompt; ``<name>.expected.json`` holds what ``parse_plan`` must make of it:
``{"plan": <plan.json document>, "repairs": [...]}``, or ``{"error": "<message>"}``.

Run ``.venv/bin/python tests/golden/plan/regenerate.py`` after an intended change of the parser,
then read the diff of the expected files before committing them.
"""

from __future__ import annotations

import json
from pathlib import Path

from chain_of_modality.errors import PlanParseError
from chain_of_modality.plan.parse import parse_plan

HERE = Path(__file__).parent


def expected(reply: str) -> dict:
    """What the parser makes of ``reply``, as stored in ``<name>.expected.json``."""
    try:
        result = parse_plan(reply)
    except PlanParseError as error:
        return {"error": str(error)}
    return {"plan": result.plan.to_json(), "repairs": list(result.repairs)}


def main() -> None:
    for reply in sorted(HERE.glob("*.reply.md")):
        target = reply.with_name(reply.name.removesuffix(".reply.md") + ".expected.json")
        target.write_text(json.dumps(expected(reply.read_text(encoding="utf-8")), indent=2) + "\n")
        print(target.name)


if __name__ == "__main__":
    main()
