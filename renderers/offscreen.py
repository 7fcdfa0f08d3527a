"""Offscreen RGB (and depth) views of a scene mesh with pyrender, on EGL or OSMesa.

The OpenGL platform is fixed when PyOpenGL is first imported, so it is chosen once per
process: ``--gl egl``, ``--gl osmesa``, or ``auto`` (EGL if a probe context opens, else
OSMesa). Both run on the CPU through Mesa where there is no GPU.

Views follow the grid's four actions: view k looks from a cell towards its neighbour
(row + dr_k, col + dc_k), and rows grow with +y, columns with +x, so view 0 faces -y,
view 1 faces +y, view 2 faces -x and view 3 faces +x.
"""

from __future__ import annotations

import math
import os
import subprocess
import sys

import numpy as np

from planners.grid import ACTIONS

GL_PLATFORMS = ("egl", "osmesa")
#: World direction (x, y) that view k faces: action (dr, dc) moves by (dc, dr) in (x, y).
VIEW_DIRECTIONS = tuple((float(dc), float(dr)) for dr, dc in ACTIONS)


class RendererError(RuntimeError):
    """No OpenGL platform could render, or a request the renderer cannot meet."""


def _probe(platform: str) -> bool:
    code = ("import pyrender, trimesh\n"
            "r = pyrender.OffscreenRenderer(8, 8)\n"
            "s = pyrender.Scene()\n"
            "s.add(pyrender.Mesh.from_trimesh(trimesh.creation.box()))\n"
            "import numpy as np\n"
            "p = np.eye(4); p[2, 3] = 3\n"
            "s.add(pyrender.PerspectiveCamera(yfov=1.0), pose=p)\n"
            "r.render(s)\n")
    env = {**os.environ, "PYOPENGL_PLATFORM": platform}
    try:
        done = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                              timeout=60)
    except subprocess.TimeoutExpired:
        return False
    return done.returncode == 0


def _load_triton_first() -> None:
    """Mesa's llvmpipe and triton each bring an LLVM; if Mesa's is loaded first, the first
    later import of triton (torch imports it lazily, e.g. when an optimizer is built)
    crashes the process. Importing torch's compiler stack before any GL avoids it."""
    try:
        import torch._dynamo  # noqa: F401
    except ImportError:
        pass


def select_gl(gl: str = "auto") -> str:
    """Fix the process's OpenGL platform (before PyOpenGL is imported) and return it."""
    _load_triton_first()
    current = os.environ.get("PYOPENGL_PLATFORM")
    if "OpenGL" in sys.modules:
        if current is None or (gl != "auto" and gl != current):
            raise RendererError(f"OpenGL is already loaded on platform {current!r}; the GL "
                                f"platform ({gl}) must be chosen before the first render")
        return current
    if gl == "auto":
        if current in GL_PLATFORMS:
            return current
        gl = next((p for p in GL_PLATFORMS if _probe(p)), None)
        if gl is None:
            raise RendererError("neither EGL nor OSMesa can open an offscreen context; "
                                "install libegl1 libegl-mesa0 libgl1-mesa-dri (EGL) or "
                                "libosmesa6 (OSMesa)")
    elif gl not in GL_PLATFORMS:
        raise RendererError(f"unknown GL platform '{gl}' (egl, osmesa or auto)")
    os.environ["PYOPENGL_PLATFORM"] = gl
    return gl


def merge_coloured(parts: list) -> list:
    """Parts coloured per vertex or face merged into one mesh; textured parts kept as they
    are. Software GL pays per draw call, so this speeds up scenes made of many pieces."""
    import trimesh

    coloured = [p for p in parts if p.visual.kind in ("vertex", "face", None)]
    textured = [p for p in parts if p.visual.kind == "texture"]
    if len(coloured) < 2:
        return list(parts)
    per_vertex = []
    for p in coloured:  # one colour per vertex everywhere, so concatenation keeps them
        q = trimesh.Trimesh(p.vertices, p.faces, process=False)
        q.visual = trimesh.visual.ColorVisuals(q, vertex_colors=p.visual.vertex_colors)
        per_vertex.append(q)
    return [trimesh.util.concatenate(per_vertex), *textured]


def camera_pose(position: np.ndarray, direction: tuple[float, float]) -> np.ndarray:
    """4x4 camera-to-world pose looking horizontally along ``direction`` (x, y), Z up.
    pyrender cameras look down their -Z axis with +Y up."""
    f = np.array([direction[0], direction[1], 0.0])
    f /= np.linalg.norm(f)
    up = np.array([0.0, 0.0, 1.0])
    right = np.cross(f, up)
    pose = np.eye(4)
    pose[:3, 0], pose[:3, 1], pose[:3, 2], pose[:3, 3] = right, up, -f, position
    return pose


class ViewRenderer:
    """One pyrender scene and offscreen context, reused for every view of a mesh.

    ``hfov`` is the horizontal field of view in degrees; images are square, so the
    vertical one is the same. Lighting: ambient plus a headlight that moves with the
    camera, so every view is lit whatever the scene's own lights.
    """

    def __init__(self, parts: list, image_size: int = 128, hfov: float = 90.0,
                 gl: str = "auto", ambient: float = 0.45, light: float = 2.5) -> None:
        self.gl = select_gl(gl)
        import pyrender

        self.image_size = image_size
        self.scene = pyrender.Scene(ambient_light=[ambient] * 3, bg_color=[0, 0, 0, 255])
        for part in merge_coloured(parts):
            self.scene.add(pyrender.Mesh.from_trimesh(part, smooth=False))
        fov = math.radians(hfov)
        self.camera = self.scene.add(pyrender.PerspectiveCamera(yfov=fov, aspectRatio=1.0,
                                                                znear=0.05, zfar=100.0))
        self.light = self.scene.add(pyrender.PointLight(color=[1.0, 1.0, 1.0],
                                                        intensity=light))
        try:
            self.renderer = pyrender.OffscreenRenderer(image_size, image_size)
        except Exception as e:  # pyrender/PyOpenGL raise many kinds
            raise RendererError(f"cannot open a {self.gl} offscreen context: {e}") from e

    def render(self, position: np.ndarray, direction: tuple[float, float],
               depth: bool = False) -> np.ndarray | tuple[np.ndarray, np.ndarray]:
        """RGB uint8 (S,S,3) from ``position`` (x, y, z) along ``direction`` (x, y);
        with ``depth``, also metric depth float32 (S,S), 0 where nothing was hit."""
        import pyrender

        pose = camera_pose(np.asarray(position, float), direction)
        self.scene.set_pose(self.camera, pose)
        self.scene.set_pose(self.light, pose)
        # both sides of every face: Gazebo-made meshes do not wind their faces consistently
        color, z = self.renderer.render(self.scene, flags=pyrender.RenderFlags.SKIP_CULL_FACES)
        color = np.ascontiguousarray(color[..., :3], dtype=np.uint8)
        return (color, z.astype(np.float32)) if depth else color

    def close(self) -> None:
        self.renderer.delete()

    def __enter__(self) -> ViewRenderer:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
