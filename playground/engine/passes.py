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
# textures and the GL objects' ownership have modules of their own; lessons import them from here
from .resources import _made, _released, kept, live_objects  # noqa: F401
from .textures import _DTYPES, CubeTexture, Texture, TextureArray  # noqa: F401

GLSL_FIXED = Path(__file__).resolve().parents[2] / "glsl_fixed"
_FACTORS = {"zero": 0, "one": 1, "src_color": 0x0300, "one_minus_src_color": 0x0301,
            "src_alpha": 0x0302, "one_minus_src_alpha": 0x0303, "dst_alpha": 0x0304,
            "one_minus_dst_alpha": 0x0305, "dst_color": 0x0306, "one_minus_dst_color": 0x0307}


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
        --shader-cost``). One program per distinct set of values; probes keep the uniforms.
        Memoised: a lesson's ``render()`` asks again on every call."""
        # the value's type is part of the key: 1, 1.0 and True hash alike, not as constants
        key = (self, tuple(sorted((k, type(v).__name__, v) for k, v in values.items())))
        try:
            hit = _SPECIALISED.get(key)
        except TypeError:               # a list or an array: made each time, not remembered
            return self._specialise(values)
        if hit is None:
            if len(_SPECIALISED) >= 64:
                _SPECIALISED.clear()
            hit = _SPECIALISED[key] = self._specialise(values)
        return hit

    def _specialise(self, values: dict) -> "Pipeline":
        fragment = list(self.fragment)
        for name, value in sorted(values.items()):
            pattern = re.compile(rf"^([ \t]*)uniform\s+(\w+)\s+{re.escape(name)}\s*;", re.M)
            hits = [i for i, src in enumerate(fragment) for _ in pattern.finditer(src.text)]
            if len(hits) > 1:           # a student's file declaring the lesson's uniform again
                raise ShaderError(f"{', '.join(dict.fromkeys(fragment[i].name for i in hits))}: "
                                  f"uniform {name} is declared {len(hits)} times; remove your "
                                  "declaration (the lesson declares it for you)")
            if not hits:
                raise ValueError(f"specialised: the fragment stage has no 'uniform TYPE {name};'")
            src = fragment[hits[0]]
            kind = pattern.search(src.text).group(2)
            text = pattern.sub(lambda m: f"{m.group(1)}const {kind} {name} = "
                               f"{_literal(kind, value, name)};", src.text, count=1)
            fragment[hits[0]] = Source(src.name, text)
        return Pipeline(self.vertex, tuple(fragment), self.general or self)

_SPECIALISED: dict = {}           # (pipeline, values) -> the specialised pipeline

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
    cull: bool = False                              # back faces culled (WebGPU's cullMode
    #                                                 "back"); SceneSetup.cull says where safe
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
    flags = (moderngl.DEPTH_TEST if p.depth_test else 0) | (moderngl.BLEND if p.blend else 0) | \
        (moderngl.CULL_FACE if p.cull else 0)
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
