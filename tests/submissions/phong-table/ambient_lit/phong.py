"""Phong as a lookup table: my Python part."""
import numpy as np


def phong_table(exponent, size):
    c = np.linspace(-1.0, 1.0, size)
    return np.maximum(c, 0.0) ** exponent


def texcoords(normals, light_dir, view_dirs, model):
    n = normals / np.linalg.norm(normals, axis=1, keepdims=True)
    l = np.broadcast_to(light_dir, n.shape)
    v = view_dirs / np.linalg.norm(view_dirs, axis=1, keepdims=True)
    nl = np.sum(n * l, axis=1)
    if model == "phong":
        r = 2.0 * nl[:, None] * n - l
        c = np.sum(r * v, axis=1)
    else:
        h = l + v
        h /= np.linalg.norm(h, axis=1, keepdims=True)
        c = np.sum(n * h, axis=1)
    return np.where(nl > 0.0, c, -1.0)
