"""Twist angles seen through the camera: a rigid grip turning about one vertical axis, fitted.

A twist turns the hand about a vertical axis through what it grips (a cap, a lid, a knob). A camera
that looks down at the table at a slant sees each fingertip's horizontal circle as a flattened,
tilted ellipse, so the thumb-to-middle line's turn on screen is not the wrist's: a quarter turn
reads anywhere from half to twice as much, depending on where it starts.

So the fingertip tracks of one hand's twists are fitted as what they are: a grip, rigid while it
holds, turning about one vertical axis (the object turned stays in place), seen through a pinhole
camera with the demo's intrinsics and an unknown pitch (the manifest gives no camera pose; its yaw
and the scene's scale are not observable and do not change angles). The unknowns are the pitch,
the axis, the middle tip's height against the thumb's, for each twist where the two tips sit in the
grip, and for each frame the grip's angle about the axis; the turn of a twist is its last angle.
Each tip's ellipse tells the pitch and the axis; the two tips, on opposite sides of the object,
tell them from two directions; every twist of the hand shares them. A robust loss lets the frames
where the tracker guesses a hidden tip count less.

On the synthetic bottle demos (30, medium noise) this reads the twist within 45 degrees in 29 (the
30th has no usable tips), against 24 for the former reading, which took the turn of the line
between the tips' projections onto a plane under the pitch that kept the grip's span steadiest.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from scipy import sparse
from scipy.optimize import least_squares

from chain_of_modality.demo.manifest import CameraIntrinsics

_MIN_SAMPLES = 8  # frames of held twist needed in one twist at least (fewer: a glimpse, not an arc)
_PITCH_RANGE_DEG = (10.0, 80.0)  # from a camera at the table's edge to one looking nearly straight down
_START_PITCHES_DEG = (25.0, 40.0, 55.0, 70.0)  # the fit starts from each; the best fit is kept
# The thumb tip is one unit below the camera (the scale of the scene is not observable); the middle
# tip within this share of that height: tips that pinch an object are a few cm apart in height,
# the camera tens of cm above them.
_HEIGHT_SHARE = 0.1
# Residuals beyond this many pixels (at 640 px wide; scaled with the image) count as outliers:
# the tracker's error on a visible tip is 1-3 px, a guess at a hidden one several more.
_ROBUST_PX = 3.0
_REFERENCE_WIDTH = 640.0
_MAX_EVALUATIONS = 300
_SHARED = 4  # parameters all twists share: pitch, axis x and y (on the thumb's plane), middle tip height


def wrist_turns(tips: Sequence[np.ndarray], camera: CameraIntrinsics) -> list[float] | None:
    """Net turn [deg, counterclockwise seen from above positive] of each held twist of one hand.

    Args:
        tips: per held twist, (n, 2, 2) pixel positions of the thumb tip ([:, 0]) and the middle
            fingertip ([:, 1]), frames where both are seen.
        camera: the camera's pinhole intrinsics.

    Returns:
        One turn per twist (NaN for one of fewer than two frames); None when no twist is long
        enough (``_MIN_SAMPLES`` frames) to tell the view.
    """
    usable = [i for i, t in enumerate(tips) if len(t) >= 2]
    if not any(len(tips[i]) >= _MIN_SAMPLES for i in usable):
        return None
    grip = _Grip([np.asarray(tips[i], dtype=np.float64) for i in usable], camera)
    fit = grip.fit()
    if fit is None:
        return None
    turns = [math.nan] * len(tips)
    for i, angles in zip(usable, grip.angles(fit), strict=True):
        steps = (np.diff(angles) + math.pi) % (2 * math.pi) - math.pi  # a frame's angle is known up to a turn
        turns[i] = math.degrees(float(steps.sum()))
    return turns


class _Grip:
    """The model of :func:`wrist_turns` over some twists' tips, and its least-squares fit.

    Parameters, in order: pitch [rad], the axis (x right, y ahead, on the thumb's plane), the middle
    tip's height, then per twist the two tips' places in the grip at its first frame (thumb x, y,
    middle x, y, relative to the axis), then per twist the grip's angle at each frame after its
    first (the first is 0).
    """

    def __init__(self, tips: list[np.ndarray], camera: CameraIntrinsics) -> None:
        self.tips = tips
        self.camera = camera
        self.frames = [len(t) for t in tips]
        self.scale = _ROBUST_PX * 2.0 * camera.cx / _REFERENCE_WIDTH

    def fit(self) -> np.ndarray | None:
        """The best fit's parameters over the starting pitches; None when no start can be fitted."""
        lower, upper = self._bounds()
        sparsity = self._sparsity()
        best = None
        for pitch in _START_PITCHES_DEG:
            start = self._start(math.radians(pitch))
            if start is None:
                continue
            start = np.clip(start, lower + 1e-9, upper - 1e-9)
            solution = least_squares(
                self._residuals,
                start,
                bounds=(lower, upper),
                loss="soft_l1",
                f_scale=self.scale,
                jac_sparsity=sparsity,
                max_nfev=_MAX_EVALUATIONS,
            )
            if best is None or solution.cost < best.cost:
                best = solution
        return None if best is None else best.x

    def angles(self, parameters: np.ndarray) -> list[np.ndarray]:
        """Per twist, (n,) grip angle [rad] at each frame, 0 at the first."""
        offset = _SHARED + 4 * len(self.tips)
        angles = []
        for n in self.frames:
            angles.append(np.concatenate([[0.0], parameters[offset : offset + n - 1]]))
            offset += n - 1
        return angles

    def _bounds(self) -> tuple[np.ndarray, np.ndarray]:
        size = _SHARED + 4 * len(self.tips) + sum(n - 1 for n in self.frames)
        lower, upper = np.full(size, -np.inf), np.full(size, np.inf)
        lower[0], upper[0] = np.radians(_PITCH_RANGE_DEG)
        lower[_SHARED - 1], upper[_SHARED - 1] = -1.0 - _HEIGHT_SHARE, -1.0 + _HEIGHT_SHARE
        return lower, upper

    def _start(self, pitch: float) -> np.ndarray | None:
        """Parameters from the tips' rays met with the thumb's plane under ``pitch``."""
        points = [_on_plane(t.reshape(-1, 2), self.camera, pitch, -1.0).reshape(-1, 2, 2) for t in self.tips]
        if not all(np.isfinite(p).all() for p in points):
            return None
        axis = np.concatenate(points).mean(axis=(0, 1))
        places, angles = [], []
        for p in points:
            places.append((p[0] - axis).ravel())
            line = p[:, 1] - p[:, 0]
            # Where the line turns through the line of sight it shrinks to a point and its direction
            # flips by half a turn between two frames, which no wrist does in one: a step is taken
            # modulo half a turn, the smallest that explains the frame.
            steps = (np.diff(np.arctan2(line[:, 1], line[:, 0])) + math.pi / 2) % math.pi - math.pi / 2
            angles.append(np.cumsum(steps))
        return np.concatenate([[pitch, *axis, -1.0], *places, *angles])

    def _residuals(self, parameters: np.ndarray) -> np.ndarray:
        pitch, axis_x, axis_y, middle_height = parameters[:_SHARED]
        places = parameters[_SHARED : _SHARED + 4 * len(self.tips)].reshape(-1, 2, 2)
        out = []
        for tips, place, angle in zip(self.tips, places, self.angles(parameters), strict=True):
            cosine, sine = np.cos(angle), np.sin(angle)
            for tip, height in ((0, -1.0), (1, middle_height)):
                x, y = place[tip]
                across, ahead = axis_x + cosine * x - sine * y, axis_y + sine * x + cosine * y
                world = np.stack([across, ahead, np.full_like(angle, height)], axis=1)
                out.append((_pixels(world, self.camera, pitch) - tips[:, tip]).ravel())
        residuals = np.concatenate(out)
        return np.where(np.isfinite(residuals), residuals, 1e3 * self.scale)

    def _sparsity(self) -> sparse.csr_matrix:
        """Which parameters each residual depends on: the shared ones, its twist's places, its angle."""
        rows, columns = [], []
        row = 0
        angle_offset = _SHARED + 4 * len(self.tips)
        for k, n in enumerate(self.frames):
            for tip in (0, 1):
                place = _SHARED + 4 * k + 2 * tip
                for frame in range(n):
                    used = [*range(_SHARED), place, place + 1]
                    if frame:
                        used.append(angle_offset + frame - 1)
                    for _ in range(2):  # the pixel's u and v
                        rows += [row] * len(used)
                        columns += used
                        row += 1
            angle_offset += n - 1
        return sparse.csr_matrix((np.ones(len(rows)), (rows, columns)), shape=(row, angle_offset))


def _pixels(world: np.ndarray, camera: CameraIntrinsics, pitch: float) -> np.ndarray:
    """(n, 2) pixels of (n, 3) points (x right, y ahead, z up; camera at the origin, pitched down)."""
    sine, cosine = math.sin(pitch), math.cos(pitch)
    up = world[:, 1] * sine + world[:, 2] * cosine
    ahead = world[:, 1] * cosine - world[:, 2] * sine
    with np.errstate(divide="ignore", invalid="ignore"):
        depth = np.where(ahead > 1e-6, ahead, np.nan)
        u = camera.cx + camera.fx * world[:, 0] / depth
        return np.column_stack([u, camera.cy - camera.fy * up / depth])


def _on_plane(pixels: np.ndarray, camera: CameraIntrinsics, pitch: float, height: float) -> np.ndarray:
    """(n, 2) where the rays through ``pixels`` (n, 2) meet the plane at ``height``; NaN above the horizon."""
    right = (pixels[:, 0] - camera.cx) / camera.fx
    up = -(pixels[:, 1] - camera.cy) / camera.fy
    sine, cosine = math.sin(pitch), math.cos(pitch)
    ahead, down = up * sine + cosine, sine - up * cosine
    with np.errstate(divide="ignore", invalid="ignore"):
        reach = np.where(down > 1e-6, -height / down, np.nan)
    return np.column_stack([right * reach, ahead * reach])
