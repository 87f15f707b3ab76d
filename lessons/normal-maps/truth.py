"""Lesson normal-maps, the truth: tangent frames, normals from a height field, the per-pixel
normal from a map, the scenes' maps and the pixel-texture tables in float64, and the mistakes
students make, each modelled so that a hint can name the one a wrong result looks like. No GL.

Tangent space: x along +u (the tangent T = dP/du made across n), y along +v (the bitangent,
B = w·(n × T), w = −1 where the UVs are mirrored), z along n. Maps are stored encoded,
c = (n + 1)/2, and decoded c·2 − 1.
"""
from __future__ import annotations

import hashlib

import numpy as np

from playground.checking.answers import recorded
from playground.optics import brdf


def _unit(a):
    a = np.asarray(a, dtype=np.float64)
    return a / np.maximum(np.linalg.norm(a, axis=-1, keepdims=True), 1e-300)


def _face_frames(positions, uvs, faces):
    """Per face dP/du and dP/dv (zero for a face without UV area)."""
    p = [np.asarray(positions, float)[faces[:, k]] for k in range(3)]
    w = [np.asarray(uvs, float)[faces[:, k]] for k in range(3)]
    e1, e2, d1, d2 = p[1] - p[0], p[2] - p[0], w[1] - w[0], w[2] - w[0]
    r = d1[:, 0] * d2[:, 1] - d2[:, 0] * d1[:, 1]
    inv = np.where(np.abs(r) > 1e-12, 1.0 / np.where(np.abs(r) > 1e-12, r, 1.0), 0.0)[:, None]
    return (e1 * d2[:, 1:] - e2 * d1[:, 1:]) * inv, (e2 * d1[:, :1] - e1 * d2[:, :1]) * inv


_ACCUMULATED: dict = {}           # mesh digest -> its sums: a check asks twice a mesh


def _accumulated(positions, normals, uvs, faces):
    """Per vertex: the unit normal, Σ dP/du and Σ dP/dv over its faces, and the sums of their
    lengths; read-only, shared."""
    arrays = [np.ascontiguousarray(positions, dtype=np.float64),
              np.ascontiguousarray(normals, dtype=np.float64),
              np.ascontiguousarray(uvs, dtype=np.float64),
              np.ascontiguousarray(faces, dtype=np.int64)]
    key = hashlib.sha1(b"".join(a.tobytes() + str(a.shape).encode() for a in arrays)).digest()
    if key not in _ACCUMULATED:
        positions, normals, uvs, faces = arrays
        tf, bf = _face_frames(positions, uvs, faces)
        per_face = np.concatenate([tf, bf, np.linalg.norm(tf, axis=1)[:, None],
                                   np.linalg.norm(bf, axis=1)[:, None]], axis=1)
        # every face's values onto its three corners: a bincount per column (np.add.at, 10×
        # slower, had been most of the lesson's numeric checks)
        corner, n = faces.T.ravel(), len(positions)
        sums = np.stack([np.bincount(corner, weights=np.tile(per_face[:, j], 3), minlength=n)
                         for j in range(per_face.shape[1])], axis=1)
        out = (_unit(normals), sums[:, 0:3], sums[:, 3:6], sums[:, 6:8])
        for a in out:
            a.setflags(write=False)
        if len(_ACCUMULATED) >= 16:
            _ACCUMULATED.pop(next(iter(_ACCUMULATED)))
        _ACCUMULATED[key] = out
    return _ACCUMULATED[key]


def _frames(n, t, b, orthogonalise=True):
    """(N, 4) unit tangents (across n unless told not to) and handedness from summed dP/du, dP/dv;
    where there is no tangent, any direction across n."""
    t = t - np.sum(t * n, -1, keepdims=True) * n if orthogonalise else t
    t = _unit(np.where(np.linalg.norm(t, axis=-1, keepdims=True) > 1e-12, t,
                       np.cross(n, [0.3, 0.5, 0.8])))
    w = np.where(np.sum(np.cross(n, t) * b, -1) < 0, -1.0, 1.0)
    return np.concatenate([t, w[:, None]], axis=1)


@recorded
def tangent_truth(positions, normals, uvs, faces):
    """(N, 4): per vertex the unit tangent across n (dP/du summed over the vertex's faces, then
    Gram–Schmidt) and the handedness w = sign((n × T)·B)."""
    n, t, b, _ = _accumulated(positions, normals, uvs, faces)
    return _frames(n, t, b)


