"""A small explicit layer over moderngl in the spirit of WebGPU.

A :class:`Pass` is a value: pipeline (shaders), geometry, bindings (textures with samplers, uniforms),
blend state, depth state and target. :func:`run` sets every piece of GL state the pass needs, draws,
and resets the context to the defaults, so no pass can leak state into the next one.
"""
from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from . import gpu

GLSL_FIXED = Path(__file__).resolve().parents[2] / "glsl_fixed"
_FACTORS = {"zero": 0, "one": 1, "src_color": 0x0300, "one_minus_src_color": 0x0301,
            "src_alpha": 0x0302, "one_minus_src_alpha": 0x0303, "dst_alpha": 0x0304,
            "one_minus_dst_alpha": 0x0305, "dst_color": 0x0306, "one_minus_dst_color": 0x0307}
_DTYPES = {"float32": "f4", "float16": "f2", "uint8": "f1"}   # moderngl "f1" = GL_RGBA8 (normalised)


class ShaderError(ValueError):
    """A GLSL compile or link error, with line numbers mapped back to the file they came from."""


@dataclass(frozen=True)
class Source:
    """One piece of GLSL: ``name`` is shown in error messages (a file path for student code)."""
    name: str
    text: str

    @classmethod
    def file(cls, path) -> "Source":
        path = Path(path)
        return cls(str(path), path.read_text(encoding="utf-8", errors="replace"))

    @classmethod
    def fixed(cls, name: str) -> "Source":
        """A module of ``glsl_fixed/``, the emulated 1999 fixed-function stages."""
        return cls.file(GLSL_FIXED / name)


@dataclass(frozen=True)
class Blend:
    """Framebuffer blending: result = src·src_factor + dst·dst_factor (GL_FUNC_ADD)."""
    src: str = "one"
    dst: str = "zero"


ADD = Blend("one", "one")                  # glBlendFunc(GL_ONE, GL_ONE): an extra additive pass
MULTIPLY = Blend("dst_color", "zero")      # glBlendFunc(GL_DST_COLOR, GL_ZERO): modulate by the frame
DOUBLE = Blend("dst_color", "one")         # glBlendFunc(GL_DST_COLOR, GL_ONE): fb·src + fb, ×2 for src = 1


@dataclass(frozen=True)
class Sampler:
    filter: str = "linear"                 # "linear" (bilinear), "nearest", or "trilinear"
    #                                        (GL_LINEAR_MIPMAP_LINEAR: a Texture made with mipmaps)
    wrap: str = "clamp"                    # "clamp" (GL_CLAMP_TO_EDGE), "repeat", or "border":
    #                                        GL_CLAMP_TO_BORDER with a transparent black border
    # cube maps only: filter across face edges (GL_TEXTURE_CUBE_MAP_SEAMLESS). GL makes this one
    # switch for the whole context, so the cube maps of one pass must agree on it.
    seamless: bool = True


_SEAMLESS = 0x884F                         # GL_TEXTURE_CUBE_MAP_SEAMLESS; moderngl turns it on


@dataclass(frozen=True)
class Pipeline:
    vertex: tuple[Source, ...]
    fragment: tuple[Source, ...]
    # what a specialised pipeline was made from (benchmarks compare the two); not its identity
    general: "Pipeline | None" = field(default=None, compare=False, repr=False)

    def specialised(self, values: dict) -> "Pipeline":
        """This pipeline with uniforms fixed at compile time (WebGPU's pipeline-overridable
        constants): each ``uniform TYPE NAME;`` of the fragment stage named in ``values`` becomes
        ``const TYPE NAME = value;``, so the compiler folds the branches it decides. For the
        uniforms a scene or a debug view fixes (``SceneSetup.constants()``, an output switch):
        llvmpipe runs both sides of a branch on a uniform, masked (``playground bench
        --shader-cost``). One program per distinct set of values; probes keep the uniforms."""
        fragment = list(self.fragment)
        for name, value in sorted(values.items()):
            pattern = re.compile(rf"^([ \t]*)uniform\s+(\w+)\s+{re.escape(name)}\s*;", re.M)
            hits = [i for i, src in enumerate(fragment) if pattern.search(src.text)]
            if len(hits) != 1:
                raise ValueError(f"specialised: the fragment stage declares uniform {name} "
                                 f"{len(hits)} times (once, as 'uniform TYPE {name};', is needed)")
            src = fragment[hits[0]]
            kind = pattern.search(src.text).group(2)
            text = pattern.sub(lambda m: f"{m.group(1)}const {kind} {name} = "
                               f"{_literal(kind, value, name)};", src.text, count=1)
            fragment[hits[0]] = Source(src.name, text)
        return Pipeline(self.vertex, tuple(fragment), self.general or self)

