"""Offscreen OpenGL rendering: one place that creates MuJoCo renderers and explains a missing context."""

from __future__ import annotations

import mujoco

from chain_of_modality.errors import ChainOfModalityError


def offscreen_renderer(model: mujoco.MjModel, width: int, height: int) -> mujoco.Renderer:
    """An offscreen renderer, or an error that says how to get one on a machine without a screen."""
    try:
        return mujoco.Renderer(model, height, width)
    except mujoco.FatalError as error:
        raise ChainOfModalityError(
            f"MuJoCo cannot create an OpenGL context ({str(error).split(',')[0]}); without a screen set "
            "MUJOCO_GL=egl (Mesa EGL) or MUJOCO_GL=osmesa (apt-get install libosmesa6)"
        ) from None
