"""A video of a robot trial: frames rendered from a scene camera while the skills run."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from chain_of_modality.robot.sim import Simulation
from chain_of_modality.sim.gl import offscreen_renderer

CAMERA = "angle"
"""gym-aloha's camera that looks at the table from the front, above the person's place."""


class TrialVideo:
    """Renders a frame every ``1 / fps`` seconds of simulation time (a control observer).

    Args:
        sim: the simulation to film; the recorder registers itself on it.
        fps: frame rate [Hz].
        size: (width, height) [px], even.
        camera: a camera of the scene.
    """

    def __init__(
        self, sim: Simulation, fps: float = 10.0, size: tuple[int, int] = (480, 360), camera: str = CAMERA
    ):
        self.sim = sim
        self.fps = fps
        self.camera = camera
        self.frames: list[np.ndarray] = []
        self._renderer = offscreen_renderer(sim.model, *size)
        self._next = 0.0
        sim.control_observers.append(self._observe)

    def _observe(self, sim: Simulation) -> None:
        if sim.time + 1e-9 >= self._next:
            self._renderer.update_scene(sim.data, camera=self.camera)
            self.frames.append(self._renderer.render().copy())
            self._next += 1.0 / self.fps

    def save(self, path: str | Path) -> int:
        """Write the frames as H.264 video; returns the number of frames (0 writes nothing)."""
        from chain_of_modality.media.video import write_video

        self.close()
        return write_video(path, self.frames, self.fps) if self.frames else 0

    def close(self) -> None:
        """Stop filming and free the OpenGL context."""
        if self._observe in self.sim.control_observers:
            self.sim.control_observers.remove(self._observe)
        self._renderer.close()
