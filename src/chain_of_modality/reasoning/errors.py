"""Errors of the reasoning stage: a bad analysis setting, a modality the demo does not have."""

from __future__ import annotations

from chain_of_modality.errors import ChainOfModalityError


class ReasoningConfigError(ChainOfModalityError):
    """An analysis setting is invalid (unknown strategy or modality, bad frame count, ...).

    The message names the bad value and the valid choices, suggesting the closest one.
    """


class MissingModalityError(ChainOfModalityError):
    """The analysis asks for a modality the demo does not have; the message says how to get it."""
