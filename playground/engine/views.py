"""Debug views: what a scene feeds a shader, per pixel, as pictures (``playground render --view``).

Each view is computed in float64 from the G-buffer — the rasteriser's own interpolated unit
normals and positions, the very points a per-pixel shader sees — and the scene's first light
and camera, so it shows the inputs whatever a submission does with them. Colours: vectors as
(x, y, z)·½ + ½ (so +x is red, +y green, +z blue); cosines through OpenImageIO's perceptual
"magma" map from −1 (black) to +1 (bright), 0 at its middle; discrete answers (which cube face,
which paraboloid half) as flat colours. Pixels the mesh does not cover are black.
"""
from __future__ import annotations

import numpy as np

from . import render
from .camera import normalize as _unit
from .images import colormap

# the six cube faces +X, −X, +Y, −Y, +Z, −Z (the README's order) and the two paraboloid halves
FACE_COLOURS = np.array([[1, .25, .25], [.5, 0, 0], [.25, 1, .25], [0, .5, 0], [.3, .3, 1],
                         [0, 0, .5]])
HALF_COLOURS = np.array([[1.0, 0.75, 0.2], [0.2, 0.5, 1.0]])       # front (r_z ≥ 0), back


def _vector(v):
    return np.clip(0.5 * v + 0.5, 0.0, 1.0)


def _cosine_colour(c):
    return colormap(0.5 * (np.clip(c, -1.0, 1.0) + 1.0))


def _inputs(scene) -> dict:
    s = render.setup(scene)
    g = render.gbuffer(scene, s)
    cov = g["coverage"]
    n = _unit(g["normal"])
    v = _unit(g["view"])
    light = s.lights[0].direction if s.lights else -s.camera.forward
    l = np.broadcast_to(_unit(np.asarray(light, dtype=np.float64)), n.shape)
    h = _unit(l + v)
    r = 2 * np.sum(n * v, -1, keepdims=True) * n - v
    return {"cov": cov, "n": n, "v": v, "l": l, "h": h, "r": r}


def _dot(a, b):
    return np.sum(a * b, -1)


def _face(r):
    """The cube face GL picks for r: the axis of its largest component, and its sign."""
    axis = np.argmax(np.abs(r), -1)
    negative = np.take_along_axis(r, axis[..., None], -1)[..., 0] < 0
    return FACE_COLOURS[2 * axis + negative]


VIEWS = {
    "normals": ("the unit normal n", lambda x: _vector(x["n"])),
    "view": ("the direction to the viewer v", lambda x: _vector(x["v"])),
    "n.l": ("cos α = n·l (the light's horizon at 0)",
            lambda x: _cosine_colour(_dot(x["n"], x["l"]))),
    "n.v": ("cos β = n·v (the silhouette at 0)", lambda x: _cosine_colour(_dot(x["n"], x["v"]))),
    "n.h": ("cos δ = n·h, h the half vector", lambda x: _cosine_colour(_dot(x["n"], x["h"]))),
    "h.l": ("cos θ = h·l (the Fresnel angle of a microfacet)",
            lambda x: _cosine_colour(_dot(x["h"], x["l"]))),
    "reflect": ("the mirror direction r = 2(n·v)n − v", lambda x: _vector(x["r"])),
    "cube-face": ("which cube face r looks up (+X, −X, +Y, −Y, +Z, −Z)",
                  lambda x: _face(x["r"])),
    "paraboloid-half": ("which paraboloid half r looks up (front r_z ≥ 0, back)",
                        lambda x: HALF_COLOURS[(x["r"][..., 2] < 0).astype(int)]),
}


def view(scene, name: str) -> np.ndarray:
    """Debug view ``name`` (a key of :data:`VIEWS`) of a scene: display-referred RGB in [0, 1],
    (H, W, 3), top row first; ValueError naming the views for an unknown name."""
    if name not in VIEWS:
        raise ValueError(f"no view {name!r}; the views are: {', '.join(VIEWS)}")
    x = _inputs(scene)
    img = np.asarray(VIEWS[name][1](x), dtype=np.float64)
    return np.where(x["cov"][..., None], img, 0.0)


# ---- pictures of a lesson's tables (for the lessons' own views) -------------------------------
def curve(values, width: int, height: int) -> np.ndarray:
    """A 1D table as a picture (height, width, 3): its entries left to right, each column filled
    from the bottom up to the entry's value over the table's largest (the maximum reaches the
    top; negative entries, which no lobe has, in red from the middle down)."""
    t = np.asarray(values, dtype=np.float64).ravel()
    col = t[np.minimum((np.arange(width) * len(t)) // width, len(t) - 1)]
    top = max(float(np.abs(col).max()), 1e-300)
    y = (np.arange(height)[::-1] + 0.5)[:, None] / height             # 0 at the bottom row
    img = np.zeros((height, width, 3))
    img[y < np.maximum(col, 0) / top] = (0.9, 0.9, 0.9)
    img[(y > 0.5 + col / (2 * top)) & (y < 0.5) & (col < 0)] = (0.9, 0.2, 0.2)
    return img


def table_image(table, width: int, height: int) -> np.ndarray:
    """A 2D table T[i, j] as a picture: i to the right, j upwards, values through the magma map
    on a log scale over four decades below the table's largest (bright), so that a peak (a
    small roughness's D) does not hide the rest; 0 and below black, NaN white."""
    t = np.asarray(table, dtype=np.float64)
    i = np.minimum((np.arange(width) * t.shape[0]) // width, t.shape[0] - 1)
    j = np.minimum((np.arange(height)[::-1] * t.shape[1]) // height, t.shape[1] - 1)
    a = t[i[None, :], j[:, None]]
    top = np.nanmax(np.abs(a)) if np.isfinite(a).any() else 1.0
    rel = np.where(a > 0, a, 1e-300) / max(top, 1e-300)
    return colormap(np.where(np.isnan(a), 1.0, np.clip(1 + np.log10(rel) / 4, 0.0, 1.0)))
