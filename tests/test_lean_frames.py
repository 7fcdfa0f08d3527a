"""renderers.offscreen's lean frames (since 1.1): the same pixels and depths as pyrender's
render, bit for bit, on the bundled meshes; the frustum test never drops what a view shows."""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import REPO, run_osmesa

from renderers.offscreen import ViewRenderer, camera_pose, frustum_keep
from renderers.settings import COMPASS, ViewSettings


def _views(mesh: str, cells: int, seed: int = 0):
    from scenes.mesh import load_mesh
    from scenes.slice import slice_mesh

    m = load_mesh(REPO / "tests" / "meshes" / mesh / "scene.glb")
    grid = slice_mesh(m)
    nav = np.argwhere(grid.navigable)
    pick = nav[np.random.default_rng(seed).integers(len(nav), size=cells)]
    h = ViewSettings().camera_height
    return m.parts, [(grid.cell_centre(r, c, h), d) for r, c in pick for d in COMPASS]


@pytest.mark.parametrize("mesh", ["small_house", "cafe"])  # textured atlas; a blended part
def test_lean_frames_draw_what_pyrender_draws_bit_for_bit(mesh):
    parts, views = _views(mesh, 8)
    view = ViewSettings()
    with ViewRenderer(parts, **view.renderer_options()) as r:
        lean = [r.render(p, d, depth=True, pitch=view.pitch) for p, d in views]
        assert r.lean and r._frames.supported
        drawn, total = r._frames.runs
        r.lean = False
        # pyrender's order of the meshes follows a set (by node id); the lean frames' order is
        # the parts' (see the next test): compare with pyrender drawing in that order
        r.renderer._renderer._sorted_mesh_nodes = lambda scene: r._frames.order
        old = [r.render(p, d, depth=True, pitch=view.pitch) for p, d in views]
    for (c1, z1), (c0, z0) in zip(lean, old, strict=True):
        np.testing.assert_array_equal(c1, c0)
        np.testing.assert_array_equal(z1, z0)
    assert sum(c.std() > 5 for c, _ in old) > len(old) // 2  # views that show something
    assert 0 < drawn < total  # runs outside the views were left out, not everything


def test_lean_frames_on_osmesa_draw_what_pyrender_draws_bit_for_bit():
    """On OSMesa pyrender draws into the context's own buffer (no framebuffers); so do the lean
    frames. In a subprocess, as a process holds one GL platform."""
    code = ("import sys\n"
            "import numpy as np\n"
            "sys.path.insert(0, 'tests')\n"
            "from renderers.offscreen import ViewRenderer, select_gl\n"
            "select_gl('osmesa')\n"
            "from renderers.settings import ViewSettings\n"
            "from test_lean_frames import _views\n"
            "parts, views = _views('cafe', 4)\n"
            "view = ViewSettings()\n"
            "with ViewRenderer(parts, **{**view.renderer_options(), 'gl': 'osmesa'}) as r:\n"
            "    lean = [r.render(p, d, depth=True, pitch=view.pitch) for p, d in views]\n"
            "    ok = r.lean and r._frames.supported and not r._frames.offscreen\n"
            "    r.lean = False\n"
            "    r.renderer._renderer._sorted_mesh_nodes = lambda scene: r._frames.order\n"
            "    old = [r.render(p, d, depth=True, pitch=view.pitch) for p, d in views]\n"
            "same = all(np.array_equal(a, b) for x, y in zip(lean, old) for a, b in zip(x, y))\n"
            "shown = sum(c.std() > 5 for c, _ in old)\n"
            "print(ok, same, shown, len(old))\n")
    ok, same, shown, n = run_osmesa(code).split()[-4:]
    assert ok == "True" and same == "True"
    assert int(shown) > int(n) // 2


