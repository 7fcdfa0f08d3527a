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

from renderers.meshprep import prepare_parts
from renderers.settings import SHADINGS, ViewSettings

GL_PLATFORMS = ("egl", "osmesa")
DIFFUSE_SHADER = os.path.join(os.path.dirname(os.path.abspath(__file__)), "shaders",
                              "diffuse.frag")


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


def _set_msaa(samples: int) -> None:
    """Make pyrender's offscreen framebuffer use ``samples`` samples per pixel (it has 4
    built in). pyrender allocates it through one module-level GL function; this wraps
    that function for the process, as the GL platform is per process too."""
    import pyrender.renderer as pr

    if samples not in (0, 2, 4, 8):
        raise RendererError(f"msaa must be 0, 2, 4 or 8 samples, got {samples}")
    gl_call = getattr(pr.glRenderbufferStorageMultisample, "wrapped", None)
    gl_call = gl_call or pr.glRenderbufferStorageMultisample

    def storage(target, _samples, *args):
        return gl_call(target, samples, *args)

    storage.wrapped = gl_call
    pr.glRenderbufferStorageMultisample = storage


def _program_cache(diffuse: bool):
    """A shader cache for pyrender that keeps its programs across frames on every
    platform, with the lit mesh shader (``mesh.frag``) replaced by
    ``shaders/diffuse.frag`` when ``diffuse``.

    pyrender keys its cache by the current GL context as PyOpenGL returns it; on OSMesa
    that is a new object each call, so every frame missed the cache and compiled its
    programs again (1 view/s, and memory growing by megabytes per view). One renderer
    owns one context, so the context can be left out of the key.
    """
    from pyrender.shader_program import ShaderProgramCache

    class Programs(ShaderProgramCache):
        def __init__(self) -> None:
            super().__init__()
            self._ours: dict = {}

        def get_program(self, vertex_shader, fragment_shader, geometry_shader=None,
                        defines=None):
            if diffuse and fragment_shader == "mesh.frag":
                fragment_shader = DIFFUSE_SHADER  # an absolute path wins in os.path.join
            key = (vertex_shader, fragment_shader, geometry_shader,
                   tuple(sorted((defines or {}).items())))
            if key not in self._ours:
                self._ours[key] = super().get_program(vertex_shader, fragment_shader,
                                                      geometry_shader, defines)
            return self._ours[key]

        def clear(self) -> None:
            super().clear()
            self._ours = {}

    return Programs()


def camera_pose(position: np.ndarray, direction: tuple[float, float],
                pitch: float = 0.0) -> np.ndarray:
    """4x4 camera-to-world pose looking along ``direction`` (x, y), Z up, tilted by ``pitch``
    degrees (negative looks down). pyrender cameras look down their -Z axis with +Y up."""
    h = np.array([direction[0], direction[1], 0.0])
    h /= np.linalg.norm(h)
    z = np.array([0.0, 0.0, 1.0])
    right = np.cross(h, z)
    a = math.radians(pitch)
    f = math.cos(a) * h + math.sin(a) * z
    up = np.cross(right, f)
    pose = np.eye(4)
    pose[:3, 0], pose[:3, 1], pose[:3, 2], pose[:3, 3] = right, up, -f, position
    return pose


def backproject(depth: np.ndarray, pose: np.ndarray, hfov: float = 90.0) -> np.ndarray:
    """World points (K, 3) of the pixels of ``depth`` (S, S; depth along the camera axis as
    :meth:`ViewRenderer.render` returns it, 0 = nothing hit) seen from ``pose``
    (:func:`camera_pose`) with a square ``hfov``-degree camera."""
    s = depth.shape[0]
    f = s / 2 / math.tan(math.radians(hfov) / 2)
    v, u = np.nonzero(depth > 0)
    z = depth[v, u].astype(np.float64)
    cam = np.stack([(u + 0.5 - s / 2) / f * z, -(v + 0.5 - s / 2) / f * z, -z], 1)
    return cam @ pose[:3, :3].T + pose[:3, 3]


