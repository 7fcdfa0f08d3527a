"""Load indoor scene meshes (GLB, glTF, OBJ, PLY) with trimesh, in metres, Z up.

The scene graph is flattened with its transforms; each part keeps its own visual
(textures, vertex or face colours) for rendering, and ``triangles`` gives all faces as
one (F, 3, 3) array in the world frame for slicing.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

MESH_SUFFIXES = (".glb", ".gltf", ".obj", ".ply")
#: Rotation taking a Y-up file (glTF's convention) to Z up: (x, y, z) -> (x, -z, y).
Y_UP_TO_Z_UP = np.array([[1, 0, 0, 0], [0, 0, -1, 0], [0, 1, 0, 0], [0, 0, 0, 1]], float)


#: The flat colour of a floor drawn under a mesh that has none (a pale warm grey).
FLOOR_RGB = (160, 150, 135)


def floor_part(bounds: np.ndarray, z: float, rgb: tuple[int, int, int] = FLOOR_RGB):
    """A rectangle at height ``z`` under the whole footprint of ``bounds`` ((2, 3): min and
    max corners), facing up, in flat colour: the floor of a mesh that has none, so that its
    views show floor where the mesh shows nothing (black)."""
    import trimesh

    (x0, y0), (x1, y1) = bounds[0, :2], bounds[1, :2]
    vertices = [[x0, y0, z], [x1, y0, z], [x1, y1, z], [x0, y1, z]]
    part = trimesh.Trimesh(vertices, [[0, 1, 2], [0, 2, 3]], process=False)  # normal +z
    part.visual.face_colors = [*rgb, 255]
    return part


class MeshFileError(ValueError):
    """A mesh file that cannot be used; the message names the file and the problem."""


@dataclass
class SceneMesh:
    """A flattened scene: ``parts`` are trimesh.Trimesh in the world frame, Z up."""

    path: str
    parts: list

    @property
    def triangles(self) -> np.ndarray:
        """(F, 3, 3) float64 vertex positions of every face."""
        return np.concatenate([p.triangles for p in self.parts])

    @property
    def bounds(self) -> np.ndarray:
        """[[xmin, ymin, zmin], [xmax, ymax, zmax]]."""
        lo = np.min([p.bounds[0] for p in self.parts], axis=0)
        hi = np.max([p.bounds[1] for p in self.parts], axis=0)
        return np.stack([lo, hi])


def load_mesh(path: str | Path, up: str = "z") -> SceneMesh:
    """Load a mesh file; ``up`` names the file's up axis ('z', the default for the
    project's meshes, or 'y' for glTF-convention files)."""
    import trimesh

    path = Path(path)
    if up not in ("z", "y"):
        raise MeshFileError(f"{path}: up axis must be 'z' or 'y', got '{up}'")
    if path.suffix.lower() not in MESH_SUFFIXES:
        raise MeshFileError(f"{path}: not a mesh file (expected one of {MESH_SUFFIXES})")
    if not path.is_file():
        raise MeshFileError(f"{path}: no such mesh file")
    if path.stat().st_size == 0:
        raise MeshFileError(f"{path}: mesh file is empty")
    try:
        scene = trimesh.load(str(path), force="scene")
    except Exception as e:  # trimesh raises many kinds on corrupt input
        raise MeshFileError(f"{path}: cannot read mesh: {type(e).__name__}: {e}") from e
    parts = []
    for node in scene.graph.nodes_geometry:
        transform, name = scene.graph[node]
        geom = scene.geometry[name]
        if not isinstance(geom, trimesh.Trimesh) or len(geom.faces) == 0:
            continue  # point clouds, lines and empty meshes have nothing to slice or draw
        part = geom.copy()
        part.apply_transform(transform)
        if up == "y":
            part.apply_transform(Y_UP_TO_Z_UP)
        parts.append(part)
    if not parts:
        raise MeshFileError(f"{path}: mesh has no triangles")
    return SceneMesh(str(path), parts)
