"""Lesson normal-maps, the calls: which of the student's functions to call, with which inputs.
Runs in the student's sandboxed process, loaded on its own, so it holds inputs only, never the
truth.

Inputs: the procedural wallpaper height field every scene's map is made from, each scene's mesh
(with its UVs as the scene's [map] uv_scale tiles or mirrors them), and probes that no scene
contains — a quad whose UVs are mirrored on one half (handedness −1 beside +1) and sheared (UV
axes not orthogonal on the surface), and a non-square height field at a strength no scene uses.
"""
from __future__ import annotations

import functools

import numpy as np

from playground.engine.scenesetup import setup

WALLPAPER_SIZE = 128
PROBE_HEIGHT_SHAPE = (48, 80)            # rows, columns: neither square nor a power of two
PROBE_STRENGTH = 3.7


def wallpaper(size: int = WALLPAPER_SIZE, scale=(1.0, 1.0)) -> np.ndarray:
    """The playground's procedural wallpaper height field, (size, size) in [0, 1], top row first
    and periodic in both directions: a lattice of rounded diamonds over raised stripes with smooth
    edges and a fine ripple, so that its normals lean every way and change at several scales.
    Made once a process (every scene and check asks for it): each caller gets its own copy."""
    return _wallpaper(int(size)).copy()


@functools.lru_cache(maxsize=4)
def _wallpaper(size: int) -> np.ndarray:
    v, u = np.meshgrid((np.arange(size)[::-1] + 0.5) / size, (np.arange(size) + 0.5) / size,
                       indexing="ij")
    a, b = 2 * np.pi * 4 * (u + v), 2 * np.pi * 4 * (u - v)
    diamonds = np.clip(1.6 * (np.cos(a) * np.cos(b) + 1) / 2 - 0.3, 0.0, 1.0) ** 2
    ramp = np.clip((np.sin(2 * np.pi * 8 * u) - 0.3) / 0.5, 0.0, 1.0)
    stripes = 0.25 * ramp * ramp * (3 - 2 * ramp)          # smooth edges: the relief converges
    ripple = 0.08 * np.sin(2 * np.pi * 24 * v + 3 * np.sin(2 * np.pi * 2 * u))
    h = 0.7 * diamonds + stripes + ripple
    return (h - h.min()) / (h.max() - h.min())


def probe_height() -> np.ndarray:
    """A smooth periodic height field of PROBE_HEIGHT_SHAPE with slopes in both axes."""
    rows, cols = PROBE_HEIGHT_SHAPE
    v, u = np.meshgrid((np.arange(rows)[::-1] + 0.5) / rows, (np.arange(cols) + 0.5) / cols,
                       indexing="ij")
    return (0.5 + 0.3 * np.sin(2 * np.pi * (2 * u + v)) + 0.15 * np.cos(2 * np.pi * 3 * v)
            + 0.05 * np.sin(2 * np.pi * 5 * u))


def probe_mesh():
    """(positions, normals, uvs, faces) of a gently waved sheet facing +z in two 3 × 4 grids side
    by side: the left one's u mirrored (handedness −1, its own vertices along the mirror seam, as
    a mirrored mesh has), UVs sheared and scaled unevenly, and vertex normals that lean away from
    the surface's (as smoothed or artist-made ones do), so dP/du is not across n."""
    parts, offset = [], 0
    for side in (-1.0, 1.0):
        x, y = np.meshgrid(np.linspace(0, side, 4), np.linspace(-0.7, 0.7, 5), indexing="ij")
        p = np.stack([x, y, 0.1 * np.sin(2 * x) * np.cos(y)], -1).reshape(-1, 3)
        n = np.stack([-0.2 * np.cos(2 * x) * np.cos(y) + 0.25,
                      0.1 * np.sin(2 * x) * np.sin(y) - 0.15, np.ones_like(x)], -1).reshape(-1, 3)
        uv = np.stack([0.8 * np.abs(x) + 0.25 * y, 1.7 * y + 0.1 * x], -1).reshape(-1, 2)
        i, j = np.meshgrid(np.arange(3), np.arange(4), indexing="ij")
        a = (i * 5 + j).ravel()
        f = np.concatenate([np.stack([a, a + 5, a + 6], 1), np.stack([a, a + 6, a + 1], 1)])
        if side < 0:
            f = f[:, ::-1]                       # counter-clockwise seen from +z on both halves
        parts.append((p, n / np.linalg.norm(n, axis=1, keepdims=True), uv, f + offset))
        offset += len(p)
    return tuple(np.concatenate(a) for a in zip(*parts))


def uv_scale(scene) -> tuple[float, float]:
    return tuple(float(x) for x in scene.extra.get("map", {}).get("uv_scale", (1.0, 1.0)))


def drawn_uv_scale(scene) -> tuple[float, float]:
    """The scale the shader applies to the mesh's UVs: [map] uv_scale, except for an
    object-space map, which covers its object once (the scale is baked into the map)."""
    return (1.0, 1.0) if scene.extra.get("map", {}).get("source") == "object" \
        else uv_scale(scene)


def mesh_arrays(scene):
    """(positions, normals, uvs, faces) of the scene's mesh, its UVs scaled as the scene draws
    them (a negative scale mirrors)."""
    m = setup(scene).mesh
    return (m.positions.copy(), m.normals.copy(), m.uvs * np.asarray(drawn_uv_scale(scene)),
            m.faces.astype(np.int64))


def strength(scene) -> float:
    return float(scene.extra.get("map", {}).get("strength", 4.0))


def uses_student_bump(scene) -> bool:
    return scene.extra.get("map", {}).get("source", "wallpaper") == "student_bump"


_asked: set = set()


def compute(student, scene, call):
    if "probe" not in _asked:
        _asked.add("probe")
        call("probe/tangents", "normalmap", "tangent_frames", *probe_mesh())
        call("probe/bump", "normalmap", "height_to_normals", probe_height(), PROBE_STRENGTH)
    key = f"{scene.name}/tangents"
    if key not in _asked:
        _asked.add(key)
        call(key, "normalmap", "tangent_frames", *mesh_arrays(scene))
    if uses_student_bump(scene):
        key = f"bump/{strength(scene):g}"
        if key not in _asked:
            _asked.add(key)
            call(key, "normalmap", "height_to_normals", wallpaper(), strength(scene))
