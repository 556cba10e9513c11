"""``Find``: where a named object is, as the paper's robot finds it from its camera.

A 2-D box for the name on the camera's RGB image (by default from the simulator's segmentation;
any other ``BoxSource``, such as a vision-language model asked for a box, plugs in), then the depth
pixels inside the box lifted to 3-D with the camera's pinhole intrinsics and averaged. Pixels of
the robot itself are dropped (a robot filters its own body out of its point cloud), and for a
box from a model the pixels at table height too, since such a box also holds the table around the
object. When the robot's own hand hides an object it saw before (the open hand over a cap it just
let go of), ``Find`` answers where it last saw it, as a person would.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass

import mujoco
import numpy as np

from chain_of_modality.robot.errors import ObjectNotVisibleError
from chain_of_modality.sim.gl import offscreen_renderer

Box = tuple[int, int, int, int]
"""(column_min, row_min, column_max, row_max) of a box on the image [px], inclusive."""

BoxSource = Callable[[str, np.ndarray], "Box | None"]
"""``(object name, RGB image (H, W, 3) uint8) -> box or None`` (None: the object is not seen)."""

CAMERA = "top"
"""The robot's camera for ``Find``: gym-aloha's overhead camera."""

_SIZE = (640, 480)  # [px] width, height
_TABLE_CLEARANCE = 0.005  # [m] points this close to the table top belong to the table
_COVER_HEIGHT = 0.005  # [m] a surface this much above an object's top, inside its box, covers it
_HIDDEN_SHARE = 0.9  # an object showing less than this share of its last seen pixels, with the robot
# in front of it, is (partly) hidden by the robot: the last full sighting is the better estimate


class Location(tuple):
    """Where ``Find`` saw an object: ``(x, y, z)`` [m], the mean of its visible points.

    A plain 3-tuple to programs (they index it and do arithmetic on it); skills also read the
    extent of the points it came from.

    Attributes:
        name: the object's scene name.
        low: (3,) smallest x, y, z of the visible points [m].
        high: (3,) largest x, y, z [m].
        axis: (2,) unit vector of the points' longest horizontal extent (for aligning a grasp).
        covered: whether something else stands higher inside the object's box (a cap on a
            bottle): the object is then grasped from the side, not from above.
    """

    name: str
    low: np.ndarray
    high: np.ndarray
    axis: np.ndarray
    covered: bool

    def __new__(cls, points: np.ndarray, name: str, covered: bool = False) -> Location:
        """The location of ``points`` (n, 3) [m], the visible surface of the object ``name``."""
        location = super().__new__(cls, (float(v) for v in points.mean(axis=0)))
        location.name = name
        location.covered = covered
        location.low = points.min(axis=0)
        location.high = points.max(axis=0)
        xy = points[:, :2] - points[:, :2].mean(axis=0)
        if len(xy) > 2 and np.ptp(xy, axis=0).max() > 1e-6:
            axis = np.linalg.eigh(xy.T @ xy)[1][:, -1]
        else:
            axis = np.array([1.0, 0.0])
        location.axis = axis / np.linalg.norm(axis)
        return location

    def __reduce__(self):  # pickles as the plain tuple it is to programs
        return (tuple, (tuple(self),))


@dataclass(frozen=True)
class CameraView:
    """One rendered view: colour (None when not rendered), metric depth, each pixel's geom id (-1: none)."""

    rgb: np.ndarray | None
    depth: np.ndarray
    geoms: np.ndarray


class Camera:
    """A scene camera that renders colour, depth and segmentation, and lifts pixels to 3-D.

    Args:
        model: the compiled scene.
        name: the camera's name in the model.
        size: (width, height) [px].
    """

    def __init__(self, model: mujoco.MjModel, name: str = CAMERA, size: tuple[int, int] = _SIZE) -> None:
        self.model = model
        self.name = name
        self.width, self.height = size
        self._renderer: mujoco.Renderer | None = None

    def close(self) -> None:
        """Free the OpenGL context."""
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    def view(self, data: mujoco.MjData, colour: bool = True) -> CameraView:
        """Render the camera's depth and segmentation (and colour) images of the current state.

        Depth and segmentation are rendered without shadows and reflections, which only cost time
        (the shadow maps are most of a frame's rendering time); ``colour=False`` skips the colour
        image, which only a model's box needs.
        """
        if self._renderer is None:
            self._renderer = offscreen_renderer(self.model, self.width, self.height)
        renderer = self._renderer
        rgb = None
        if colour:
            renderer.update_scene(data, camera=self.name)
            rgb = renderer.render().copy()
        renderer.enable_depth_rendering()
        self._update_plain(data)
        depth = renderer.render().copy()
        renderer.disable_depth_rendering()
        renderer.enable_segmentation_rendering()
        self._update_plain(data)
        segmentation = renderer.render()
        renderer.disable_segmentation_rendering()
        geoms = np.where(segmentation[..., 1] == mujoco.mjtObj.mjOBJ_GEOM, segmentation[..., 0], -1)
        return CameraView(rgb, depth, geoms)

    def _update_plain(self, data: mujoco.MjData) -> None:
        self._renderer.update_scene(data, camera=self.name)
        flags = self._renderer.scene.flags
        flags[mujoco.mjtRndFlag.mjRND_SHADOW] = 0
        flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = 0
        flags[mujoco.mjtRndFlag.mjRND_SKYBOX] = 0

    def lift(
        self, data: mujoco.MjData, rows: np.ndarray, columns: np.ndarray, depth: np.ndarray
    ) -> np.ndarray:
        """World points (n, 3) [m] of pixels at (rows, columns) with metric depths ``depth``."""
        camera = data.camera(self.name)
        focal = 0.5 * self.height / math.tan(math.radians(self.model.camera(self.name).fovy[0]) / 2)
        x = (columns + 0.5 - self.width / 2) / focal * depth
        y = -(rows + 0.5 - self.height / 2) / focal * depth
        points = np.stack([x, y, -depth], axis=1)  # camera frame: x right, y up, looking along -z
        return camera.xpos + points @ camera.xmat.reshape(3, 3).T


