"""Rendering a performance: RGB frames, per-frame object labels and the true fingertip pixels.

The scene is the task's (table, objects, distractors) plus the demonstrator and the camera. Each
frame is posed kinematically (:mod:`chain_of_modality.synth.animate`) and rendered twice with
``mujoco.Renderer``, once in colour and once in segmentation mode; the segmentation's geom ids
become labels by object name (a geom belongs to its nearest named ancestor body). Rendering runs on
the CPU (Mesa llvmpipe under ``MUJOCO_GL=egl``), so the settings favour speed: blob shadows
instead of shadow maps (:mod:`chain_of_modality.synth.shadows`), no multisampling, coarsely
tessellated primitive shapes only.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass
from typing import TYPE_CHECKING

import mujoco
import numpy as np

from chain_of_modality.hands.tracks import HandTracks
from chain_of_modality.plan.skills import ARMS
from chain_of_modality.sim.demonstrator import add_demonstrator
from chain_of_modality.sim.gl import offscreen_renderer
from chain_of_modality.sim.performance import Performance
from chain_of_modality.sim.scene import table_spec
from chain_of_modality.synth.animate import Animation
from chain_of_modality.synth.camera import CAMERA_NAME, Intrinsics, add_camera, camera_intrinsics, project
from chain_of_modality.synth.look import Look, default_look
from chain_of_modality.synth.shadows import SHADOW_GROUP, BlobShadows, add_blob_shadows
from chain_of_modality.synth.tracks import simulate_tracker, true_tracks
from chain_of_modality.tasks.base import VariationError

if TYPE_CHECKING:
    from chain_of_modality.tasks.base import Task, Variation

BACKGROUND = "background"
"""Label 0: floor, wall and anything not named."""

PEOPLE_LABELS = ("left_hand", "right_hand", "left_arm", "right_arm", "person")
"""Labels of the demonstrator's parts."""

TIP_SITES = ("thumb_tip", "middle_tip")
"""Fingertip sites of each hand, in the order of ``hands.json``."""

_SLICES, _STACKS = 14, 7  # tessellation of round primitives: smooth enough at 640 x 480, half the triangles
_ZNEAR = 0.005  # near clipping plane as a fraction of the model extent
_LIMB_LABELS = {f"{side}_{part}": f"{side}_arm" for side in ARMS for part in ("forearm", "upper_arm")}


@dataclass(frozen=True, eq=False)
class RenderedFrame:
    """One rendered frame.

    Attributes:
        index: frame number.
        time: [s].
        rgb: (height, width, 3) uint8.
        labels: (height, width) uint8 indices into the rendering's ``names``.
    """

    index: int
    time: float
    rgb: np.ndarray
    labels: np.ndarray


def demo_scene(task: Task, variation: Variation, look: Look, armband: str | None) -> mujoco.MjSpec:
    """The spec of a human demonstration: table, task objects, demonstrator, camera, blob shadows.

    Args:
        task: the task.
        variation: its scene variation.
        look: person and camera.
        armband: the arm wearing the EMG armband, drawn on the forearm; None for none.
    """
    spec = table_spec()
    task.add_objects(spec, variation)
    add_demonstrator(spec, look.person, armband)
    add_camera(spec, look.camera)
    add_blob_shadows(spec)
    for light in spec.lights:
        light.castshadow = False
    spec.visual.quality.offsamples = 0
    spec.visual.quality.numslices = _SLICES
    spec.visual.quality.numstacks = _STACKS
    spec.visual.map.znear = _ZNEAR
    for site in spec.sites:
        site.group = 5  # not drawn: sites are reference points, not geometry
    return spec


