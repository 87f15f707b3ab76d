"""Fresnel: metals vs dielectrics, the two blend variants — reference solution."""
import numpy as np

# GL's blend-factor enums (glBlendFunc), as the 1999 code names them
GL_ZERO, GL_ONE = 0, 1
GL_SRC_COLOR, GL_ONE_MINUS_SRC_COLOR = 0x0300, 0x0301
GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA = 0x0302, 0x0303
GL_DST_ALPHA, GL_ONE_MINUS_DST_ALPHA = 0x0304, 0x0305
GL_DST_COLOR, GL_ONE_MINUS_DST_COLOR = 0x0306, 0x0307


def _fresnel(c, eta):
    """Unpolarised reflectance (R_s + R_p)/2 for cosines c in [0, 1]; eta real or complex."""
    eta = np.asarray(eta, dtype=complex)
    c = np.maximum(c, 1e-12)[:, None] if eta.ndim else np.maximum(c, 1e-12)
    ct = np.sqrt(1.0 - (1.0 - c * c) / (eta * eta))          # cos θ_t, complex for a metal
    rs = np.abs((c - eta * ct) / (c + eta * ct)) ** 2
    rp = np.abs((eta * c - ct) / (eta * c + ct)) ** 2
    return 0.5 * (rs + rp)


def dielectric_table(eta, size):
    f0 = ((eta - 1) / (eta + 1)) ** 2
    c = np.linspace(0.0, 1.0, size)
    return f0 + (1 - f0) * (1 - c) ** 5


def conductor_table(n, k, size):
    return _fresnel(np.linspace(0.0, 1.0, size), np.asarray(n) + 1j * np.asarray(k))


def blend_factors(variant):
    # the mirror pass's fragment is (Lm, F); the framebuffer holds Ld
    if variant == "add":
        return GL_SRC_ALPHA, GL_ONE                  # F·Lm + Ld
    return GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA      # F·Lm + (1 - F)·Ld
