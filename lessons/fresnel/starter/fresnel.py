"""Fresnel: metals vs dielectrics, the two blend variants — your Python part.
Read lessons/fresnel/README.md first. Keep the function names and signatures."""
import numpy as np

# GL's blend-factor enums (glBlendFunc), as the 1999 code names them
GL_ZERO, GL_ONE = 0, 1
GL_SRC_COLOR, GL_ONE_MINUS_SRC_COLOR = 0x0300, 0x0301
GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA = 0x0302, 0x0303
GL_DST_ALPHA, GL_ONE_MINUS_DST_ALPHA = 0x0304, 0x0305
GL_DST_COLOR, GL_ONE_MINUS_DST_COLOR = 0x0306, 0x0307


def dielectric_table(eta, size):
    """F(c_i) for c_i = i/(size - 1), i = 0 .. size - 1: the exact unpolarised Fresnel
    reflectance of light arriving from air (index 1) onto a dielectric of index eta."""
    return np.zeros(size)          # TODO


def conductor_table(n, k, size):
    """(size, 3): per RGB channel the exact unpolarised reflectance of a metal with complex index
    n + ik (n, k: three numbers each, red first) at the same cosines."""
    return np.zeros((size, 3))     # TODO


def blend_factors(variant):
    """(src, dst) for glBlendFunc of the 1999 mirror pass, whose fragment is (Lm, F), drawn over
    the diffuse pass (the framebuffer holds Ld). variant "add": L = F·Lm + Ld; "blend":
    L = F·Lm + (1 - F)·Ld."""
    return GL_ONE, GL_ZERO         # TODO
