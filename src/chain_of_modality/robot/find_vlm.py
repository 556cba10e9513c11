"""``Find`` boxes from a vision-language model, as the paper's robot gets them (``--find-vlm``).

The robot's camera image goes to the model with the object's name; the model answers the box as
four pixel coordinates, or ``none`` when it does not see the object. A reply that is neither is
re-asked (at most twice) with what was wrong. The depth lifting is ``perception``'s, as for the
segmentation's boxes.
"""

from __future__ import annotations

import io
import json
import re

import numpy as np
from PIL import Image

from chain_of_modality.robot.perception import Box
from chain_of_modality.vlm.base import VLMBackend
from chain_of_modality.vlm.messages import ImagePart, Message, TextPart
from chain_of_modality.vlm.reask import complete_parsed

STAGE = "find"
"""Usage of these calls is counted under this stage."""

_SYSTEM = (
    "You locate objects in images from a robot's overhead camera. Answer with the bounding box of the "
    "object as JSON [x_min, y_min, x_max, y_max] in pixels (x to the right, y down, origin at the top-left "
    "corner), or with the word none if the object is not in the image. Nothing else."
)
_NONE = re.compile(r"^\W*(none|not visible|not found|no such object)\W*$", re.IGNORECASE)
_NUMBERS = re.compile(
    r"\[\s*(-?\d+(?:\.\d+)?)\s*,\s*(-?\d+(?:\.\d+)?)\s*,\s*(-?\d+(?:\.\d+)?)\s*,\s*(-?\d+(?:\.\d+)?)\s*\]"
)


class ModelBoxes:
    """A ``BoxSource`` that asks a model for each box.

    Args:
        backend: the model (any backend of ``vlm``; its cache makes a repeated scene free).
    """

    def __init__(self, backend: VLMBackend) -> None:
        self.backend = backend

    def __call__(self, name: str, rgb: np.ndarray) -> Box | None:
        """The box of ``name`` on ``rgb`` (H, W, 3), or None when the model says it is not there."""
        height, width = rgb.shape[:2]
        buffer = io.BytesIO()
        Image.fromarray(rgb).save(buffer, format="PNG")
        question = f"Bounding box of the {name.replace('_', ' ')} in this {width}x{height} image?"
        messages = (
            Message.text("system", _SYSTEM),
            Message("user", (TextPart(question), ImagePart(buffer.getvalue(), "image/png", "robot camera"))),
        )
        box, _ = complete_parsed(
            self.backend,
            messages,
            lambda reply: parse_box(reply, width, height),
            what="the box as [x_min, y_min, x_max, y_max] in pixels, or none",
            stage=STAGE,
        )
        return box


def parse_box(reply: str, width: int, height: int) -> Box | None:
    """Read a model's box reply: ``[x0, y0, x1, y1]`` (also inside prose or JSON) or ``none``.

    Raises:
        ValueError: neither a box nor ``none``, or a box that is empty or off the image.
    """
    text = reply.strip()
    if _NONE.match(text):
        return None
    found = _NUMBERS.search(text)
    values = [float(v) for v in found.groups()] if found else _json_box(text)
    if values is None:
        raise ValueError(f"no box [x_min, y_min, x_max, y_max] in the reply: {text[:80]!r}")
    x0, y0, x1, y1 = (round(v) for v in values)
    if not (x0 < x1 and y0 < y1):
        raise ValueError(f"the box {[x0, y0, x1, y1]} is empty: x_min < x_max and y_min < y_max are needed")
    if x1 < 0 or y1 < 0 or x0 >= width or y0 >= height:
        raise ValueError(f"the box {[x0, y0, x1, y1]} lies outside the {width}x{height} image")
    return max(x0, 0), max(y0, 0), min(x1, width - 1), min(y1, height - 1)


def _json_box(text: str) -> list[float] | None:
    """``{"x_min": ..., "y_min": ..., "x_max": ..., "y_max": ...}`` as four numbers, else None."""
    try:
        document = json.loads(text)
    except ValueError:
        return None
    if not isinstance(document, dict):
        return None
    values = [document.get(key) for key in ("x_min", "y_min", "x_max", "y_max")]
    if not all(isinstance(v, int | float) and not isinstance(v, bool) for v in values):
        return None
    return [float(v) for v in values]