@recorded
def tangent_defined(positions, normals, uvs, faces):
    """(N,) bool: where the tangent frame is well defined — its faces' dP/du agree (the sum
    keeps at least half their length across n) and so do their dP/dv along n × T; not at a pole
    or where only faces without UV area meet, where any tangent across n is right."""
    n, t, b, size = _accumulated(positions, normals, uvs, faces)
    across = t - np.sum(t * n, -1, keepdims=True) * n
    side = np.abs(np.sum(np.cross(n, _unit(across)) * b, -1))
    # and not where the faces' dP/du vanish (a pole's): 1e-6 of the mesh's typical length
    # (the mean: np.median's first call imports numpy.ma, 15 ms of a check)
    floor = 1e-6 * np.mean(size, axis=0)
    return (np.linalg.norm(across, axis=-1) > 0.5 * np.maximum(size[:, 0], floor[0])) & \
        (side > 0.5 * np.maximum(size[:, 1], floor[1]))


@recorded(missing=dict)
def tangent_mistakes(positions, normals, uvs, faces) -> dict:
    n, t, b, _ = _accumulated(positions, normals, uvs, faces)
    good = _frames(n, t, b)
    return {
        "your tangent is not made across the normal: subtract its part along n (Gram–Schmidt, "
        "t − (n·t) n) before normalising, or the tangent frame is skewed.":
            _frames(n, t, b, orthogonalise=False),
        "your handedness w is always +1: where the UVs are mirrored, dP/dv points against n × T, "
        "and w = -1 (w = sign((n × T)·B)).":
            np.concatenate([good[:, :3], np.ones((len(good), 1))], axis=1),
        "your w has the wrong sign: w = +1 where (n × T)·B > 0 (the bitangent dP/dv on the side "
        "of n × T), -1 where the UVs are mirrored.":
            np.concatenate([good[:, :3], -good[:, 3:]], axis=1),
        "your tangent follows v, not u: T = dP/du, the direction in which u grows; dP/dv is the "
        "bitangent.": _frames(n, b, t),
    }


# ---- normals from a height field -----------------------------------------------------------------
def _bump(height, strength, mistake=None):
    h = np.asarray(height, dtype=np.float64)
    du = (np.roll(h, -1, axis=1) - np.roll(h, 1, axis=1)) / 2
    dv = (np.roll(h, 1, axis=0) - np.roll(h, -1, axis=0)) / 2
    if mistake == "forward":
        du, dv = np.roll(h, -1, axis=1) - h, h - np.roll(h, -1, axis=0)
    if mistake == "rows_as_v":
        dv = -dv
    if mistake == "swapped":
        du, dv = (np.roll(h, 1, axis=0) - np.roll(h, -1, axis=0)) / 2, \
            (np.roll(h, -1, axis=1) - np.roll(h, 1, axis=1)) / 2
    s = 1.0 if mistake == "strength_ignored" else float(strength)
    sign = -1.0 if mistake == "sign" else 1.0
    n = np.stack([-sign * s * du, -sign * s * dv, np.ones_like(h)], axis=-1)
    return n if mistake == "unnormalised" else _unit(n)


@recorded
def bump_truth(height, strength):
    """(H, W, 3) unit tangent-space normals of a height field: n ∝ (−s ∂h/∂u, −s ∂h/∂v, 1) with
    central differences per texel, wrapping; columns run with +u, rows run down, against +v."""
    return _bump(height, strength)


@recorded(missing=dict)
def bump_mistakes(height, strength) -> dict:
    return {
        "your normals lean towards the slope's top: a surface that rises towards +u leans its "
        "normal towards -u, n ∝ (-s ∂h/∂u, -s ∂h/∂v, 1).": _bump(height, strength, "sign"),
        "your ∂h/∂v has the wrong sign: the image's rows run down, v runs up, so ∂h/∂v is the row "
        "above minus the row below.": _bump(height, strength, "rows_as_v"),
        "your u and v are swapped: columns (axis 1) run with u, rows (axis 0) with v.":
            _bump(height, strength, "swapped"),
        "your normals ignore `strength`: it scales the height differences, "
        "n ∝ (-s ∂h/∂u, -s ∂h/∂v, 1).": _bump(height, strength, "strength_ignored"),
        "your normals are not unit length: normalise (-s ∂h/∂u, -s ∂h/∂v, 1).":
            _bump(height, strength, "unnormalised"),
        "you take one-sided differences (h[i+1] - h[i]): they belong half a texel away; use "
        "central ones, (h[i+1] - h[i-1]) / 2.": _bump(height, strength, "forward"),
    }