# Source i's lines are numbered from i·LINE_STRIDE + 1. Drivers disagree on source-string numbers
# (Mesa reports most semantic errors as string 0) but not on line numbers, so the line alone says
# which file an error is in.
LINE_STRIDE = 100_000


def _literal(kind: str, value, name: str) -> str:
    """A GLSL literal of ``kind`` for a uniform's value, exactly as the uniform would hold it
    (floats through float32: its shortest decimal parses back to the same float)."""
    v = np.atleast_1d(np.asarray(value, dtype=np.float64)).ravel()
    size = {"int": 1, "bool": 1, "float": 1}.get(kind) or (int(kind[-1]) if kind[-1] in "234"
                                                         and kind[:-1] in ("vec", "ivec") else 0)
    if size == 0 or v.size != size or not np.all(np.isfinite(v)):
        raise ValueError(f"specialised: {name} ({kind}) cannot be the constant {value!r}")
    if kind in ("int", "ivec2", "ivec3", "ivec4"):
        parts = [str(int(x)) for x in v]
    elif kind == "bool":
        parts = ["true" if v[0] else "false"]
    else:
        parts = [repr(float(np.float32(x))) for x in v]
    return parts[0] if size == 1 else f"{kind}({', '.join(parts)})"


def _assemble(sources) -> tuple[str, list[str]]:
    names, parts = [], ["#version 330 core\n"]
    for i, src in enumerate(sources):
        if re.search(r"^\s*#\s*version", src.text, re.M):
            raise ShaderError(f"{src.name}: remove the '#version' line; the playground adds "
                              "'#version 330 core' itself before your code.")
        names.append(src.name)
        parts.append(f"#line {i * LINE_STRIDE + 1} {i}\n{src.text}\n")
    return "".join(parts), names


def _map_log(log: str, names: list[str]) -> str:
    def where(line):
        i, n = divmod(int(line), LINE_STRIDE)
        return f"{names[i] if 0 <= i < len(names) else '<generated>'}:{n}"
    log = re.sub(r"(?m)^\s*\d+:(\d+)\((\d+)\)", lambda m: f"{where(m[1])}:{m[2]}", log)  # Mesa
    log = re.sub(r"(?m)^\s*\d+\((\d+)\)\s*:", lambda m: f"{where(m[1])}:", log)         # NVIDIA
    # keep the driver's messages, not moderngl's banner ("GLSL Compiler failed", "=====")
    lines = [ln for ln in log.splitlines() if re.search(r"error|warning", ln, re.I)
             and "Compiler failed" not in ln]
    return "\n".join(lines or log.splitlines()).strip()


_PROGRAMS: dict = {}


def program(pipeline: Pipeline):
    """Compile (once per process) and return the moderngl program of a pipeline."""
    prog = _PROGRAMS.get(pipeline)
    if prog is None:
        vs, vnames = _assemble(pipeline.vertex)
        fs, fnames = _assemble(pipeline.fragment)
        try:
            prog = gpu.context().program(vertex_shader=vs, fragment_shader=fs)
        except Exception as exc:
            text = str(exc)
            names = fnames if "fragment_shader" in text or "fragment" in text.lower() else vnames
            raise ShaderError(_map_log(text, names)) from None
        _PROGRAMS[pipeline] = prog
    return prog


