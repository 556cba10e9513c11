"""The demonstration camera: where it stands (chest mount or tripod), its jitter, and its pinhole model.

MuJoCo cameras look along their local -z with +y up; a camera of vertical field of view
``fovy`` on a W x H image is the pinhole fx = fy = (H / 2) / tan(fovy / 2), cx = W / 2, cy = H / 2,
in continuous pixel coordinates with (0, 0) at the top-left corner of the top-left pixel, x right
and y down (the convention of ``hands.json``).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Literal

import mujoco
import numpy as np

Viewpoint = Literal["chest", "tripod"]
VIEWPOINTS: tuple[Viewpoint, ...] = ("chest", "tripod")
"""Camera placements: a chest-mounted camera (looking down past the hands) or a tripod beside the person."""

CAMERA_NAME = "demo_camera"
"""Name of the camera that :func:`add_camera` adds to the scene."""

# viewpoint -> (position, target, fovy [deg], position jitter [m], target jitter [m], fovy jitter [deg])
_PLACEMENTS = {
    "chest": ((0.0, 0.17, 0.35), (0.0, 0.46, 0.06), 68.0, 0.02, 0.03, 3.0),
    "tripod": ((0.72, -0.05, 0.78), (0.0, 0.5, 0.04), 44.0, 0.05, 0.04, 3.0),
}
_FRAME_MARGIN = 0.15  # share of the half field of view left around the hands (bigger than their anchors)
_MAX_FOVY = 80.0  # [deg] the widest a framed camera opens (a wide-angle action camera's)
_STEP_UP = 0.02  # [m] how far a framed camera rises at a time
_MAX_STEPS_UP = 10  # a chest camera stays below the chin (the chest and head are behind it)
_MIN_DEPTH = 0.05  # [m] points closer to the camera plane than this are not framed


@dataclass(frozen=True)
class CameraPose:
    """A camera placement.

    Attributes:
        viewpoint: which placement it was drawn around.
        position: (x, y, z) [m].
        target: (x, y, z) the optical axis passes through [m].
        fovy: vertical field of view [deg].
    """

    viewpoint: Viewpoint
    position: tuple[float, float, float]
    target: tuple[float, float, float]
    fovy: float

    def rotation(self) -> np.ndarray:
        """(3, 3) camera-to-world rotation; columns are the camera's x (right), y (up), z (backwards)."""
        forward = np.subtract(self.target, self.position)
        forward /= np.linalg.norm(forward)
        right = np.cross(forward, [0.0, 0.0, 1.0])
        right /= np.linalg.norm(right)
        up = np.cross(right, forward)
        return np.column_stack([right, up, -forward])


@dataclass(frozen=True)
class Intrinsics:
    """Pinhole intrinsics [px].

    Attributes:
        fx: focal length along x [px].
        fy: focal length along y [px].
        cx: principal point x [px].
        cy: principal point y [px].
        width: image width [px].
        height: image height [px].
    """

    fx: float
    fy: float
    cx: float
    cy: float
    width: int
    height: int

    def matrix(self) -> np.ndarray:
        """(3, 3) camera matrix K."""
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])


def camera_intrinsics(fovy: float, width: int, height: int) -> Intrinsics:
    """Pinhole intrinsics of a MuJoCo camera.

    Args:
        fovy: vertical field of view [deg].
        width: image width [px].
        height: image height [px].
    """
    f = (height / 2) / math.tan(math.radians(fovy) / 2)
    return Intrinsics(fx=f, fy=f, cx=width / 2, cy=height / 2, width=width, height=height)


def sample_camera(rng: np.random.Generator, viewpoint: Viewpoint | None = None) -> CameraPose:
    """A camera placement with jitter around the chest or tripod position.

    Args:
        rng: random source.
        viewpoint: ``"chest"`` or ``"tripod"``; None draws the chest three times in four.
            A tripod stands at the person's right or left.
    """
    if viewpoint is None:
        viewpoint = "chest" if rng.random() < 0.75 else "tripod"
    position, target, fovy, pos_jitter, target_jitter, fovy_jitter = _PLACEMENTS[viewpoint]
    side = 1.0 if viewpoint == "chest" or rng.random() < 0.5 else -1.0
    position = np.array(position) * [side, 1, 1] + rng.normal(0, pos_jitter, 3)
    target = np.array(target) + rng.normal(0, target_jitter, 3)
    return CameraPose(
        viewpoint=viewpoint,
        position=tuple(round(float(v), 4) for v in position),
        target=tuple(round(float(v), 4) for v in target),
        fovy=round(float(fovy + rng.normal(0, fovy_jitter)), 3),
    )


