"""Normal maps: your Python part. Read lessons/normal-maps/README.md first.

Keep the function names and signatures; the checker calls them.
"""
import numpy as np


def tangent_frames(positions, normals, uvs, faces):
    """Per-vertex tangent frames from a mesh's UVs.

    positions, normals: (N, 3); uvs: (N, 2); faces: (M, 3) vertex indices, counter-clockwise.
    Return (N, 4): per vertex the unit tangent T (x, y, z), the direction in which u grows along
    the surface (dP/du, summed over the vertex's faces), made across the normal (Gram–Schmidt),
    and the handedness w = +1 or -1: the sign of (n × T)·B, B = dP/dv summed the same way;
    w = -1 where the UVs are mirrored.
    """
    t = np.zeros((len(positions), 4))
    t[:, 0] = t[:, 3] = 1.0          # TODO: replace by the tangent frames
    return t


def height_to_normals(height, strength):
    """Tangent-space normals of a height field (a bump map turned into a normal map).

    height: (H, W), top row first, periodic; columns run with +u, rows run down (against +v).
    Return (H, W, 3) unit normals n ∝ (-s ∂h/∂u, -s ∂h/∂v, 1), s = strength, with the
    derivatives as central differences per texel, (h[i+1] - h[i-1]) / 2, wrapping at the edges.
    """
    return np.dstack([np.zeros_like(height), np.zeros_like(height), np.ones_like(height)])   # TODO
