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


#: whether this process may import torch after its first renderer (``renders_only``)
_TORCH_LATER = True


def renders_only() -> None:
    """Promise that this process will never import torch (a rendering worker), so that its
    renderers need not load torch's compiler stack first (about 3 s; ``_load_triton_first``)."""
    global _TORCH_LATER
    _TORCH_LATER = False


def select_gl(gl: str = "auto") -> str:
    """Fix the process's OpenGL platform (before PyOpenGL is imported) and return it."""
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


#: faces per run that the frustum test keeps or drops as one (runs in the mesh's own order)
CULL_RUN = 128
#: the eight corners of a box as (x, y, z) picks between its low (False) and high (True) end
_CORNERS = np.array([[(i >> k) & 1 for k in range(3)] for i in range(8)], bool)


def frustum_keep(lo: np.ndarray, hi: np.ndarray, pose: np.ndarray, hfov: float,
                 znear: float, zfar: float) -> np.ndarray:
    """Which boxes (world corners ``lo``, ``hi``: (K, 3)) may show in a square ``hfov``-degree
    view from ``pose`` (:func:`camera_pose`) between ``znear`` and ``zfar``: False only for a
    box whose eight corners all lie outside one plane of the view's frustum, widened by a
    margin, so nothing that reaches a pixel is ever dropped."""
    corners = np.where(_CORNERS[None], hi[:, None, :], lo[:, None, :])  # K, 8, 3
    cam = (corners - pose[:3, 3]) @ pose[:3, :3]  # camera frame: x right, y up, -z ahead
    x, y, ahead = cam[..., 0], cam[..., 1], -cam[..., 2]
    t = math.tan(math.radians(hfov) / 2) * 1.01
    eps = 1e-4
    out = ((ahead < 0.9 * znear).all(1) | (ahead > 1.01 * zfar + eps).all(1)
           | (x - t * ahead > eps).all(1) | (-x - t * ahead > eps).all(1)
           | (y - t * ahead > eps).all(1) | (-y - t * ahead > eps).all(1))
    return ~out


def _uniform(program_id: int, name: str, value):
    """The GL call (function, arguments) that pyrender's ``ShaderProgram.set_uniform`` makes
    for ``name`` = ``value``, its location looked up once; None where it makes none (a name the
    shader lacks, a value type it ignores)."""
    from OpenGL.GL import GL_TRUE, glGetUniformLocation, glUniform1f, glUniform1i
    from pyrender.shader_program import ShaderProgram

    loc = glGetUniformLocation(program_id, name)
    if loc == -1:
        return None
    if isinstance(value, np.ndarray):
        if value.ndim == 1:
            if np.issubdtype(value.dtype, np.unsignedinteger):
                kind, value = "u", value.astype(np.uint32)
            elif np.issubdtype(value.dtype, np.integer):
                kind, value = "i", value.astype(np.int32)
            else:
                kind, value = "f", value.astype(np.float32)
            return ShaderProgram._FUNC_MAP[(value.shape[0], kind)], (loc, 1, value)
        return ShaderProgram._FUNC_MAP[value.shape[:2]], (loc, 1, GL_TRUE, value)
    if isinstance(value, float):
        return glUniform1f, (loc, value)
    if isinstance(value, int):
        return glUniform1i, (loc, int(value))
    return None