def nominal_camera(viewpoint: Viewpoint) -> CameraPose:
    """The camera placement of a viewpoint without jitter (a tripod on the person's right)."""
    position, target, fovy, *_ = _PLACEMENTS[viewpoint]
    return CameraPose(viewpoint=viewpoint, position=position, target=target, fovy=fovy)


def framed_camera(
    pose: CameraPose, points: np.ndarray, aspect: float, margin: float = _FRAME_MARGIN
) -> CameraPose:
    """The camera turned, widened and stepped back, if need be, so that every point is in the image.

    A person framing a recording keeps their hands in the picture. A camera that would cut a
    hand off turns towards the middle of the points and opens its field of view, up to
    ``_MAX_FOVY``; if that is not enough it also rises (a chest camera worn higher, a tripod
    raised) in 2 cm steps until the points fit. A camera that sees every point already is
    unchanged.

    Args:
        pose: the camera as drawn.
        points: (..., 3) world points to keep in view [m] (the hands over the performance).
        aspect: image width / height.
        margin: share of the half field of view kept free around the points.
    """
    points = np.reshape(np.asarray(points, dtype=float), (-1, 3))
    points = points[np.isfinite(points).all(axis=1)]
    if _needed_tan(pose, points, aspect) * (1 + margin) <= math.tan(math.radians(pose.fovy) / 2):
        return pose
    widest = max(pose.fovy, _MAX_FOVY)
    for step in range(_MAX_STEPS_UP + 1):
        position = tuple(round(float(v), 4) for v in np.add(pose.position, (0, 0, _STEP_UP * step)))
        aimed = _aimed(CameraPose(pose.viewpoint, position, pose.target, pose.fovy), points)
        fovy = math.degrees(2 * math.atan(_needed_tan(aimed, points, aspect) * (1 + margin)))
        if fovy <= widest or step == _MAX_STEPS_UP:
            # Rounded up, so that the framed camera passes the check above as it is.
            return dataclasses.replace(aimed, fovy=math.ceil(min(max(pose.fovy, fovy), widest) * 1000) / 1000)
    raise AssertionError("unreachable")


def _aimed(pose: CameraPose, points: np.ndarray) -> CameraPose:
    """The camera turned towards the middle of the points' directions (twice: the turn moves them)."""
    for _ in range(2):
        rotation = pose.rotation()
        local = (points - np.array(pose.position)) @ rotation
        depth = -local[:, 2]
        ahead = depth > _MIN_DEPTH
        slopes = local[ahead, :2] / depth[ahead, None]
        centre = (slopes.min(axis=0) + slopes.max(axis=0)) / 2
        direction = rotation @ np.array([centre[0], centre[1], -1.0])
        reach = float(np.linalg.norm(np.subtract(pose.target, pose.position)))
        target = np.array(pose.position) + reach * direction / np.linalg.norm(direction)
        pose = dataclasses.replace(pose, target=tuple(round(float(v), 4) for v in target))
    return pose


def _needed_tan(pose: CameraPose, points: np.ndarray, aspect: float) -> float:
    """tan(fovy / 2) that just fits the points ahead of the camera."""
    local = (points - np.array(pose.position)) @ pose.rotation()
    depth = -local[:, 2]
    ahead = depth > _MIN_DEPTH
    if not ahead.any():
        return 0.0
    x = np.abs(local[ahead, 0] / depth[ahead]) / aspect
    y = np.abs(local[ahead, 1] / depth[ahead])
    return float(max(x.max(), y.max()))


def add_camera(spec: mujoco.MjSpec, pose: CameraPose) -> None:
    """Add the camera to a scene as the fixed camera ``CAMERA_NAME``."""
    quat = np.empty(4)
    mujoco.mju_mat2Quat(quat, pose.rotation().ravel())
    spec.worldbody.add_camera(name=CAMERA_NAME, pos=list(pose.position), quat=quat.tolist(), fovy=pose.fovy)


def project(points: np.ndarray, pose: CameraPose, intrinsics: Intrinsics) -> tuple[np.ndarray, np.ndarray]:
    """Project world points into the image.

    Args:
        points: (..., 3) world positions [m].
        pose: the camera.
        intrinsics: its pinhole model.

    Returns:
        (pixels (..., 2) [px] (x right, y down), depth (...) [m] along the optical axis;
        points behind the camera have depth <= 0 and meaningless pixels).
    """
    local = (np.asarray(points, dtype=float) - np.array(pose.position)) @ pose.rotation()
    depth = -local[..., 2]
    safe = np.where(np.abs(depth) < 1e-9, 1e-9, depth)
    u = intrinsics.cx + intrinsics.fx * local[..., 0] / safe
    v = intrinsics.cy - intrinsics.fy * local[..., 1] / safe
    return np.stack([u, v], axis=-1), depth
