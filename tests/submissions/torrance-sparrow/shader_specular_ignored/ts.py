"""Torrance–Sparrow as two tables: my Python part."""
import numpy as np


def fresnel(c, eta):
    """Exact unpolarised Fresnel reflectance of a dielectric (Cook & Torrance's form)."""
    c = np.clip(c, 0.0, 1.0)
    g2 = eta * eta - 1.0 + c * c
    g = np.sqrt(np.maximum(g2, 0.0))          # g² < 0: total internal reflection (eta < 1)
    with np.errstate(invalid="ignore", divide="ignore"):
        f = 0.5 * (g - c) ** 2 / (g + c) ** 2 * (1 + ((c * (g + c) - 1) / (c * (g - c) + 1)) ** 2)
    return np.where((c > 0) & (g2 > 0), f, 1.0)


def beckmann(c, m):
    c2 = np.maximum(c, 1e-12) ** 2
    d = np.exp(-(1.0 - c2) / (c2 * m * m)) / (m * m * c2 * c2)
    return np.where(c > 0, d, 0.0)


def g1(c, m):
    k = m * np.sqrt(2.0 / np.pi)
    return c / (c * (1.0 - k) + k)


def t1_table(m, eta, size):
    c = np.linspace(0.0, 1.0, size)
    return fresnel(c, eta)[:, None] * beckmann(c, m)[None, :]


def t2_table(m, size):
    c = np.linspace(0.0, 1.0, size)
    k = m * np.sqrt(2.0 / np.pi)
    # G1(b)/(pi b) = 1/(pi (b (1 - k) + k)): no division by cos(beta), so it is exact at 0
    t = g1(c, m)[:, None] / (np.pi * (c[None, :] * (1.0 - k) + k))
    t[0, :] = 0.0
    t[:, 0] = 0.0
    return t


def texcoords(normals, light_dir, view_dirs):
    n = normals / np.linalg.norm(normals, axis=1, keepdims=True)
    l = np.broadcast_to(light_dir, n.shape)
    v = view_dirs / np.linalg.norm(view_dirs, axis=1, keepdims=True)
    h = l + v
    length = np.linalg.norm(h, axis=1, keepdims=True)
    h = np.divide(h, length, out=np.zeros_like(h), where=length > 1e-12)   # l = -v: no h
    cos = lambda a, b: np.sum(a * b, axis=1)                               # noqa: E731
    return np.stack([cos(h, l), cos(n, h), cos(n, l), cos(n, v)], axis=1)