class DemoRendering:
    """A performance ready to render, frame by frame.

    Use as a context manager (it holds an OpenGL context), iterate :meth:`frames` once, then read
    :meth:`fingertips`, :meth:`hand_tracks` or :meth:`true_tracks`; the frames are not kept.

    Args:
        task: the task.
        variation: its variation.
        performance: what the person does.
        look: person and camera.
        fps: frame rate [Hz].
        size: (width, height) [px], at most 640 x 480 unless the model's offscreen buffer is larger.

    Attributes:
        model: the compiled scene.
        names: label names; label k of the label images is ``names[k]``, 0 the background.
        intrinsics: the camera's pinhole intrinsics for this image size.
        times: (n_frames,) frame times [s], frame k at k / fps.
        animation: the scene's state at every frame.

    Raises:
        VariationError: ``fps`` or ``size`` is not positive.
    """

    def __init__(
        self,
        task: Task,
        variation: Variation,
        performance: Performance,
        look: Look,
        fps: float = 30.0,
        size: tuple[int, int] = (640, 480),
    ) -> None:
        width, height = size
        if not fps > 0 or width <= 0 or height <= 0:
            raise VariationError(f"rendering needs fps > 0 and a positive size, got fps={fps}, size={size}")
        spec = demo_scene(task, variation, look, performance.armband)
        spec.visual.global_.offwidth = max(width, 640)
        spec.visual.global_.offheight = max(height, 480)
        self.model = spec.compile()
        self.data = mujoco.MjData(self.model)
        self.fps = float(fps)
        self.width, self.height = width, height
        self.look = look
        self.intrinsics: Intrinsics = camera_intrinsics(look.camera.fovy, width, height)
        self.times = frame_times(performance.duration, fps)
        n_frames = len(self.times)
        self.animation = Animation(self.model, performance, look.person, self.times)
        self._shadows = BlobShadows(self.model, self.animation, look.person.hand_scale)
        self.names, self._geom_labels = _label_table(self.model, task, variation)
        self._hand_labels = {
            side: {self.names.index(f"{side}_hand"), self.names.index(f"{side}_arm")} for side in ARMS
        }
        self._tip_sites = [[self.model.site(f"{side}_{tip}").id for tip in TIP_SITES] for side in ARMS]
        self._knuckle_sites = [self.model.site(f"{side}_middle_knuckle").id for side in ARMS]
        self._tips_world = np.full((n_frames, 2, 2, 3), np.nan)
        self._knuckles_world = np.full((n_frames, 2, 3), np.nan)
        self._occluded = np.zeros((n_frames, 2, 2), dtype=bool)
        self._rendered = 0
        self._renderer: mujoco.Renderer | None = None

    @property
    def n_frames(self) -> int:
        """Number of frames."""
        return len(self.times)

    @property
    def label_ids(self) -> dict[str, int]:
        """Object name -> label value in the label images, background (0) left out (``masks/`` ids)."""
        return {name: index for index, name in enumerate(self.names) if index}

    def __enter__(self) -> DemoRendering:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        """Free the OpenGL context."""
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    def frames(self) -> Iterator[RenderedFrame]:
        """Render every frame in order (colour and labels), recording the fingertips on the way."""
        if self._renderer is None:
            self._renderer = offscreen_renderer(self.model, self.width, self.height)
        renderer = self._renderer
        colour_option, label_option = mujoco.MjvOption(), mujoco.MjvOption()
        colour_option.geomgroup[SHADOW_GROUP] = 1  # groups 3-5 are hidden by default
        label_option.geomgroup[SHADOW_GROUP] = 0
        raw = np.empty((self.height, self.width, 3), dtype=np.uint8)
        flags = (mujoco.mjtRndFlag.mjRND_SEGMENT, mujoco.mjtRndFlag.mjRND_IDCOLOR)
        for k in range(self.n_frames):
            self.animation.apply(self.data, k)
            self._shadows.apply(self.model, self.data, k)
            renderer.update_scene(self.data, camera=CAMERA_NAME, scene_option=colour_option)
            rgb = renderer.render()
            # Segmentation: every geom drawn flat in the colour of its scene index + 1.
            renderer.update_scene(self.data, camera=CAMERA_NAME, scene_option=label_option)
            for flag in flags:
                renderer.scene.flags[flag] = True
            renderer.render(out=raw)
            for flag in flags:
                renderer.scene.flags[flag] = False
            labels = self._decode_labels(raw, renderer.scene)
            self._record_tips(k, labels)
            self._rendered = k + 1
            yield RenderedFrame(index=k, time=float(self.times[k]), rgb=rgb, labels=labels)

    def _decode_labels(self, raw: np.ndarray, scene: mujoco.MjvScene) -> np.ndarray:
        """(height, width) uint8 labels of an ID-colour image: colour -> scene geom -> model geom -> label."""
        by_segment = np.zeros(scene.ngeom + 1, dtype=np.uint8)
        for i in range(scene.ngeom):
            geom = scene.geoms[i]
            if geom.objtype == mujoco.mjtObj.mjOBJ_GEOM and geom.segid >= 0:
                by_segment[geom.segid + 1] = self._geom_labels[geom.objid + 1]
        if scene.ngeom < 255:  # ids fit the red channel
            return by_segment[raw[..., 0]]
        code = raw[..., 0].astype(np.int32) | (raw[..., 1].astype(np.int32) << 8)
        return by_segment[np.minimum(code, scene.ngeom)]

    def fingertips(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The true fingertips in the image, after :meth:`frames` has run through.

        Returns:
            (pixels (n, 2 hands, 2 tips, 2) [px], occluded (n, 2, 2) bool: another object in
            front of the tip, hand_size (n, 2) [px]: wrist to middle knuckle), hands and tips
            in the order of ``hands.json``.

        Raises:
            RuntimeError: not every frame has been rendered yet.
        """
        if self._rendered < self.n_frames:
            raise RuntimeError(f"render all {self.n_frames} frames before reading the fingertips")
        pixels, _ = project(self._tips_world, self.look.camera, self.intrinsics)
        wrists = np.stack([self.animation.hands[side].wrist for side in ARMS], axis=1)
        wrist_px, _ = project(wrists, self.look.camera, self.intrinsics)
        knuckle_px, _ = project(self._knuckles_world, self.look.camera, self.intrinsics)
        hand_size = np.linalg.norm(knuckle_px - wrist_px, axis=-1)
        return pixels, self._occluded.copy(), hand_size

    def hand_tracks(self, noise: str, rng: np.random.Generator) -> HandTracks:
        """Tracker-like fingertip tracks of the rendered frames (see :func:`simulate_tracker`)."""
        pixels, occluded, hand_size = self.fingertips()
        return simulate_tracker(pixels, occluded, hand_size, self.fps, (self.width, self.height), noise, rng)

    def true_tracks(self) -> HandTracks:
        """The renderer's true fingertips as tracks (see :func:`true_tracks`): what a tracker should find."""
        pixels, occluded, hand_size = self.fingertips()
        return true_tracks(pixels, occluded, hand_size, self.fps, (self.width, self.height))

    def _record_tips(self, frame: int, labels: np.ndarray) -> None:
        for h in range(len(ARMS)):
            self._knuckles_world[frame, h] = self.data.site_xpos[self._knuckle_sites[h]]
            for t, site in enumerate(self._tip_sites[h]):
                self._tips_world[frame, h, t] = self.data.site_xpos[site]
        pixels, depth = project(self._tips_world[frame], self.look.camera, self.intrinsics)
        for h, side in enumerate(ARMS):
            for t in range(len(TIP_SITES)):
                x, y = pixels[h, t]
                inside = depth[h, t] > 0 and 0 <= x < self.width and 0 <= y < self.height
                if inside:
                    self._occluded[frame, h, t] = labels[int(y), int(x)] not in self._hand_labels[side]


def frame_times(duration: float, fps: float) -> np.ndarray:
    """(n,) times [s] of the frames of a performance lasting ``duration`` [s]: frame k at k / fps."""
    return np.arange(int(np.floor(duration * fps)) + 1) / fps


def render_performance(
    task: Task,
    variation: Variation,
    performance: Performance,
    fps: float = 30.0,
    size: tuple[int, int] = (640, 480),
    *,
    look: Look | None = None,
) -> DemoRendering:
    """Prepare the rendering of a performance (see :class:`DemoRendering`).

    Args:
        task: the task.
        variation: its variation.
        performance: what the person does.
        fps: frame rate [Hz].
        size: (width, height) [px].
        look: person and camera; None is :func:`default_look` (draw one with
            :func:`sample_look` for a varied data set, and record it).
    """
    return DemoRendering(task, variation, performance, look or default_look(), fps, size)


def _label_table(
    model: mujoco.MjModel, task: Task, variation: Variation
) -> tuple[tuple[str, ...], np.ndarray]:
    """Label names and the (ngeom + 1,) uint8 map from segmentation id + 1 to label index."""
    distractors = tuple(d.kind for d in getattr(variation, "distractors", ()))
    names = (BACKGROUND, "table", *task.objects, *distractors, *PEOPLE_LABELS)
    index = {name: i for i, name in enumerate(names)}
    table = np.zeros(model.ngeom + 1, dtype=np.uint8)
    for geom in range(model.ngeom):
        body = int(model.geom_bodyid[geom])
        while body > 0:
            name = model.body(body).name
            label = _LIMB_LABELS.get(name, name)
            if label in index:
                table[geom + 1] = index[label]
                break
            body = int(model.body_parentid[body])
    return names, table