# ---- the per-pixel normal from a map -------------------------------------------------------------
@recorded
def map_normal_truth(n, t, c, object_space, mistake=None):
    """(K, 3): the unit normal map_normal() returns for geometric normals n (any length),
    tangents t (K, 4), the filtered encoded texel c (K, 3) and the map's kind; the geometric
    normal where the decoded texel has no direction (|m|² < 1e-6). ``mistake`` models one."""
    n = _unit(n)
    c = np.asarray(c, dtype=np.float64)
    if mistake == "srgb":
        c = c ** 2.2
    m = c if mistake == "no_decode" else c * 2 - 1
    if mistake == "y_flipped":
        m = m * [1.0, -1.0, 1.0]
    zero = np.sum(m * m, -1) < 1e-6
    mu = m if mistake == "no_renormalise" else m / np.where(zero, 1.0,
                                                          np.linalg.norm(m, axis=-1))[:, None]
    if (object_space and mistake != "object_ignored") or mistake == "always_object":
        out = mu
    else:
        tt = np.asarray(t, dtype=np.float64)
        raw = tt[:, :3]
        T = _unit(raw) if mistake == "not_orthogonalised" else \
            _unit(raw - np.sum(raw * n, -1, keepdims=True) * n)
        w = 1.0 if mistake == "handedness_ignored" else tt[:, 3:]
        B = w * np.cross(n, T)
        if mistake == "tb_swapped":
            T, B = B, T
        if mistake == "transposed":
            out = np.stack([np.sum(T * mu, -1), np.sum(B * mu, -1), np.sum(n * mu, -1)], -1)
        else:
            out = mu[:, :1] * T + mu[:, 1:2] * B + mu[:, 2:] * n
        if mistake != "no_renormalise":
            out = _unit(out)
    return np.where(zero[:, None], n, out)


MAP_NORMAL_MISTAKES = {
    "no_renormalise": "your normal is not unit length where the map is filtered: bilinear "
                      "filtering averages texels, so normalise the decoded vector (and the "
                      "result).",
    "y_flipped": "your y is flipped: the map's y points along +v (OpenGL's convention; a DirectX "
                 "map is converted when it is loaded).",
    "not_orthogonalised": "your tangent is not made across n: the interpolated tangent leans, "
                          "so use normalize(t - dot(n, t) n) (Gram–Schmidt).",
    "handedness_ignored": "you ignore the handedness t.w: B = t.w · cross(n, T), which is "
                          "-cross(n, T) where the UVs are mirrored.",
    "srgb": "your texel is gamma-decoded: a normal map holds data, not colour; decode it as "
            "c·2 - 1, never through sRGB.",
    "object_ignored": "you treat an object-space map as tangent-space: where u_object_space is 1 "
                      "the decoded normal already is the object's (and world's) normal.",
    "always_object": "you use the decoded texel as the normal: in a tangent-space map it is "
                     "(x along T, y along B, z along n), so the normal is x·T + y·B + z·n.",
    "no_decode": "your texel is not decoded: the map stores (n + 1)/2, so n = c·2 - 1.",
    "transposed": "you transform the wrong way: (dot(T, m), dot(B, m), dot(n, m)) takes a world "
                  "vector into tangent space; the map's normal goes out of it, x·T + y·B + z·n.",
    "tb_swapped": "your T and B are swapped: x goes along the tangent t, y along the bitangent.",
}


