"""A camera of a compiled scene at run time, as an observation (rendered, pixelized, with complements)."""

from __future__ import annotations

import numpy as np

from worlds.encoders import pixelize, with_complements


class Eye:
    """A scene's camera as an observation: the runtime half of a camera part (a head's or an arm's ``eye``).

    Each :meth:`look` renders the camera (:class:`worlds.render.OffscreenCamera`, a
    ``resolution``-pixel square), pixelizes the frame to ``n_pixels`` x ``n_pixels``
    superpixels (:func:`worlds.encoders.pixelize`) and returns them followed by their
    complements (:func:`worlds.encoders.with_complements`): ``2 * n_pixels**2`` values
    in [0, 1]. :attr:`frame` (uint8 RGB) and :attr:`pixels` keep the last look, for a
    world's ``render()`` and ``pixel_view()``. Close it with the world.
    """

    def __init__(self, model, data, camera: str | int, resolution: int, n_pixels: int) -> None:
        from worlds.render import OffscreenCamera

        self.camera = OffscreenCamera(model, data, camera, resolution, resolution)
        self.camera_id = self.camera.camera_id
        self.n_pixels = int(n_pixels)
        self.frame = np.zeros((resolution, resolution, 3), np.uint8)
        self.pixels = np.zeros((self.n_pixels, self.n_pixels))

    def look(self) -> np.ndarray:
        """Render, pixelize and return the view with its complements, shape (2 * n_pixels**2,)."""
        self.frame = self.camera.frame()
        self.pixels = pixelize(self.frame, self.n_pixels)
        return with_complements(self.pixels)

    def names(self) -> list[str]:
        """The names of :meth:`look`'s elements: ``pixel[r,c]`` row by row, then ``complement[r,c]``."""
        cells = [f"{r},{c}" for r in range(self.n_pixels) for c in range(self.n_pixels)]
        return [f"pixel[{cell}]" for cell in cells] + [f"complement[{cell}]" for cell in cells]

    def pose(self) -> tuple[np.ndarray, np.ndarray]:
        """The camera's position (3,), metres, and rotation (w, x, y, z) in the world frame now (see ``World.camera_pose``)."""
        import mujoco

        data = self.camera.data
        rotation = np.empty(4)
        mujoco.mju_mat2Quat(rotation, np.asarray(data.cam_xmat[self.camera_id], dtype=np.float64))
        return np.array(data.cam_xpos[self.camera_id], dtype=np.float64), rotation

    @property
    def closed(self) -> bool:
        return self.camera.closed

    def close(self) -> None:
        self.camera.close()
