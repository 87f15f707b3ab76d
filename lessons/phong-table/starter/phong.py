"""Phong as a lookup table: your Python part. Read lessons/phong-table/README.md first.

Keep the function names and signatures; the checker calls them.
"""
import numpy as np


def phong_table(exponent, size):
    """Tabulate the Phong lobe.

    Return a float array of shape (size,) whose entry i holds max(c_i, 0) ** exponent for the
    cosine c_i = -1 + 2 * i / (size - 1): the first entry is for c = -1, the last for c = +1.
    """
    c = np.linspace(-1.0, 1.0, size)
    return np.zeros_like(c)          # TODO: replace by the Phong lobe


def texcoords(normals, light_dir, view_dirs, model):
    """The per-vertex texture coordinate: the cosine that indexes the table.

    normals: (N, 3) unit normals; light_dir: (3,) unit vector towards the light;
    view_dirs: (N, 3) unit vectors towards the viewer; model: "phong" or "blinn".
    Return (N,): r·v with r = 2 (n·l) n - l for "phong", n·h with h = normalize(l + v) for "blinn",
    and -1 (the table's zero end) where n·l <= 0, so no highlight leaks over the horizon.
    """
    return np.full(len(normals), -1.0)   # TODO