@pytest.mark.parametrize("first", ["red", "blue"])
def test_parts_at_equal_depth_show_the_first_part_in_every_process(first):
    """Two parts with the same faces in two colours: the depth test keeps what is drawn
    first, and the lean frames draw the parts in their order, where pyrender's order follows
    the ids of its nodes (so changes from process to process)."""
    import trimesh

    colours = {"red": [220, 20, 20, 255], "blue": [20, 20, 220, 255]}
    parts = []
    for name in (first, "blue" if first == "red" else "red"):
        box = trimesh.creation.box(extents=(1, 1, 1))
        box.visual.vertex_colors = colours[name]
        parts.append(box)
    with ViewRenderer(parts, image_size=32, prepare=False) as r:
        img = r.render((0.0, -3.0, 0.0), (0.0, 1.0)).astype(int)
        assert r.lean
        assert [n.mesh for n in r._frames.order] == [n.mesh for n in r.mesh_nodes]
    centre = img[12:20, 12:20].reshape(-1, 3).mean(0)
    red, blue = centre[0], centre[2]
    assert (red > blue + 50) if first == "red" else (blue > red + 50)


def test_a_renderer_draws_the_same_from_another_thread():
    """The lean frames leave the context current in no thread (pyrender's EGL platform kept
    it current in the thread that drew last, so another thread could not draw)."""
    import threading

    parts, views = _views("small_house", 1)
    view = ViewSettings()
    with ViewRenderer(parts, **view.renderer_options()) as r:
        here = [r.render(p, d, pitch=view.pitch) for p, d in views]
        there = []
        worker = threading.Thread(
            target=lambda: there.extend(r.render(p, d, pitch=view.pitch) for p, d in views))
        worker.start()
        worker.join()
    assert len(there) == len(here)
    for a, b in zip(here, there, strict=True):
        np.testing.assert_array_equal(a, b)


def test_a_scene_it_cannot_draw_keeps_pyrenders_path(tmp_path):
    import pyrender
    import trimesh

    box = trimesh.creation.box(extents=(1, 1, 1))
    with ViewRenderer([box], image_size=32) as r:
        r.scene.add(pyrender.PointLight(intensity=1.0))  # the lean frames: directional only
        img = r.render((0.0, -3.0, 0.5), (0.0, 1.0))
        assert not r.lean and not r._frames.supported
    assert img.shape == (32, 32, 3)


def test_the_frustum_test_never_drops_a_box_a_view_shows():
    """Random boxes around random cameras: every box with a sampled point inside the view's
    frustum is kept, and boxes wholly behind the camera are dropped."""
    rng = np.random.default_rng(0)
    hfov, znear, zfar = 90.0, 0.05, 100.0
    t = math.tan(math.radians(hfov) / 2)
    dropped = 0
    for _ in range(40):
        pos = rng.uniform(-3, 3, 3)
        d = rng.normal(size=2)
        pose = camera_pose(pos, (d[0], d[1]), rng.uniform(-60, 30))
        lo = rng.uniform(-6, 6, (200, 3))
        hi = lo + rng.uniform(0.01, 2.0, (200, 3))
        keep = frustum_keep(lo, hi, pose, hfov, znear, zfar)
        pts = lo[:, None] + rng.random((200, 64, 3)) * (hi - lo)[:, None]
        cam = (pts - pose[:3, 3]) @ pose[:3, :3]
        x, y, ahead = cam[..., 0], cam[..., 1], -cam[..., 2]
        seen = ((ahead > znear) & (ahead < zfar) & (np.abs(x) < t * ahead)
                & (np.abs(y) < t * ahead)).any(1)
        assert keep[seen].all()
        dropped += (~keep).sum()
        behind = pos + 5 * pose[:3, 2]  # 5 m behind the camera, which looks down -z
        box = np.array([behind - 0.5]), np.array([behind + 0.5])
        assert not frustum_keep(*box, pose, hfov, znear, zfar)[0]
    assert dropped > 1000  # the test can drop, not only keep
