"""Torrance–Sparrow as two tables: my Python part."""
import numpy as np


def fresnel(c, eta):
    """Exact unpolarised Fresnel reflectance of a dielectric, as the mean of R_s and R_p."""
    cos_i = np.clip(c, 0.0, 1.0)
    sin_t = np.sqrt(1.0 - cos_i ** 2) / eta             # Snell: sin θ_t = sin θ_i / η
    cos_t = np.sqrt(1.0 - sin_t ** 2)
    r_s = ((cos_i - eta * cos_t) / (cos_i + eta * cos_t)) ** 2
    r_p = ((eta * cos_i - cos_t) / (eta * cos_i + cos_t)) ** 2
    return 0.5 * (r_s + r_p)


def beckmann(c, m):
    delta = np.arccos(np.clip(c, 0.0, 1.0))
    out = np.zeros_like(delta)
    ok = c > 0
    out[ok] = np.exp(-np.tan(delta[ok]) ** 2 / m ** 2) / (m ** 2 * np.cos(delta[ok]) ** 4)
    return out


def g1(c, m):
    k = m * np.sqrt(2.0 / np.pi)
    return c / (c * (1.0 - k) + k)


def t1_table(m, eta, size):
    c = np.linspace(0.0, 1.0, size)
    return np.outer(fresnel(c, eta), beckmann(c, m))


def t2_table(m, size):
    c = np.linspace(0.0, 1.0, size)
    g = np.outer(g1(c, m), g1(c, m))
    below = np.pi * np.broadcast_to(c, g.shape)          # π cos β along each row
    return np.divide(g, below, out=np.zeros_like(g), where=below > 0)


def texcoords(normals, light_dir, view_dirs):
    n = normals / np.sqrt(np.einsum("ij,ij->i", normals, normals))[:, None]
    l = np.asarray(light_dir, dtype=np.float64)
    v = np.asarray(view_dirs, dtype=np.float64)
    h = l[None, :] + v
    length = np.sqrt(np.einsum("ij,ij->i", h, h))
    h = np.where(length[:, None] > 1e-12, h / np.maximum(length, 1e-12)[:, None], 0.0)
    return np.column_stack([h @ l, np.einsum("ij,ij->i", n, h), n @ l,
                            np.einsum("ij,ij->i", n, v)])
