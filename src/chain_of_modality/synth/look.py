"""How a synthetic demonstration looks: the person and the camera, drawn at random and recorded."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

import numpy as np

from chain_of_modality.errors import VariationError
from chain_of_modality.jsonfile import STRICT, validate_document
from chain_of_modality.sim.demonstrator import SKIN_TONES, Demonstrator, sample_demonstrator
from chain_of_modality.synth.camera import CameraPose, Viewpoint, nominal_camera, sample_camera


@dataclass(frozen=True)
class Look:
    """The visual variation of a demonstration (``synth.json`` records it).

    Attributes:
        person: the demonstrator's appearance and hand size.
        camera: the camera placement.
    """

    # Read by pydantic when it validates a look, and passed on to the person and the camera.
    __pydantic_config__ = STRICT

    person: Demonstrator
    camera: CameraPose

    def to_json(self) -> dict[str, Any]:
        """Plain JSON types."""
        return dataclasses.asdict(self)

    @classmethod
    def from_json(cls, document: Any) -> Look:
        """Rebuild a look from :meth:`to_json` output.

        Raises:
            VariationError: a field is missing, unknown or of the wrong type; the message names it.
        """
        return validate_document(document, cls, VariationError, label="look")


def default_look() -> Look:
    """A fixed, middle-of-the-range look: medium skin tone, navy shirt, chest camera without jitter."""
    return Look(
        person=Demonstrator(
            skin=SKIN_TONES[2], sleeve=(0.15, 0.2, 0.35), hair=(0.08, 0.06, 0.05), hand_scale=1.0
        ),
        camera=nominal_camera("chest"),
    )


def sample_look(rng: np.random.Generator, viewpoint: Viewpoint | None = None) -> Look:
    """A random person and camera placement (``viewpoint`` fixes chest or tripod)."""
    return Look(person=sample_demonstrator(rng), camera=sample_camera(rng, viewpoint))