def _texels(a: np.ndarray, precision: str) -> np.ndarray:
    """Texel values in the format of ``precision``, contiguous, ready to upload."""
    if precision not in _DTYPES:
        raise ValueError(f"precision must be one of {sorted(_DTYPES)}, got {precision!r}")
    if precision == "uint8":
        return np.ascontiguousarray(np.round(np.clip(a, 0.0, 1.0) * 255.0).astype(np.uint8))
    return np.ascontiguousarray(a, dtype=np.float16 if precision == "float16" else np.float32)


_LIVE: dict = {}                  # GL-owning object kind -> how many are made and not released


def _made(obj) -> None:
    _LIVE[type(obj).__name__] = _LIVE.get(type(obj).__name__, 0) + 1


def _released(obj) -> bool:
    """Count a release once; False if ``obj`` was released already (release is idempotent)."""
    if getattr(obj, "_released", False):
        return False
    obj._released = True
    _LIVE[type(obj).__name__] -= 1
    return True


def live_objects() -> dict:
    """How many textures, targets and geometries are made and not yet released, by kind: a
    render that leaves this as it found it leaks no GL object (tests/test_gpu_memory.py)."""
    return {k: v for k, v in _LIVE.items() if v}


_KEPT: dict = {}           # key -> (weak references to the pins, value); order = recency
KEPT_GPU = 32


def kept(key, make, pins=()):
    """What ``make()`` returns — GL objects (a texture, a tuple of textures and plain values) —
    made once for the hashable ``key`` and kept: what a lesson's passes need again on every
    render and is fixed by its key (tables, maps), so that a re-render draws instead of
    uploading. ``pins`` are objects (a student's returned arrays) whose identity belongs to the
    key: the entry lives only as long as they do (weak references; an entry whose pins are gone
    is released at the next call, so no id is mistaken for a later object's). At most
    :data:`KEPT_GPU` entries: the least recently used is released. Kept objects are not a
    caller's to release."""
    import weakref
    for k in [k for k, (refs, _) in _KEPT.items() if any(r() is None for r in refs)]:
        _release_all(_KEPT.pop(k)[1])
    full = (key, tuple(id(p) for p in pins))
    hit = _KEPT.pop(full, None)
    if hit is None:
        hit = (tuple(weakref.ref(p) for p in pins), make())
        while len(_KEPT) >= KEPT_GPU:
            _release_all(_KEPT.pop(next(iter(_KEPT)))[1])
    _KEPT[full] = hit
    return hit[1]


def _release_all(value) -> None:
    for obj in value if isinstance(value, tuple) else (value,):
        if hasattr(obj, "release"):
            obj.release()