# ---- the scenes' maps and tables -----------------------------------------------------------------
@recorded
def object_map(kind, tangent_map):
    """An object-space map of the playground's UV sphere, torus or quad (``kind``) made from a
    tangent-space one (H, W, 3) top row first: each texel's normal turned out of that shape's own
    analytic frame at the texel's (u, v) — T along dP/du, B = n × T along dP/dv (handedness +1),
    n outwards — and encoded as (n + 1)/2. Only the frame's directions matter, not the sizes."""
    m = np.asarray(tangent_map, dtype=np.float64)
    rows, cols = m.shape[:2]
    v, u = np.meshgrid((np.arange(rows)[::-1] + 0.5) / rows, (np.arange(cols) + 0.5) / cols,
                       indexing="ij")
    phi = 2 * np.pi * u
    zero, one = np.zeros_like(u), np.ones_like(u)
    if kind == "quad":                                # the xy plane facing +z
        n, t = np.stack([zero, zero, one], -1), np.stack([one, zero, zero], -1)
    else:
        t = np.stack([np.cos(phi), zero, -np.sin(phi)], -1)     # dP/dφ of both shapes
        if kind == "sphere":                          # poles on ±y, θ from +y
            theta = np.pi * (1 - v)
            n = np.stack([np.sin(theta) * np.sin(phi), np.cos(theta),
                          np.sin(theta) * np.cos(phi)], -1)
        elif kind == "torus":                         # around the y axis, ψ = 2πv
            psi = 2 * np.pi * v
            ring = np.stack([np.sin(phi), zero, np.cos(phi)], -1)
            n = np.cos(psi)[..., None] * ring + np.sin(psi)[..., None] * np.array([0, 1.0, 0])
        else:
            raise ValueError(f"an object-space map is made for a sphere, torus or quad, not {kind!r}")
    b = np.cross(n, t)
    out = _unit(m[..., :1] * t + m[..., 1:2] * b + m[..., 2:] * n)
    return (out + 1) / 2


def _grid(size):
    return np.linspace(-1.0, 1.0, int(size))


@recorded
def pixel_tables(material, light, light_color, view, size):
    """The pixel-texture tables of a scene (a directional light, a distant viewer):
    A(n·l, n·v) (size, size, 3), C(n·l, n·v) (size, size, 3) and B(n·h) (size, 3), so that
    A + C·B at a normal's cosines is its radiance: for Phong A holds all of it (r·v =
    2 (n·l)(n·v) − l·v) and B = 1, C = 0; for Torrance–Sparrow A the ambient and diffuse terms,
    C = k_s·T2(n·l, n·v) and B = T1(h·l, n·h), h·l fixed. Rows index n·l, columns n·v."""
    m = material
    l, v = _unit(light), _unit(view)
    h = _unit(l + v)
    ca, cb = np.meshgrid(_grid(size), _grid(size), indexing="ij")
    g = lambda k: np.asarray(m.get(k, (0, 0, 0)), dtype=np.float64)   # noqa: E731
    lc = np.asarray(light_color, dtype=np.float64)
    diffuse = g("ambient") + lc * g("diffuse") * np.maximum(ca, 0)[..., None]
    if m.get("model", "phong") == "phong":
        rv = 2 * ca * cb - float(l @ v)
        spec = np.where(ca > 0, np.maximum(rv, 0) ** float(m["exponent"]), 0.0)
        return (diffuse + lc * g("specular") * spec[..., None], np.zeros_like(diffuse),
                np.ones((int(size), 3)))
    rough, eta = float(m["roughness"]), float(m.get("eta", 1.5))
    c = lc * g("specular") * brdf.t2(ca, cb, rough)[..., None]
    b = brdf.t1(np.full(int(size), float(h @ l)), np.maximum(_grid(size), 0.0), rough, eta)
    return diffuse, c, np.repeat(b[:, None], 3, axis=1)


@recorded
def radiance_truth(material, light, light_color, normals, view):
    """(K, 3) float64 radiance at unit normals under the scene's light and distant viewer, from
    the model itself (no table): the benchmark's and the tests' truth."""
    m, n = material, _unit(normals)
    l, v = _unit(light), _unit(view)
    g = lambda k: np.asarray(m.get(k, (0, 0, 0)), dtype=np.float64)   # noqa: E731
    lc = np.asarray(light_color, dtype=np.float64)
    ca = n @ l
    out = g("ambient") + lc * g("diffuse") * np.maximum(ca, 0)[:, None]
    if m.get("model", "phong") == "phong":
        rv = np.sum((2 * ca[:, None] * n - l) * v, -1)
        spec = np.where(ca > 0, np.maximum(rv, 0) ** float(m["exponent"]), 0.0)
    else:
        spec = brdf.torrance_sparrow(n, np.broadcast_to(l, n.shape), np.broadcast_to(v, n.shape),
                                     float(m["roughness"]), float(m.get("eta", 1.5)))
    return out + lc * g("specular") * spec[:, None]
