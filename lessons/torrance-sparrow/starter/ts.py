"""Torrance–Sparrow as two tables: your Python part. Read lessons/torrance-sparrow/README.md first.

Keep the function names and signatures; the checker calls them. Write F, D and G yourself.
"""
import numpy as np


def t1_table(m, eta, size):
    """T1[i, j] = F(c_i) * D(c_j) with c = np.linspace(0, 1, size): i is cos θ = h·l, j is cos δ = n·h.

    F: exact unpolarised Fresnel for index eta; D: Beckmann exp(-tan²δ/m²) / (m² cos⁴δ), 0 at cos δ = 0.
    """
    return np.zeros((size, size))        # TODO


def t2_table(m, size):
    """T2[i, j] = G(c_i, c_j) / (π c_j): i is cos α = n·l, j is cos β = n·v; 0 where c_i or c_j is 0.

    G = G1(cos α) G1(cos β), G1(c) = c / (c (1 - k) + k), k = m √(2/π).
    """
    return np.zeros((size, size))        # TODO


def texcoords(normals, light_dir, view_dirs):
    """Per vertex (cos θ, cos δ, cos α, cos β) as an (N, 4) array.

    normals: (N, 3), not necessarily unit length; light_dir: (3,) unit, towards the light;
    view_dirs: (N, 3) unit, towards the viewer. h = (l + v)/|l + v|; where l = -v (no h), use 0.
    """
    return np.zeros((len(normals), 4))   # TODO
