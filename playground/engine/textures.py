"""Textures made from top-row-first arrays: 2D (optionally mip-mapped, every level a float64
box mean made here, not the driver's filter), 2D arrays and cube maps; 8-bit, half and float
texels."""
from __future__ import annotations

import numpy as np

from . import gpu
from .resources import _made, _released

_DTYPES = {"float32": "f4", "float16": "f2", "uint8": "f1"}   # moderngl "f1" = GL_RGBA8 (normalised)


def _texels(a: np.ndarray, precision: str) -> np.ndarray:
    """Texel values in the format of ``precision``, contiguous, ready to upload. RGB gets an
    alpha of 1 — what GL returns for an RGB texture's alpha anyway — because llvmpipe fetches
    RGB texels (12 bytes in float) slower than RGBA (`playground bench --shader-cost`, the
    texture lookups' share before and after: README, "Speed"), and many GPUs store them as
    RGBA regardless."""
    if precision not in _DTYPES:
        raise ValueError(f"precision must be one of {sorted(_DTYPES)}, got {precision!r}")
    c = a.shape[-1]
    # one array written in place: no concatenated copy, no second conversion
    out = np.empty(a.shape[:-1] + (4 if c == 3 else c,),
                   {"uint8": np.uint8, "float16": np.float16, "float32": np.float32}[precision])
    if precision == "uint8":
        out[..., :c] = np.round(np.clip(np.asarray(a, dtype=np.float64), 0.0, 1.0) * 255.0)
    else:
        out[..., :c] = a
    if c == 3:
        out[..., 3] = 255 if precision == "uint8" else 1.0
    return out


def _values(array, exact: bool) -> np.ndarray:
    """A texture's values as given (float32 stays float32: converting it to float64 and back
    changes nothing), or in float64 where texels are computed from them (``exact``: 8-bit
    rounding, mip levels' means)."""
    a = np.asarray(array)
    return a if not exact and a.dtype in (np.float32, np.float16) else \
        np.asarray(a, dtype=np.float64)


class Texture:
    """A 2D texture made from a top-row-first array (H, W[, C]); UV (0, 0) is the bottom-left texel.

    ``precision`` is the texel format: "float32", "float16" or "uint8" (8-bit unsigned normalised,
    values clamped to [0, 1] and rounded as the 1999 hardware did). ``mipmaps``: every level down
    to 1 × 1, each the 2 × 2 box average of the one above computed here in float64 (not by the
    driver, whose filter GL leaves open), then stored in ``precision``; both sides a power of two.
    Sample it with ``Sampler("trilinear")``.
    """

    def __init__(self, array, precision: str = "float32", mipmaps: bool = False):
        a = _values(array, mipmaps or precision == "uint8")
        if a.ndim == 1:
            a = a[None, :]
        if a.ndim == 2:
            a = a[:, :, None]
        if a.ndim != 3 or a.shape[2] not in (1, 2, 3, 4):
            raise ValueError(f"texture data must be (H, W[, 1..4]), got shape {np.shape(array)}")
        data = _texels(a[::-1], precision)
        self.shape, self.precision = a.shape, precision
        self.nbytes = data.nbytes
        self.gl = gpu.context().texture((a.shape[1], a.shape[0]), data.shape[2], data,
                                        dtype=_DTYPES[precision])
        _made(self)
        if mipmaps:
            h, w = a.shape[:2]
            if h & (h - 1) or w & (w - 1):
                self.release()
                raise ValueError(f"a mip-mapped texture needs sides that are powers of two, got "
                                 f"{w} × {h}")
            self.nbytes += _write_mipmaps(self.gl, a[::-1], precision)

    def release(self):
        if _released(self):
            self.gl.release()


