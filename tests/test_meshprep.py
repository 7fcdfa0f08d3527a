"""Mesh preparation for fast software rendering, checked against the unprepared scene."""

from __future__ import annotations

import numpy as np
import pytest


def textured_box(lo, hi, image, uv_scale=1.0):
    """A box textured with ``image``; ``uv_scale`` > 1 repeats the image over each face."""
    import trimesh
    from PIL import Image
    from trimesh.visual.material import PBRMaterial

    box = trimesh.creation.box(extents=np.subtract(hi, lo))
    box.apply_translation(np.add(lo, hi) / 2)
    box = box.subdivide()  # so that faces span more of the texture than one texel
    v = box.vertices - box.vertices.min(axis=0)
    v /= v.max(axis=0)
    uv = np.stack([v[:, 0] + v[:, 2], v[:, 1] + v[:, 2]], axis=1) / 2 * uv_scale
    box.visual = trimesh.visual.TextureVisuals(
        uv=uv, material=PBRMaterial(baseColorTexture=Image.fromarray(image),
                                    metallicFactor=0.0, roughnessFactor=0.7))
    return box


def checker(colour_a, colour_b, n=16, cells=4):
    idx = (np.arange(n) // (n // cells))
    mask = (idx[:, None] + idx[None, :]) % 2 == 0
    return np.where(mask[..., None], colour_a, colour_b).astype(np.uint8)


@pytest.fixture(scope="module")
def textured_scene():
    import trimesh

    parts = [textured_box((0, 0, -0.1), (3, 3, 0), checker((200, 180, 120), (90, 60, 40)), 3.0)]
    for lo, hi, colours in (((0, 0, 0), (0.1, 3, 2.5), ((240, 240, 240), (30, 90, 200))),
                            ((2.9, 0, 0), (3, 3, 2.5), ((250, 200, 0), (0, 120, 0))),
                            ((0, 0, 0), (3, 0.1, 2.5), ((120, 0, 120), (255, 255, 255))),
                            ((0, 2.9, 0), (3, 3, 2.5), ((10, 10, 10), (200, 100, 100)))):
        parts.append(textured_box(lo, hi, checker(*colours)))
    ball = trimesh.creation.icosphere(subdivisions=5, radius=0.3)
    ball.apply_translation((1.5, 1.5, 0.6))
    ball.visual.vertex_colors = [220, 40, 40, 255]
    return parts + [ball]


def views(parts, pitch=0.0, **settings):
    from renderers.offscreen import ViewRenderer
    from renderers.settings import COMPASS

    with ViewRenderer(parts, image_size=64, msaa=0, **settings) as r:
        return np.stack([r.render((x, y, 1.25), d, pitch=pitch).astype(float)
                         for x, y in ((0.8, 0.8), (2.2, 1.7)) for d in COMPASS])


def test_clustering_drops_sub_cell_detail_only(textured_scene):
    from renderers.meshprep import cluster_vertices

    ball, floor = textured_scene[-1], textured_scene[0]
    fewer = cluster_vertices(ball, 0.05)
    assert len(fewer.faces) < len(ball.faces) / 3
    # every new vertex is the mean of old ones in its cell: within a cell's diagonal
    dist = np.linalg.norm(fewer.vertices[:, None] - ball.vertices[None], axis=2).min(axis=1)
    assert dist.max() < 0.05 * np.sqrt(3)
    assert (fewer.visual.vertex_colors[:, :3] == [220, 40, 40]).all()
    # the floor's vertices are far apart: nothing merges, UVs stay
    same = cluster_vertices(floor, 0.05)
    assert len(same.faces) == len(floor.faces)
    np.testing.assert_allclose(same.visual.uv, floor.visual.uv)
    assert all(p.visual.kind == q.visual.kind
               for p, q in zip(textured_scene, [cluster_vertices(p, 0.05)
                                                for p in textured_scene], strict=True))


def test_atlas_renders_like_separate_textures(textured_scene):
    from renderers.meshprep import prepare_parts

    prepared = prepare_parts(textured_scene, cluster=0.0)
    assert len(prepared) == 2  # one coloured mesh, one textured mesh with an atlas
    assert sum(len(p.faces) for p in prepared) == sum(len(p.faces) for p in textured_scene)
    atlas = next(p for p in prepared if p.visual.kind == "texture")
    assert atlas.visual.uv.min() >= 0 and atlas.visual.uv.max() <= 1  # tiling baked in
    before = views(textured_scene, prepare=False, shading="pbr")
    after = views(textured_scene, cluster=0.0, shading="pbr")
    assert before.std() > 20  # the views show the checkers
    diff = np.abs(after - before).mean(axis=(1, 2, 3))
    assert diff.max() < 2.0, diff  # grey levels per pixel, out of 255


def test_diffuse_shading_matches_its_formula(textured_scene):
    """A wall facing the camera under the headlight: texel x (ambient + Lambert)^(1/2.2)."""
    from renderers.offscreen import ViewRenderer

    texel = np.array([180, 120, 60])
    wall = textured_box((-2, 1.0, -2), (2, 1.1, 2), np.full((8, 8, 3), texel, np.uint8))
    ambient, light = 0.45, 2.0
    with ViewRenderer([wall], image_size=32, msaa=0, ambient=ambient, light=light) as r:
        centre = r.render((0.0, 0.0, 0.0), (0.0, 1.0))[12:20, 12:20].reshape(-1, 3)
    gain = (ambient + (1 - 0.04) / np.pi * light) ** (1 / 2.2)
    np.testing.assert_allclose(centre, np.broadcast_to(np.clip(texel * gain, 0, 255),
                                                       centre.shape), atol=2)


def test_diffuse_near_pbr_and_clustered_near_exact(textured_scene):
    pbr = views(textured_scene, cluster=0.0, shading="pbr")
    diffuse = views(textured_scene, cluster=0.0)
    clustered = views(textured_scene, cluster=0.02)
    assert np.abs(diffuse - pbr).mean() < 15.0  # pbr adds highlights, nothing else
    assert np.abs(clustered - diffuse).mean() < 1.0
    assert (diffuse.reshape(len(diffuse), -1).std(axis=1) > 10).all()  # none blank


def test_bad_settings_are_refused(textured_scene):
    from renderers.meshprep import prepare_parts
    from renderers.offscreen import RendererError, ViewRenderer

    with pytest.raises(RendererError, match="shading"):
        ViewRenderer(textured_scene, shading="phong")
    with pytest.raises(RendererError, match="msaa"):
        ViewRenderer(textured_scene, msaa=3)
    with pytest.raises(ValueError, match="cluster"):
        prepare_parts(textured_scene, cluster=-1)


def test_contact_sheet_with_baseline_rows(tmp_path, capsys):
    from conftest import MESHES
    from PIL import Image

    from renderers import sheet

    mesh = MESHES / "simple_room"
    mesh = next(iter(sorted(mesh.glob("*.glb"))), None)
    if mesh is None:
        pytest.skip("bundled test meshes not found")
    out = tmp_path / "sheet.png"
    assert sheet.main([str(mesh), "--out", str(out), "--cells", "2", "--image-size", "32",
                       "--compare"]) == 0
    img = np.asarray(Image.open(out))
    assert img.shape == (4 * 32, 4 * 32, 3)
    diff = float(capsys.readouterr().out.split("baseline: ")[1].split()[0])
    assert 0 < diff < 20  # the same scene, drawn a little differently
    rows = img.reshape(4, 32, 4 * 32, 3).astype(float)
    assert np.abs(rows[0] - rows[2]).mean() > 1  # two different cells


def test_osmesa_compiles_each_program_once():
    """pyrender's cache missed on OSMesa every frame (a shader compile per primitive per
    view); ours keeps them. Checked in a subprocess, as a process holds one GL platform."""
    from conftest import run_osmesa

    code = ("import trimesh\n"
            "from renderers.offscreen import ViewRenderer, select_gl\n"
            "select_gl('osmesa')\n"
            "box = trimesh.creation.box()\n"
            "box.visual.vertex_colors = [200, 100, 50, 255]\n"
            "for keep in (True, False):\n"
            "    with ViewRenderer([box], 16, prepare=False, shading='pbr',\n"
            "                      keep_programs=keep, lean=False) as r:\n"
            "        for _ in range(4):\n"
            "            r.render((0, -3, 0), (0, 1))\n"
            "        print(len(r.renderer._renderer._program_cache._program_cache))\n")
    ours, stock = (int(x) for x in run_osmesa(code, timeout=120).split())
    assert ours == 1
    assert stock == 4  # what the fix is for (fails if pyrender or PyOpenGL change)


def test_textures_repeated_too_often_for_the_atlas_keep_their_detail():
    """A floor whose image repeats 100 times a side would be squeezed to 10 px a repeat in
    the atlas, a flat colour from the camera (the Open-RMF airport's floors: 4.7 px); such a
    part keeps its own image and the GL repeats it, so it renders as without preparation."""
    from renderers.meshprep import MIN_TILE_PX, prepare_parts

    floor = textured_box((-5, -5, -0.1), (5, 5, 0), checker((230, 230, 230), (20, 20, 20),
                                                            n=64, cells=4), 100.0)
    wall = textured_box((-5, 3, 0), (5, 3.1, 2.5), checker((200, 0, 0), (0, 0, 200)))
    parts = [floor, wall]
    prepared = prepare_parts(parts, cluster=0.0)
    assert 1024 / (100 * 64) * 64 < MIN_TILE_PX
    assert any(p.visual.uv.max() > 50 for p in prepared)  # the floor kept its repeats
    before = views(parts, prepare=False, pitch=-30.0)
    after = views(parts, cluster=0.0, pitch=-30.0)
    floor_rows = before[:, 40:]  # the lower part of the pitched views: floor only
    assert floor_rows.std() > 20  # the checkers are visible there
    assert np.abs(after[:, 40:] - floor_rows).mean() < 2.0