class Texture:
    """A 2D texture made from a top-row-first array (H, W[, C]); UV (0, 0) is the bottom-left texel.

    ``precision`` is the texel format: "float32", "float16" or "uint8" (8-bit unsigned normalised,
    values clamped to [0, 1] and rounded as the 1999 hardware did). ``mipmaps``: every level down
    to 1 × 1, each the 2 × 2 box average of the one above computed here in float64 (not by the
    driver, whose filter GL leaves open), then stored in ``precision``; both sides a power of two.
    Sample it with ``Sampler("trilinear")``.
    """

    def __init__(self, array, precision: str = "float32", mipmaps: bool = False):
        a = np.asarray(array, dtype=np.float64)
        if a.ndim == 1:
            a = a[None, :]
        if a.ndim == 2:
            a = a[:, :, None]
        if a.ndim != 3 or a.shape[2] not in (1, 2, 3, 4):
            raise ValueError(f"texture data must be (H, W[, 1..4]), got shape {np.shape(array)}")
        data = _texels(a[::-1], precision)
        self.shape, self.precision = a.shape, precision
        self.nbytes = data.nbytes
        self.gl = gpu.context().texture((a.shape[1], a.shape[0]), a.shape[2], data.tobytes(),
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
    above in float64, written to the texture ``gl``; the bytes written."""
    gl.build_mipmaps()                           # allocates the levels; each is written below
    level, k, nbytes = a, 0, 0
    while level.shape[-3] > 1 or level.shape[-2] > 1:
        h, w = level.shape[-3:-1]
        hh, ww = max(h // 2, 1), max(w // 2, 1)
        level = level.reshape(*level.shape[:-3], hh, h // hh, ww, w // ww,
                              level.shape[-1]).mean(axis=(-4, -2))
        k += 1
        texels = _texels(level, precision)
        if level.ndim == 4:                      # a texture array: all layers of level k
            _write_array_level(gl, texels, k)
        else:
            gl.write(texels.tobytes(), level=k)
        nbytes += texels.nbytes
    return nbytes


def _write_array_level(gl, texels: np.ndarray, level: int) -> None:
    """glTexSubImage3D of every layer at mip ``level`` (moderngl's TextureArray.write has no
    level), bound where moderngl binds for its own uploads."""
    import ctypes
    c_int, c_uint = ctypes.c_int, ctypes.c_uint
    sub = gpu.gl_function("glTexSubImage3D", c_uint, c_int, c_int, c_int, c_int, c_int, c_int,
                          c_int, c_uint, c_uint, ctypes.c_void_p)
    store = gpu.gl_function("glPixelStorei", c_uint, c_int)
    layers, h, w, c = texels.shape
    fmt = {1: 0x1903, 2: 0x8227, 3: 0x1907, 4: 0x1908}[c]            # RED, RG, RGB, RGBA
    kind = {np.dtype(np.float32): 0x1406, np.dtype(np.float16): 0x140B,
            np.dtype(np.uint8): 0x1401}[texels.dtype]                 # FLOAT, HALF, UBYTE
    data = np.ascontiguousarray(texels)
    gl.use(location=gpu.context().default_texture_unit)
    store(0x0CF5, 1)                                                  # GL_UNPACK_ALIGNMENT
    sub(0x8C1A, level, 0, 0, 0, w, h, layers, fmt, kind, data.ctypes.data)   # 2D_ARRAY


class TextureArray:
    """Layers of one size (L, H, W[, C]), each top row first, as a 2D texture array: GLSL's
    ``sampler2DArray``, layer chosen by the third coordinate. One lookup reaches any layer (a
    dual-paraboloid map's two halves), where two textures would take a branch — and llvmpipe
    samples both sides of a branch. Filtering and clamping stay within a layer. ``precision``
    and ``mipmaps`` as for :class:`Texture`."""

    def __init__(self, layers, precision: str = "float32", mipmaps: bool = False):
        a = np.asarray(layers, dtype=np.float64)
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
        self.gl = gpu.context().texture_array((w, h, a.shape[0]), a.shape[3], data.tobytes(),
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
        self.gl = gpu.context().texture_cube((a.shape[2], a.shape[1]), a.shape[3], data.tobytes(),
                                             dtype=_DTYPES[precision])
        _made(self)

    def release(self):
        if _released(self):
            self.gl.release()


class Target:
    """An offscreen framebuffer: RGBA32F (linear float, default) or RGBA8 (8-bit, clamps at 1)."""

    def __init__(self, width: int, height: int, precision: str = "float32", depth: bool = True):
        ctx = gpu.context()
        self.size, self.precision = (int(width), int(height)), precision
        self._key = (self.size, precision, depth)
        spare = [i for i, (key, _) in enumerate(_SPARE_TARGETS) if key == self._key]
        if spare:               # a released target's framebuffer: a re-render makes none
            self.color, self.depth, self.fbo = _SPARE_TARGETS.pop(spare[-1])[1]
        else:
            self.color = ctx.texture(self.size, 4, dtype=_DTYPES[precision])
            self.depth = ctx.depth_renderbuffer(self.size) if depth else None
            self.fbo = ctx.framebuffer([self.color], self.depth)
        _made(self)

    def read(self) -> np.ndarray:
        """Pixels as (H, W, 4), top row first: float32 for float targets, uint8 for RGBA8."""
        w, h = self.size
        u8 = self.precision == "uint8"
        # one allocation: GL writes straight into the array (bottom row first), and the top-row-
        # first image is a view of it (a fresh array per call: no caller shares it)
        arr = np.empty((h, w, 4), dtype=np.uint8 if u8 else np.float32)
        self.fbo.read_into(arr, components=4, dtype="f1" if u8 else "f4")
        return arr[::-1]

    def read_float(self) -> np.ndarray:
        px = self.read()
        # one pass, the same floats as px.astype(np.float32) / 255
        return np.divide(px, np.float32(255), dtype=np.float32) if px.dtype == np.uint8 else px

    def release(self):
        """Give the framebuffer back: the last :data:`SPARE_TARGETS` released are kept for the
        next target of the same size and format (what it holds is undefined, as a new one's
        is, until a pass clears it), older ones freed."""
        if not _released(self):
            return
        _SPARE_TARGETS.append((self._key, (self.color, self.depth, self.fbo)))
        while len(_SPARE_TARGETS) > SPARE_TARGETS:
            for obj in _SPARE_TARGETS.pop(0)[1]:
                if obj is not None:
                    obj.release()


_SPARE_TARGETS: list = []       # ((size, precision, depth), GL objects), least recent first
SPARE_TARGETS = 8


class Geometry:
    """Vertex buffers of a mesh on the GPU: attribute name -> (N, k) float array, plus triangles."""

    def __init__(self, attributes: dict, indices, transient: bool = False,
                 base: "Geometry | None" = None):
        """``transient``: made for one render (per-vertex data of a student's), released by
        whoever runs it (:func:`playground.engine.render.run_passes` does); cached meshes are
        not. ``base``: a geometry whose buffers and triangles this one shares (``indices`` is
        then None) — only ``attributes`` are uploaded, and only they are released with it."""
        ctx = gpu.context()
        self.transient = transient
        self.buffers = dict(base.buffers) if base else {}
        self._own = set(attributes)
        for name, arr in attributes.items():
            a = np.ascontiguousarray(np.asarray(arr, dtype=np.float32).reshape(len(arr), -1))
            self.buffers[name] = (ctx.buffer(a.tobytes()), f"{a.shape[1]}f")
        self._shares_ibo = base is not None
        self.ibo = base.ibo if base else ctx.buffer(np.ascontiguousarray(indices, dtype=np.uint32)
                                                    .tobytes())
        self._vaos: dict = {}
        _made(self)

    def vao(self, prog):
        key = id(prog)
        if key not in self._vaos:
            used = [(buf, fmt, name) for name, (buf, fmt) in self.buffers.items() if name in prog]
            self._vaos[key] = gpu.context().vertex_array(prog, used, self.ibo, index_element_size=4)
        return self._vaos[key]

    def release(self) -> None:
        """Free the GPU buffers and vertex arrays (GL objects have no garbage collector)."""
        if not _released(self):
            return
        for vao in self._vaos.values():
            vao.release()
        for name in self._own:
            self.buffers[name][0].release()
        if not self._shares_ibo:
            self.ibo.release()
        self._vaos, self.buffers = {}, {}


@dataclass
class Pass:
    pipeline: Pipeline
    target: Target
    geometry: Geometry
    uniforms: dict = field(default_factory=dict)
    textures: dict = field(default_factory=dict)   # uniform name -> Texture or (Texture, Sampler)
    blend: Blend | None = None
    depth_test: bool = True
    depth_func: str = "<="                          # "<=" lets later passes redraw the same surface
    clear: tuple | None = (0.0, 0.0, 0.0, 0.0)      # None keeps what earlier passes wrote


_SAMPLERS: dict = {}
_DEFAULTS: dict = {}


def _reset_uniforms(prog, keep) -> None:
    """Uniforms are program state in GL and would survive into the next pass that uses the same
    program; every uniform a pass does not set is reset to zero, so a pass depends only on itself."""
    import moderngl
    zeros = _DEFAULTS.get(id(prog))
    if zeros is None:
        zeros = {}
        for name in prog:
            u = prog[name]
            if isinstance(u, moderngl.Uniform):
                zeros[name] = bytes(4 * u.dimension * max(1, u.array_length))
        _DEFAULTS[id(prog)] = zeros
    for name, data in zeros.items():
        if name not in keep:
            prog[name].write(data)


def _sampler(desc: Sampler):
    s = _SAMPLERS.get(desc)
    if s is None:
        import moderngl
        filt = {"linear": (moderngl.LINEAR, moderngl.LINEAR),
                "nearest": (moderngl.NEAREST, moderngl.NEAREST),
                "trilinear": (moderngl.LINEAR_MIPMAP_LINEAR, moderngl.LINEAR)}[desc.filter]
        rep = desc.wrap == "repeat"
        s = gpu.context().sampler(repeat_x=rep, repeat_y=rep, repeat_z=rep, filter=filt)
        if desc.wrap == "border":
            s.border_color = (0.0, 0.0, 0.0, 0.0)     # moderngl: also selects CLAMP_TO_BORDER
        _SAMPLERS[desc] = s
    return s


def _set_uniform(prog, name, value):
    if name not in prog:
        return                                   # unused uniforms are optimised away by the driver
    v = np.asarray(value, dtype=np.float64)
    if v.shape == (4, 4) or v.shape == (3, 3):
        prog[name].write(v.T.astype(np.float32).tobytes())    # GL matrices are column-major
    elif v.ndim == 0:
        prog[name].value = int(value) if isinstance(value, (bool, int, np.integer)) else float(v)
    else:
        prog[name].value = tuple(float(x) for x in v.ravel())


def run(p: Pass) -> None:
    """Draw one pass into its target, then leave the context in its default state."""
    import moderngl
    ctx = gpu.context()
    prog = program(p.pipeline)
    flags = (moderngl.DEPTH_TEST if p.depth_test else 0) | (moderngl.BLEND if p.blend else 0)
    units = []
    cube_seamless = {b[1].seamless for b in p.textures.values()
                     if isinstance(b, tuple) and isinstance(b[0], CubeTexture)}
    if len(cube_seamless) > 1:
        raise ValueError("the cube maps of one pass must agree on Sampler.seamless: GL has one "
                         "GL_TEXTURE_CUBE_MAP_SEAMLESS switch per context")
    try:
        ctx.enable_only(flags or moderngl.NOTHING)
        if cube_seamless == {False}:
            ctx.disable_direct(_SEAMLESS)
        ctx.depth_func = p.depth_func
        if p.blend:
            ctx.blend_func = (_FACTORS[p.blend.src], _FACTORS[p.blend.dst])
            ctx.blend_equation = moderngl.FUNC_ADD
        p.target.fbo.use()
        if p.clear is not None:
            p.target.fbo.clear(*p.clear, depth=1.0)
        for unit, (name, binding) in enumerate(sorted(p.textures.items())):
            tex, desc = binding if isinstance(binding, tuple) else (binding, Sampler())
            tex.gl.use(location=unit)
            _sampler(desc).use(location=unit)
            units.append(unit)
            if name in prog:
                prog[name].value = unit
        _reset_uniforms(prog, set(p.uniforms) | set(p.textures))
        for name, value in p.uniforms.items():
            _set_uniform(prog, name, value)
        p.geometry.vao(prog).render(moderngl.TRIANGLES)
    finally:
        for unit in units:
            _sampler(Sampler()).clear(location=unit)
        ctx.enable_only(moderngl.NOTHING)
        ctx.enable_direct(_SEAMLESS)
        ctx.blend_func = (moderngl.ONE, moderngl.ZERO)
        ctx.blend_equation = moderngl.FUNC_ADD
        ctx.depth_func = "<"
