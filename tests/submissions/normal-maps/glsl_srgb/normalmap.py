"""Normal maps: reference solution."""
import numpy as np


def tangent_frames(positions, normals, uvs, faces):
    p0, p1, p2 = (positions[faces[:, k]] for k in range(3))
    w0, w1, w2 = (uvs[faces[:, k]] for k in range(3))
    e1, e2 = p1 - p0, p2 - p0
    d1, d2 = w1 - w0, w2 - w0
    r = d1[:, 0] * d2[:, 1] - d2[:, 0] * d1[:, 1]
    ok = np.abs(r) > 1e-12                       # a face without UV area has no tangent
    inv = np.where(ok, 1.0 / np.where(ok, r, 1.0), 0.0)[:, None]
    t_face = (e1 * d2[:, 1:] - e2 * d1[:, 1:]) * inv          # dP/du
    b_face = (e2 * d1[:, :1] - e1 * d2[:, :1]) * inv          # dP/dv
    t = np.zeros_like(positions)
    b = np.zeros_like(positions)
    for k in range(3):
        np.add.at(t, faces[:, k], t_face)
        np.add.at(b, faces[:, k], b_face)
    n = normals / np.linalg.norm(normals, axis=1, keepdims=True)
    t = t - np.sum(t * n, axis=1, keepdims=True) * n          # Gram-Schmidt
    length = np.linalg.norm(t, axis=1, keepdims=True)
    # no tangent (only faces without UV area): any direction across the normal
    other = np.where(np.abs(n[:, :1]) < 0.9, [[1.0, 0.0, 0.0]], [[0.0, 1.0, 0.0]])
    fallback = np.cross(n, other)
    t = np.where(length > 1e-12, t / np.maximum(length, 1e-300),
                 fallback / np.linalg.norm(fallback, axis=1, keepdims=True))
    w = np.where(np.sum(np.cross(n, t) * b, axis=1) < 0.0, -1.0, 1.0)
    return np.concatenate([t, w[:, None]], axis=1)


def height_to_normals(height, strength):
    # central differences, wrapping: columns run with +u, rows run down, against +v
    dh_du = (np.roll(height, -1, axis=1) - np.roll(height, 1, axis=1)) / 2
    dh_dv = (np.roll(height, 1, axis=0) - np.roll(height, -1, axis=0)) / 2
    n = np.stack([-strength * dh_du, -strength * dh_dv, np.ones_like(height)], axis=-1)
    return n / np.linalg.norm(n, axis=-1, keepdims=True)
