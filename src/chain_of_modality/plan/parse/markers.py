"""Numbered prose and bullets: list markers (``1.``, ``-``, ``Step 3:``), labels and spans before a step."""

from __future__ import annotations

import re

from chain_of_modality.plan.parse.calls import CALL_HEAD
from chain_of_modality.plan.parse.spans import LEADING_SPANS

_LIST_MARKER = re.compile(r"(?:([-*+•])\s+|(\d+)[.)]\s+|\((\d+)\)\s+|(step)\s*(\d+)\s*[:.)\-–]\s*)", re.I)
_CONNECTIVE = re.compile(r"(?:then|next|finally|first|afterwards|after that|and)\s*[,:]?\s+", re.I)
_LABEL_PREFIX = re.compile(r"[A-Za-z][\w ()'/-]{0,40}?:\s+")


def strip_prefixes(text: str) -> tuple[str, str, str | None, int | None, tuple[float, float] | None]:
    """Strip list markers, a leading time span, a label and connectives before a call.

    Returns:
        The rest, the label (``Final plan``), the list marker kind (``bullet``, ``number`` or
        ``step``) and its number, the time span [s].
    """
    label, marker, number, span = "", None, None, None
    while True:
        before = text
        match = _LIST_MARKER.match(text)
        if match:
            marker = "bullet" if match.group(1) else "step" if match.group(4) else "number"
            digits = match.group(2) or match.group(3) or match.group(5)
            number = int(digits) if digits else None
            text = text[match.end() :]
        for pattern in LEADING_SPANS:
            match = pattern.match(text)
            if match:
                span, text = (float(match.group(1)), float(match.group(2))), text[match.end() :]
        match = _CONNECTIVE.match(text)
        if match:
            text = text[match.end() :]
        match = _LABEL_PREFIX.match(text)
        if match and CALL_HEAD.match(text[match.end() :]) and not CALL_HEAD.match(text):
            label, text = match.group(0).rstrip(": "), text[match.end() :]
        if text == before:
            return text, label, marker, number, span
