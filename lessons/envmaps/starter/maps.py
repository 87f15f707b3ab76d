# maps.py: build the three environment maps from an environment function (your code)
"""Environment maps built by filtered resampling; see the lesson text (README.md).

Every function gets ``env``, a function of directions: ``env(dirs)`` takes an (N, 3) array of unit
directions (y up, pointing away from the surface, towards what is seen) and returns (N, 3) linear
radiance. Each texel is the mean of ``samples × samples`` sub-samples on a regular grid inside the
texel: sub-sample (a, b) of texel (row i, column j) sits at s = (j + (b + ½)/samples)/res and
(for 2D maps, top row first) t = 1 − (i + (a + ½)/samples)/res.
"""
import numpy as np


def sphere_map(env, res, samples, eye_to_world):
    """GL_SPHERE_MAP for one view: (res, res, 3), top row first. ``eye_to_world`` (3 × 3) takes
    eye-space directions (the camera looks down −z) to the world, where ``env`` is defined."""
    return np.zeros((res, res, 3))              # TODO


def cube_map(env, res, samples):
    """Six faces (6, res, res, 3) in GL order +X, −X, +Y, −Y, +Z, −Z; row i of a face has
    t = (i + ½)/res (GL's first row of a cube face is t = 0)."""
    return np.zeros((6, res, res, 3))           # TODO


def paraboloid_map(env, res, samples):
    """Dual paraboloid map (2, res, res, 3): half 0 looks along +z, half 1 along −z, top row
    first, with a guard band past the rim (see the lesson text)."""
    return np.zeros((2, res, res, 3))           # TODO