class _LeanFrames:
    """A ViewRenderer's frames drawn with the GL state and uniforms pyrender's forward pass
    sets for its scenes, without pyrender's per-frame Python (about 0.6 ms a primitive:
    uniform names looked up, lights sorted, transparency and texture sets recomputed), and
    only the runs of ``CULL_RUN`` faces (in the mesh's own order, so the same faces are drawn
    in the same order) whose bounding boxes may reach the view, each run a draw of its own
    in one ``glMultiDrawArrays``: Mesa's draw module marks every vertex of a draw again each
    time its vertex buffer fills, so one long draw spent 13% of a frame there (small house,
    ``perf``). The same pixels as pyrender's render with its meshes in the same order (tested
    bit for bit; ``order`` makes that order the same in every process). ``supported`` says
    whether it can draw the scene (triangles at the identity pose, so the order of the meshes
    never changes with the camera; directional lights only; a perspective camera with a far
    plane; no shadows); where not, the renderer keeps pyrender's path. On EGL it draws into
    pyrender's framebuffers, on OSMesa into the context's own buffer, as pyrender does."""

    TEXTURES = (("NORMAL", "normalTexture", "normal_texture"),
                ("OCCLUSION", "occlusionTexture", "occlusion_texture"),
                ("EMISSIVE", "emissiveTexture", "emissive_texture"),
                ("BASE_COLOR", "baseColorTexture", "base_color_texture"),
                ("METALLIC_ROUGHNESS", "metallicRoughnessTexture",
                 "metallic_roughness_texture"),
                ("DIFFUSE", "diffuseTexture", "diffuse_texture"),
                ("SPECULAR_GLOSSINESS", "specularGlossinessTexture",
                 "specular_glossiness_texture"))

    def __init__(self, view: ViewRenderer, flags: int) -> None:
        import pyrender
        from pyrender.constants import GLTF

        self.view = view
        self.renderer = view.renderer._renderer
        scene = view.scene
        lights = list(scene.light_nodes)
        #: pyrender renders into framebuffers of its own where the platform has them (EGL), else
        #: into the context's own buffer (OSMesa), read from its front
        self.offscreen = view.renderer._platform.supports_framebuffers()
        if self.offscreen:
            flags |= pyrender.RenderFlags.OFFSCREEN  # as pyrender's OffscreenRenderer adds
        camera = scene.main_camera_node.camera
        self.supported = (
            isinstance(camera, pyrender.PerspectiveCamera) and camera.zfar is not None
            and all(isinstance(n.light, pyrender.DirectionalLight) for n in lights)
            and not flags & (pyrender.RenderFlags.SHADOWS_ALL | pyrender.RenderFlags.SEG
                             | pyrender.RenderFlags.DEPTH_ONLY | pyrender.RenderFlags.FLAT
                             | pyrender.RenderFlags.RGBA | pyrender.RenderFlags.VERTEX_NORMALS
                             | pyrender.RenderFlags.FACE_NORMALS)
            and all(np.array_equal(scene.get_pose(n), np.eye(4)) for n in scene.mesh_nodes)
            and all(p.poses is None and p.indices is None and p.mode == GLTF.TRIANGLES
                    for n in scene.mesh_nodes for p in n.mesh.primitives))
        if not self.supported:
            return
        view.renderer._platform.make_current()
        try:
            self._record(view, flags)
        finally:
            _release(view.renderer._platform)

    def _record(self, view: ViewRenderer, flags: int) -> None:
        """The scene uploaded as pyrender's render would, then each primitive's draw."""
        import pyrender
        from pyrender.constants import ProgramFlags, TexFlags

        r, scene = self.renderer, view.scene
        r._update_context(scene, flags)  # meshes and textures uploaded, as pyrender's render
        #: the meshes in the order they are drawn: pyrender's, opaque before transparent and
        #: each farthest first (all at the same pose here), but with ties in the order of the
        #: parts where pyrender's follow a set of nodes hashed by their ids, which differs from
        #: process to process (and with it, which of two parts shows at equal depth)
        nodes = view.mesh_nodes
        if set(nodes) == set(scene.mesh_nodes):
            self.order = ([n for n in nodes if not n.mesh.is_transparent]
                          + [n for n in nodes if n.mesh.is_transparent])
        else:  # meshes added to the scene by hand: pyrender's order
            self.order = r._sorted_mesh_nodes(scene)
        #: runs of faces drawn and runs considered, over every frame so far
        self.runs = [0, 0]
        n_lights = r._compute_max_n_lights(flags)
        self.lights = list(scene.light_nodes)[:n_lights[0]]
        self.draws = []
        for node in self.order:
            for prim in node.mesh.primitives:
                program = r._get_primitive_program(prim, flags, ProgramFlags.USE_MATERIAL)
                pid = program._program_id
                material = prim.material
                fixed = [("M", np.eye(4)), ("ambient_light", scene.ambient_light),
                         ("n_directional_lights", len(self.lights)),
                         ("n_spot_lights", 0), ("n_point_lights", 0)]
                for i, n in enumerate(self.lights):
                    b = f"directional_lights[{i}]."
                    fixed += [(b + "color", n.light.color), (b + "intensity", n.light.intensity)]
                textures = []
                for flag, attr, name in self.TEXTURES:
                    if material.tex_flags & getattr(TexFlags, flag):
                        fixed.append(("material." + name, len(textures)))
                        textures.append(getattr(material, attr))
                fixed.append(("material.emissive_factor", material.emissiveFactor))
                if isinstance(material, pyrender.MetallicRoughnessMaterial):
                    fixed += [("material.base_color_factor", material.baseColorFactor),
                              ("material.metallic_factor", material.metallicFactor),
                              ("material.roughness_factor", material.roughnessFactor)]
                elif isinstance(material, pyrender.SpecularGlossinessMaterial):
                    fixed += [("material.diffuse_factor", material.diffuseFactor),
                              ("material.specular_factor", material.specularFactor),
                              ("material.glossiness_factor", material.glossinessFactor)]
                calls = [c for c in (_uniform(pid, k, v) for k, v in fixed) if c is not None]
                light_dirs = [_uniform(pid, f"directional_lights[{i}].direction",
                                       np.zeros(3)) for i in range(len(self.lights))]
                tri = np.asarray(prim.positions, np.float64).reshape(-1, 3, 3)
                starts = np.arange(0, len(tri), CULL_RUN)
                lo = np.minimum.reduceat(tri.min(1), starts) if len(tri) else np.zeros((0, 3))
                hi = np.maximum.reduceat(tri.max(1), starts) if len(tri) else np.zeros((0, 3))
                self.draws.append({
                    "mesh": node.mesh, "program": pid, "vao": prim._vaid, "textures": textures,
                    "calls": calls, "V": _uniform(pid, "V", np.eye(4)),
                    "P": _uniform(pid, "P", np.eye(4)),
                    "cam_pos": _uniform(pid, "cam_pos", np.zeros(3)),
                    "light_dirs": light_dirs, "blend": material.alphaMode == "BLEND",
                    "wire": bool(material.wireframe) != bool(
                        flags & pyrender.RenderFlags.FLIP_WIREFRAME)
                    or bool(flags & pyrender.RenderFlags.ALL_WIREFRAME),
                    "cull": not (material.doubleSided
                                 or flags & pyrender.RenderFlags.SKIP_CULL_FACES),
                    "first": starts * 3, "end": np.minimum(starts + CULL_RUN, len(tri)) * 3,
                    "lo": lo, "hi": hi})

    def render(self, depth: bool) -> tuple[np.ndarray, np.ndarray | None]:
        """The current poses' view: RGB (S, S, 3) and, with ``depth``, pyrender's linear
        depth (S, S) float32. The context is current only meanwhile, as with pyrender, so
        the renderer may be used from another thread next."""
        platform = self.view.renderer._platform
        platform.make_current()
        try:
            return self._draw(depth)
        finally:
            _release(platform)

    def _draw(self, depth: bool) -> tuple[np.ndarray, np.ndarray | None]:
        from OpenGL import GL

        r, scene = self.renderer, self.view.scene
        if self.offscreen:
            r._configure_main_framebuffer()
            GL.glBindFramebuffer(GL.GL_DRAW_FRAMEBUFFER, r._main_fb_ms)
        else:
            GL.glBindFramebuffer(GL.GL_DRAW_FRAMEBUFFER, 0)
        GL.glViewport(0, 0, r.viewport_width, r.viewport_height)
        GL.glEnable(GL.GL_DEPTH_TEST)
        GL.glDepthMask(GL.GL_TRUE)
        GL.glDepthFunc(GL.GL_LESS)
        GL.glDepthRange(0.0, 1.0)
        GL.glClearColor(*scene.bg_color)
        GL.glClear(GL.GL_COLOR_BUFFER_BIT | GL.GL_DEPTH_BUFFER_BIT)
        GL.glEnable(GL.GL_MULTISAMPLE)
        camera = scene.main_camera_node
        pose = scene.get_pose(camera)
        V = np.linalg.inv(pose)
        P = camera.camera.get_projection_matrix(width=r.viewport_width,
                                                height=r.viewport_height)
        cam_pos = pose[:3, 3]
        dirs = [-scene.get_pose(n)[:3, 2] for n in self.lights]
        cam = camera.camera
        drawn = False
        for d in self.draws:
            if not d["mesh"].is_visible:
                continue
            keep = frustum_keep(d["lo"], d["hi"], pose, math.degrees(cam.yfov), cam.znear,
                                cam.zfar)
            idx = np.flatnonzero(keep)
            self.runs[0] += len(idx)
            self.runs[1] += len(keep)
            if len(idx) == 0:
                continue
            first = d["first"][idx]
            count = d["end"][idx] - first
            GL.glUseProgram(d["program"])
            drawn = True
            for fn, args in d["calls"]:
                fn(*args)
            for key, value in (("V", V), ("P", P), ("cam_pos", cam_pos)):
                if d[key] is not None:
                    fn, args = d[key]
                    fn(*_with_value(args, value))
            for call, value in zip(d["light_dirs"], dirs, strict=True):
                if call is not None:
                    fn, args = call
                    fn(*_with_value(args, value))
            GL.glBindVertexArray(d["vao"])
            for unit, texture in enumerate(d["textures"]):
                GL.glActiveTexture(GL.GL_TEXTURE0 + unit)
                texture._bind()
            GL.glEnable(GL.GL_BLEND)
            if d["blend"]:
                GL.glBlendFunc(GL.GL_SRC_ALPHA, GL.GL_ONE_MINUS_SRC_ALPHA)
            else:
                GL.glBlendFunc(GL.GL_ONE, GL.GL_ZERO)
            GL.glPolygonMode(GL.GL_FRONT_AND_BACK, GL.GL_LINE if d["wire"] else GL.GL_FILL)
            if d["cull"]:
                GL.glEnable(GL.GL_CULL_FACE)
                GL.glCullFace(GL.GL_BACK)
            else:
                GL.glDisable(GL.GL_CULL_FACE)
            GL.glDisable(GL.GL_PROGRAM_POINT_SIZE)
            if len(first) == 1:
                GL.glDrawArrays(GL.GL_TRIANGLES, int(first[0]), int(count[0]))
            else:
                GL.glMultiDrawArrays(GL.GL_TRIANGLES, np.ascontiguousarray(first, np.int32),
                                     np.ascontiguousarray(count, np.int32), len(first))
            GL.glBindVertexArray(0)
        if drawn:
            GL.glUseProgram(0)
        GL.glFlush()
        return self._read(depth)

    def _read(self, depth: bool) -> tuple[np.ndarray, np.ndarray | None]:
        """pyrender's read-back (``Renderer._read_main_framebuffer`` with framebuffers, else
        ``read_depth_buf`` and ``read_color_buf``), the depth only when asked for."""
        from OpenGL import GL

        r, camera = self.renderer, self.view.scene.main_camera_node.camera
        z = None
        if self.offscreen:
            w, h = r._main_fb_dims[0], r._main_fb_dims[1]
            GL.glBindFramebuffer(GL.GL_READ_FRAMEBUFFER, r._main_fb_ms)
            GL.glBindFramebuffer(GL.GL_DRAW_FRAMEBUFFER, r._main_fb)
            GL.glBlitFramebuffer(0, 0, w, h, 0, 0, w, h, GL.GL_COLOR_BUFFER_BIT, GL.GL_LINEAR)
            if depth:
                GL.glBlitFramebuffer(0, 0, w, h, 0, 0, w, h, GL.GL_DEPTH_BUFFER_BIT,
                                     GL.GL_NEAREST)
            GL.glBindFramebuffer(GL.GL_READ_FRAMEBUFFER, r._main_fb)
        else:
            w, h = r.viewport_width, r.viewport_height
            GL.glBindFramebuffer(GL.GL_READ_FRAMEBUFFER, 0)
            GL.glReadBuffer(GL.GL_FRONT)
        if depth:
            z = np.flip(np.frombuffer(GL.glReadPixels(0, 0, w, h, GL.GL_DEPTH_COMPONENT,
                                                      GL.GL_FLOAT), np.float32
                                      ).reshape(h, w), axis=0)
            far = z == 1.0
            z = 2.0 * z - 1.0
            near_far = np.logical_not(far)
            zn, zf = camera.znear, camera.zfar
            z[near_far] = (2.0 * zn * zf) / (zf + zn - z[near_far] * (zf - zn))
            z[far] = 0.0
        color = np.frombuffer(GL.glReadPixels(0, 0, w, h, GL.GL_RGB, GL.GL_UNSIGNED_BYTE),
                              np.uint8).reshape(h, w, 3)
        return np.flip(color, axis=0), z


