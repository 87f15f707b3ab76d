"""Meshes as plain arrays: positions, unit normals, UVs (all float64, (N, k)) and triangles (M, 3).

The built-in shapes are generated parametrically so that their normals are exact (a shading lesson
should not teach the error of averaged normals); files are loaded with trimesh, imported only then,
because importing trimesh costs about a second.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np


@dataclass
class Mesh:
    positions: np.ndarray
    normals: np.ndarray
    uvs: np.ndarray
    faces: np.ndarray
    # a closed surface, wound counter-clockwise seen from outside: a viewer outside it sees none
    # of its back faces, which a pass may then cull (SceneSetup.cull)
    closed: bool = False

    def attributes(self) -> dict:
        return {"a_position": self.positions, "a_normal": self.normals, "a_uv": self.uvs}

    def to_trimesh(self):
        import trimesh
        return trimesh.Trimesh(self.positions, self.faces, vertex_normals=self.normals,
                               process=False)


def _grid_faces(nu: int, nv: int) -> np.ndarray:
    # (nu+1) x (nv+1) vertex grid, counter-clockwise seen from outside
    i, j = np.meshgrid(np.arange(nu), np.arange(nv), indexing="ij")
    a = (i * (nv + 1) + j).ravel()
    b, c, d = a + (nv + 1), a + (nv + 2), a + 1
    return np.concatenate([np.stack([a, b, c], 1), np.stack([a, c, d], 1)]).astype(np.uint32)


def sphere(radius: float = 1.0, segments: int = 64, rings: int = 32) -> Mesh:
    """UV sphere around the origin, poles on ±y; u runs with longitude, v from south to north."""
    u = np.linspace(0.0, 1.0, segments + 1)
    v = np.linspace(0.0, 1.0, rings + 1)
    uu, vv = np.meshgrid(u, v, indexing="ij")
    phi, theta = 2 * np.pi * uu, np.pi * (1.0 - vv)          # theta: polar angle from +y
    n = np.stack([np.sin(theta) * np.sin(phi), np.cos(theta), np.sin(theta) * np.cos(phi)], -1)
    n = n.reshape(-1, 3)
    uv = np.stack([uu, vv], -1).reshape(-1, 2)
    # a negative radius turns it inside out: its faces then wind clockwise seen from outside
    return Mesh(radius * n, n, uv, _grid_faces(segments, rings), closed=radius > 0)


def torus(major_radius: float = 1.0, minor_radius: float = 0.4, segments: int = 64,
          sides: int = 32) -> Mesh:
    """Torus around the y axis (it lies in the xz plane)."""
    u = np.linspace(0.0, 1.0, segments + 1)
    v = np.linspace(0.0, 1.0, sides + 1)
    uu, vv = np.meshgrid(u, v, indexing="ij")
    phi, psi = 2 * np.pi * uu, 2 * np.pi * vv
    ring = np.stack([np.sin(phi), np.zeros_like(phi), np.cos(phi)], -1)
    n = np.cos(psi)[..., None] * ring + np.sin(psi)[..., None] * np.array([0.0, 1.0, 0.0])
    p = major_radius * ring + minor_radius * n
    return Mesh(p.reshape(-1, 3), n.reshape(-1, 3), np.stack([uu, vv], -1).reshape(-1, 2),
                _grid_faces(segments, sides), closed=major_radius > 0 and minor_radius > 0)


def quad(width: float = 2.0, height: float = 2.0) -> Mesh:
    """Rectangle in the xy plane facing +z, centred on the origin."""
    x, y = width / 2, height / 2
    p = np.array([[-x, -y, 0], [x, -y, 0], [x, y, 0], [-x, y, 0]], dtype=np.float64)
    n = np.tile([0.0, 0.0, 1.0], (4, 1))
    uv = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], dtype=np.float64)
    return Mesh(p, n, uv, np.array([[0, 1, 2], [0, 2, 3]], dtype=np.uint32))


def load(path) -> Mesh:
    """A mesh file (OBJ, PLY, GLB, STL …) through trimesh, with smooth vertex normals."""
    import trimesh
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"mesh file {path} does not exist")
    tm = trimesh.load(path, force="mesh", process=True)
    uv = getattr(tm.visual, "uv", None)
    uv = np.zeros((len(tm.vertices), 2)) if uv is None else np.asarray(uv, dtype=np.float64)
    # closed where trimesh finds a watertight, consistently wound surface of positive volume
    return Mesh(np.asarray(tm.vertices, dtype=np.float64), np.asarray(tm.vertex_normals),
                uv, np.asarray(tm.faces, dtype=np.uint32), closed=bool(tm.is_volume))


BUILDERS = {"sphere": sphere, "torus": torus, "quad": quad}


def instances(mesh: Mesh, offsets) -> Mesh:
    """One mesh made of copies of ``mesh`` moved by each offset (K, 3): several objects in one
    draw call, as a scene's ``[mesh] instances = [[x, y, z], ...]`` asks."""
    off = np.asarray(offsets, dtype=np.float64).reshape(-1, 3)
    n = len(mesh.positions)
    faces = np.concatenate([mesh.faces + np.uint32(k * n) for k in range(len(off))])
    return Mesh(np.concatenate([mesh.positions + o for o in off]), np.tile(mesh.normals, (len(off), 1)),
                np.tile(mesh.uvs, (len(off), 1)), faces.astype(np.uint32), closed=mesh.closed)


def build(spec: dict, base_dir: Path | None = None) -> Mesh:
    """A mesh from a scene's ``[mesh]`` table; ``instances`` (optional) places copies of it."""
    spec = dict(spec)
    kind = spec.pop("kind", None)
    offsets = spec.pop("instances", None)
    spec.pop("normals", None)                  # a sphere's per-pixel normals: render.setup
    if kind == "file":
        path = Path(spec["path"])
        mesh = load(path if path.is_absolute() or base_dir is None else base_dir / path)
    elif kind not in BUILDERS:
        raise ValueError(f"[mesh] kind must be one of {sorted(BUILDERS) + ['file']}, got {kind!r}")
    else:
        mesh = BUILDERS[kind](**spec)
    return mesh if offsets is None else instances(mesh, offsets)
