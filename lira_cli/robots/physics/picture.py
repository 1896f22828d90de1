"""A picture of the physical robot: the arm, the boxes and lira's proposed goal, rendered
headless (``MUJOCO_GL=egl``; Mesa's software renderer will do, slowly) to a PNG file.

Goals are translucent spheres (2 cm): the equilibrium lira sent last in green, the goals a
teacher corrected in red. The camera looks at the table from in front of the robot, a
little to its left.
"""

from __future__ import annotations

import struct
import zlib
from pathlib import Path
from typing import Any

import numpy as np

from ...geometry.transforms import FloatArray
from .robot import PhysicalPanda

#: The picture's size (pixels): MuJoCo's default offscreen buffer.
WIDTH, HEIGHT = 640, 480


def png(pixels: Any) -> bytes:
    """An ``(h, w, 3)`` uint8 image as PNG bytes (8-bit RGB, no filter, one zlib stream)."""
    image = np.ascontiguousarray(pixels, dtype=np.uint8)
    height, width, _ = image.shape
    rows = b"".join(b"\x00" + image[y].tobytes() for y in range(height))

    def chunk(kind: bytes, data: bytes) -> bytes:
        body = kind + data
        return struct.pack(">I", len(data)) + body + struct.pack(">I", zlib.crc32(body))

    header = struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0)
    return (
        b"\x89PNG\r\n\x1a\n"
        + chunk(b"IHDR", header)
        + chunk(b"IDAT", zlib.compress(rows, 6))
        + chunk(b"IEND", b"")
    )


def render(
    panda: PhysicalPanda, path: Path, goal: FloatArray | None = None,
    corrected: list[FloatArray] | None = None,
) -> None:  # fmt: skip
    """Write the scene as ``panda`` has it now to ``path`` (atomically): ``goal`` (a position)
    marked green, the ``corrected`` ones red."""
    mj = panda.mj  # imported headless (MUJOCO_GL=egl unless set otherwise)
    renderer = mj.Renderer(panda.model, HEIGHT, WIDTH)
    camera = mj.MjvCamera()
    camera.lookat[:] = (0.3, 0.0, 0.3)
    camera.distance, camera.azimuth, camera.elevation = 2.0, 150.0, -25.0
    renderer.update_scene(panda.data, camera)
    marks = [(g, (0.9, 0.1, 0.1, 0.6)) for g in corrected or []]
    marks += [(goal, (0.1, 0.9, 0.2, 0.6))] if goal is not None else []
    scene = renderer.scene
    for position, rgba in marks:
        mj.mjv_initGeom(
            scene.geoms[scene.ngeom], mj.mjtGeom.mjGEOM_SPHERE, np.array([0.02, 0.0, 0.0]),
            np.asarray(position, dtype=np.float64), np.eye(3).reshape(-1),
            np.array(rgba, dtype=np.float32),
        )  # fmt: skip
        scene.ngeom += 1
    pixels = renderer.render()
    renderer.close()
    partial = path.with_name(f".{path.name}.partial")
    partial.write_bytes(png(pixels))
    partial.replace(path)


__all__ = ["HEIGHT", "WIDTH", "png", "render"]