def _release(platform) -> None:
    """Make ``platform``'s GL context current in no thread (pyrender's EGL platform does not,
    in its ``make_uncurrent``), so that another thread can make it current next."""
    display = getattr(platform, "_egl_display", None)
    if display is None:
        platform.make_uncurrent()
        return
    from OpenGL.EGL import EGL_NO_CONTEXT, EGL_NO_SURFACE, eglMakeCurrent

    eglMakeCurrent(display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT)


def _with_value(args: tuple, value) -> tuple:
    """A recorded uniform call's arguments with a new value in its last place, converted as
    the recorded one was (``_uniform``)."""
    old = args[-1]
    if isinstance(old, np.ndarray) and old.ndim == 1:
        value = np.asarray(value).astype(old.dtype)
    return (*args[:-1], value)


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
    ``lean`` (the default since 1.1) draws each frame without pyrender's per-frame Python and
    without the runs of faces outside the view (:class:`_LeanFrames`; the same pixels);
    ``lean=False`` renders through pyrender's ``render``, as before 1.1. The lean frames
    take the scene's meshes, materials and lights as they are at the first view (poses and
    ``is_visible`` are read every view).
    """

    def __init__(self, parts: list, image_size: int = ViewSettings.image_size,
                 hfov: float = ViewSettings.hfov, gl: str = "auto",
                 ambient: float = ViewSettings.ambient, light: float = ViewSettings.light,
                 cluster: float = ViewSettings.cluster,
                 msaa: int = ViewSettings.msaa, shading: str = ViewSettings.shading,
                 prepare: bool = True, keep_programs: bool = True, lean: bool = True) -> None:
        if shading not in SHADINGS:
            raise RendererError(f"unknown shading '{shading}' (diffuse or pbr)")
        self.gl = select_gl(gl)
        if _TORCH_LATER:
            _load_triton_first()
        import pyrender

        _set_msaa(msaa)
        self.image_size = image_size
        self.lean = lean
        self._frames: _LeanFrames | None = None
        self.scene = pyrender.Scene(ambient_light=[ambient] * 3, bg_color=[0, 0, 0, 255])
        #: the mesh nodes in the order of the parts
        self.mesh_nodes = [self.scene.add(pyrender.Mesh.from_trimesh(part, smooth=False))
                           for part in (prepare_parts(parts, cluster) if prepare else parts)]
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
        flags = pyrender.RenderFlags.SKIP_CULL_FACES
        if self.lean and self._frames is None:
            self._frames = _LeanFrames(self, flags)
            self.lean = self._frames.supported
        if self.lean:
            color, z = self._frames.render(depth)
        else:
            color, z = self.renderer.render(self.scene, flags=flags)
        color = np.ascontiguousarray(color[..., :3], dtype=np.uint8)
        return (color, z.astype(np.float32)) if depth else color

    def close(self) -> None:
        self.renderer.delete()

    def __enter__(self) -> ViewRenderer:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
