"""Refusals: a reply that opens like "I'm sorry, I can't ..." instead of giving a plan."""

from __future__ import annotations

import re

_REFUSAL = re.compile(
    r"\b(?:I'?m sorry|I am sorry|I apologi[sz]e"
    r"|I (?:can(?:'|no)?t|cannot|won'?t) (?:help|assist|comply|provide|do that|analy[sz]e|process|fulfil)"
    r"|I'?m (?:not able|unable) to|I am (?:not able|unable) to"
    r"|as an AI)",
    re.I,
)


def looks_like_refusal(text: str) -> bool:
    """Whether a reply opens like a refusal ("I'm sorry, I can't ..."), for replies that held no plan."""
    return bool(_REFUSAL.search(text[:400]))