def backproject_open3d(depth: np.ndarray, pose: np.ndarray, hfov: float = 90.0,
                       max_depth: float = 1e9) -> np.ndarray:
    """:func:`backproject` through open3d (``PointCloud.create_from_depth_image``, as the
    mapping pipelines do): world points (K, 3) of the pixels of ``depth`` that hit something
    no deeper than ``max_depth`` m along the camera axis."""
    import open3d as o3d

    s = depth.shape[0]
    f = s / 2 / math.tan(math.radians(hfov) / 2)
    intrinsic = o3d.camera.PinholeCameraIntrinsic(s, s, f, f, s / 2 - 0.5, s / 2 - 0.5)
    flip = np.diag([1.0, -1.0, -1.0, 1.0])  # open3d's camera (y down, z ahead) to ours
    cloud = o3d.geometry.PointCloud.create_from_depth_image(
        o3d.geometry.Image(np.ascontiguousarray(depth, np.float32)), intrinsic,
        np.linalg.inv(pose @ flip), depth_scale=1.0, depth_trunc=max_depth)
    return np.asarray(cloud.points)


class ViewRenderer:
    """One pyrender scene and offscreen context, reused for every view of a mesh.

    ``hfov`` is the horizontal field of view in degrees; images are square, so the
    vertical one is the same. Lighting: ambient plus a headlight, a directional light
    along the view that moves with the camera, so every view is lit whatever the scene's
    own lights, and a wall right in front is as bright as one across the room (a point
    light over-exposed 7-11% of the views' pixels; this one under 1%). The parts are prepared
    for speed first (:func:`renderers.meshprep.prepare_parts`): vertices within
    ``cluster`` metres merged (0 keeps them all), parts batched into few draw calls.
    ``msaa`` is the multisample count: pyrender always renders with 4, which software GL
    pays for per sample; 0 (the default) renders one sample per pixel, ~1.5x faster.
    ``shading="diffuse"`` (the default) lights surfaces with pyrender's colour pipeline
    but no specular highlights (``shaders/diffuse.frag``), about half the cost per
    pixel of its ``"pbr"`` shader. ``prepare=False`` uploads the parts as they are (the
    benchmark's baseline); ``keep_programs=False`` keeps pyrender's own shader cache, which on
    OSMesa compiles every program again each frame and grows by megabytes a view (see
    ``_program_cache``; the benchmark's baseline keeps its programs, so its memory is bounded).
    """

    def __init__(self, parts: list, image_size: int = ViewSettings.image_size,
                 hfov: float = ViewSettings.hfov, gl: str = "auto",
                 ambient: float = ViewSettings.ambient, light: float = ViewSettings.light,
                 cluster: float = ViewSettings.cluster,
                 msaa: int = ViewSettings.msaa, shading: str = ViewSettings.shading,
                 prepare: bool = True, keep_programs: bool = True) -> None:
        if shading not in SHADINGS:
            raise RendererError(f"unknown shading '{shading}' (diffuse or pbr)")
        self.gl = select_gl(gl)
        import pyrender

        _set_msaa(msaa)
        self.image_size = image_size
        self.scene = pyrender.Scene(ambient_light=[ambient] * 3, bg_color=[0, 0, 0, 255])
        for part in prepare_parts(parts, cluster) if prepare else parts:
            self.scene.add(pyrender.Mesh.from_trimesh(part, smooth=False))
        fov = math.radians(hfov)
        self.camera = self.scene.add(pyrender.PerspectiveCamera(yfov=fov, aspectRatio=1.0,
                                                                znear=0.05, zfar=100.0))
        self.light = self.scene.add(pyrender.DirectionalLight(color=[1.0, 1.0, 1.0],
                                                              intensity=light))
        try:
            self.renderer = pyrender.OffscreenRenderer(image_size, image_size)
        except Exception as e:  # pyrender/PyOpenGL raise many kinds
            raise RendererError(f"cannot open a {self.gl} offscreen context: {e}") from e
        if keep_programs or shading == "diffuse":
            self.renderer._renderer._program_cache = _program_cache(shading == "diffuse")

    def render(self, position: np.ndarray, direction: tuple[float, float],
               depth: bool = False, pitch: float = 0.0
               ) -> np.ndarray | tuple[np.ndarray, np.ndarray]:
        """RGB uint8 (S,S,3) from ``position`` (x, y, z) along ``direction`` (x, y), tilted
        ``pitch`` degrees (negative: down); with ``depth``, also the depth along the
        camera axis, float32 (S,S), 0 where nothing was hit."""
        import pyrender

        pose = camera_pose(np.asarray(position, float), direction, pitch)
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