class Perception:
    """``Find`` for one scene: names to bodies, a camera, and where boxes come from.

    Args:
        model: the compiled scene.
        objects: the scene object names ``Find`` knows (body names).
        robot_bodies: bodies of the robot, whose pixels are dropped.
        box_source: where boxes come from; None uses the segmentation.
        camera: the camera's name.
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        objects: tuple[str, ...],
        robot_bodies: frozenset[str],
        box_source: BoxSource | None = None,
        camera: str = CAMERA,
    ) -> None:
        self.camera = Camera(model, camera)
        self.box_source = box_source
        self._object_geoms = _object_geoms(model, objects)
        self._robot_geoms = np.array(
            [g for g in range(model.ngeom) if model.body(model.geom_bodyid[g]).name in robot_bodies],
            dtype=int,
        )
        self._last_seen: dict[str, tuple[Location, Box, int]] = {}

    def close(self) -> None:
        """Free the OpenGL context."""
        self.camera.close()

    def find(self, data: mujoco.MjData, name: str) -> Location:
        """Where the object called ``name`` (a scene name) is now.

        Raises:
            ObjectNotVisibleError: no pixel of it is seen.
        """
        view = self.camera.view(data, colour=self.box_source is not None)
        own = np.isin(view.geoms, self._object_geoms[name])
        remembered = self._hidden_by_robot(name, view, int(own.sum()))
        if remembered is not None:
            return remembered
        if self.box_source is None:
            box = _bounding_box(own)
            keep = own  # the segmentation says which pixels of the box are the object
        else:
            box = self.box_source(name, view.rgb)
            keep = np.ones_like(own)
        if box is None:
            raise ObjectNotVisibleError(
                f"Find({name!r}): the {self.camera.name!r} camera does not see {name!r}"
            )
        c0, r0, c1, r1 = box
        inside = np.zeros_like(own)
        inside[max(r0, 0) : r1 + 1, max(c0, 0) : c1 + 1] = True
        chosen = inside & keep & ~np.isin(view.geoms, self._robot_geoms) & (view.depth > 0)
        rows, columns = np.nonzero(chosen)
        if len(rows) == 0:
            raise ObjectNotVisibleError(
                f"Find({name!r}): the box {box} on the {self.camera.name!r} image holds no depth pixel "
                "of the scene"
            )
        points = self.camera.lift(data, rows, columns, view.depth[rows, columns])
        if self.box_source is not None:
            above = points[:, 2] > _TABLE_CLEARANCE
            points = points[above] if above.any() else points
        scene = inside & ~np.isin(view.geoms, self._robot_geoms) & (view.depth > 0)
        rows, columns = np.nonzero(scene)
        highest = self.camera.lift(data, rows, columns, view.depth[rows, columns])[:, 2].max()
        location = Location(points, name, covered=bool(highest > points[:, 2].max() + _COVER_HEIGHT))
        self._last_seen[name] = (location, box, int(own.sum()))
        return location

    def _hidden_by_robot(self, name: str, view: CameraView, visible: int) -> Location | None:
        """The last sighting of ``name`` if the robot now hides most of it, else None."""
        if name not in self._last_seen:
            return None
        location, (c0, r0, c1, r1), seen = self._last_seen[name]
        if visible >= _HIDDEN_SHARE * seen:
            return None
        region = view.geoms[max(r0, 0) : r1 + 1, max(c0, 0) : c1 + 1]
        return location if np.isin(region, self._robot_geoms).any() else None


def _bounding_box(mask: np.ndarray) -> Box | None:
    rows, columns = np.nonzero(mask)
    if len(rows) == 0:
        return None
    return int(columns.min()), int(rows.min()), int(columns.max()), int(rows.max())


def _object_geoms(model: mujoco.MjModel, objects: tuple[str, ...]) -> Mapping[str, np.ndarray]:
    """Each object's geoms: those of its body and of descendants that are not objects themselves."""
    owner: dict[int, str] = {}
    for body in range(1, model.nbody):
        walk = body
        while walk > 0 and model.body(walk).name not in objects:
            walk = int(model.body_parentid[walk])
        if walk > 0:
            owner[body] = model.body(walk).name
    geoms: dict[str, list[int]] = {name: [] for name in objects}
    for geom in range(model.ngeom):
        name = owner.get(int(model.geom_bodyid[geom]))
        if name is not None:
            geoms[name].append(geom)
    return {name: np.array(ids, dtype=int) for name, ids in geoms.items()}