def _write_mipmaps(gl, a: np.ndarray, precision: str) -> int:
    """Every mip level of ``a`` (..., H, W, C), GL's row order, as 2 × 2 box means of the level
    above in float64, each made and written here (glTexImage at the level, in level 0's
    internal format): the driver's glGenerateMipmap, only to allocate the levels, had cost
    llvmpipe 50–100 ms a large texture. The bytes written."""
    level, k, nbytes = a, 0, 0
    while level.shape[-3] > 1 or level.shape[-2] > 1:
        h, w = level.shape[-3:-1]
        hh, ww = max(h // 2, 1), max(w // 2, 1)
        level = level.reshape(*level.shape[:-3], hh, h // hh, ww, w // ww,
                              level.shape[-1]).mean(axis=(-4, -2))
        k += 1
        texels = _texels(level, precision)
        _write_level(gl, texels, k)
        nbytes += texels.nbytes
    return nbytes


def _write_level(gl, texels: np.ndarray, level: int) -> None:
    """glTexImage2D (a 2D texture) or glTexImage3D (every layer of an array) at mip ``level``
    (moderngl writes only levels it allocated, and an array's not at all), bound where moderngl
    binds for its own uploads."""
    import ctypes
    c_int, c_uint, ptr = ctypes.c_int, ctypes.c_uint, ctypes.c_void_p
    store = gpu.gl_function("glPixelStorei", c_uint, c_int)
    query = gpu.gl_function("glGetTexLevelParameteriv", c_uint, c_int, c_uint,
                            ctypes.POINTER(c_int))
    *layers, h, w, c = texels.shape
    fmt = {1: 0x1903, 2: 0x8227, 3: 0x1907, 4: 0x1908}[c]            # RED, RG, RGB, RGBA
    kind = {np.dtype(np.float32): 0x1406, np.dtype(np.float16): 0x140B,
            np.dtype(np.uint8): 0x1401}[texels.dtype]                 # FLOAT, HALF, UBYTE
    data = np.ascontiguousarray(texels)
    target = 0x8C1A if layers else 0x0DE1                             # 2D_ARRAY, 2D
    gl.use(location=gpu.context().default_texture_unit)
    internal = c_int(0)
    query(target, 0, 0x1003, ctypes.byref(internal))                  # TEXTURE_INTERNAL_FORMAT
    store(0x0CF5, 1)                                                  # UNPACK_ALIGNMENT
    if layers:
        gpu.gl_function("glTexImage3D", c_uint, c_int, c_int, c_int, c_int, c_int, c_int, c_uint,
                        c_uint, ptr)(target, level, internal.value, w, h, layers[0], 0, fmt,
                                     kind, data.ctypes.data)
    else:
        gpu.gl_function("glTexImage2D", c_uint, c_int, c_int, c_int, c_int, c_int, c_uint, c_uint,
                        ptr)(target, level, internal.value, w, h, 0, fmt, kind,
                             data.ctypes.data)


class TextureArray:
    """Layers of one size (L, H, W[, C]), each top row first, as a 2D texture array: GLSL's
    ``sampler2DArray``, layer chosen by the third coordinate. One lookup reaches any layer (a
    dual-paraboloid map's two halves), where two textures would take a branch — and llvmpipe
    samples both sides of a branch. Filtering and clamping stay within a layer. ``precision``
    and ``mipmaps`` as for :class:`Texture`."""

    def __init__(self, layers, precision: str = "float32", mipmaps: bool = False):
        a = _values(layers, mipmaps or precision == "uint8")
        a = a[..., None] if a.ndim == 3 else a
        if a.ndim != 4 or not 1 <= a.shape[3] <= 4:
            raise ValueError(f"texture array data must be (L, H, W[, 1..4]), got shape "
                             f"{np.shape(layers)}")
        h, w = a.shape[1:3]
        if mipmaps and (h & (h - 1) or w & (w - 1)):
            raise ValueError(f"a mip-mapped texture needs sides that are powers of two, got "
                             f"{w} × {h}")
        data = _texels(a[:, ::-1], precision)
        self.shape, self.precision, self.nbytes = a.shape, precision, data.nbytes
        self.gl = gpu.context().texture_array((w, h, a.shape[0]), data.shape[3], data,
                                              dtype=_DTYPES[precision])
        _made(self)
        if mipmaps:
            self.nbytes += _write_mipmaps(self.gl, a[:, ::-1], precision)

    def release(self):
        if _released(self):
            self.gl.release()


class CubeTexture:
    """A cube map from six faces (6, res, res[, C]) in the README's cube layout
    (faces +X, −X, +Y, −Y, +Z, −Z; row i of a face is t = (i + ½)/res, uploaded as it is).
    ``precision`` as for :class:`Texture`."""

    def __init__(self, faces, precision: str = "float32"):
        a = np.asarray(faces, dtype=np.float32)
        a = a[..., None] if a.ndim == 3 else a
        if a.ndim != 4 or a.shape[0] != 6 or a.shape[1] != a.shape[2] or not 1 <= a.shape[3] <= 4:
            raise ValueError(f"cube faces must be (6, res, res[, 1..4]), got shape {np.shape(faces)}")
        data = _texels(a, precision)
        self.shape, self.precision, self.nbytes = a.shape, precision, data.nbytes
        self.gl = gpu.context().texture_cube((a.shape[2], a.shape[1]), data.shape[3],
                                             data, dtype=_DTYPES[precision])
        _made(self)

    def release(self):
        if _released(self):
            self.gl.release()
