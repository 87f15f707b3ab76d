"""The pass layer: state isolation, readback orientation and precision, shader error mapping."""
import re

import numpy as np
import pytest

from playground.engine import geometry, render
from playground.engine.passes import (ADD, MULTIPLY, Pass, Pipeline, Sampler, ShaderError,
                                     Source, Target, Texture, run)

VERT = Source("flat.vert", """
in vec3 a_position;
in vec2 a_uv;
out vec2 v_uv;
void main() { v_uv = a_uv; gl_Position = vec4(a_position.xy, 0.0, 1.0); }
""")
FRAG = Source("flat.frag", """
uniform vec4 u_color;
uniform sampler2D u_tex;
in vec2 v_uv;
out vec4 frag_color;
void main() { frag_color = u_color * texture(u_tex, v_uv); }
""")
PIPE = Pipeline((VERT,), (FRAG,))


def _quad(w=1.0):
    return render.gpu_geometry(geometry.quad(w, w))


def test_pass_leaves_no_state(ctx):
    """A, then B with additive and multiplicative blending, then A again: A is bit-identical."""
    target = Target(32, 32)
    tex = Texture(np.linspace(0, 1, 16 * 16 * 3).reshape(16, 16, 3))
    a = Pass(PIPE, target, _quad(1.5), uniforms={"u_color": (1.0, 0.5, 0.25, 1.0)},
             textures={"u_tex": tex}, depth_test=False)
    run(a)
    first = target.read()
    other, ones = Target(32, 32), Texture(np.ones((2, 2, 3)))
    for blend, clear in ((ADD, (0.0, 0.0, 0.0, 0.0)), (MULTIPLY, None)):
        run(Pass(PIPE, other, _quad(1.0), uniforms={"u_color": (3.0, 3.0, 3.0, 1.0)},
                 textures={"u_tex": ones}, blend=blend, clear=clear, depth_test=False))
    run(a)
    assert np.array_equal(first, target.read())
    # blending really happened in B (0 + 3, then 3 · 3), so the test could fail
    assert other.read()[16, 16, 0] == 9.0


def test_blend_modes_into_8bit_target(ctx):
    """GL_ONE/GL_ONE adds and clamps at 1 in RGBA8; DST_COLOR/ZERO multiplies."""
    tex = Texture(np.ones((2, 2, 3)))
    t = Target(8, 8, precision="uint8")
    run(Pass(PIPE, t, _quad(2.0), uniforms={"u_color": (0.6, 0.5, 0.2, 1.0)},
             textures={"u_tex": tex}, depth_test=False))
    run(Pass(PIPE, t, _quad(2.0), uniforms={"u_color": (0.6, 0.25, 0.2, 1.0)},
             textures={"u_tex": tex}, blend=ADD, clear=None, depth_test=False))
    got = t.read_float()[4, 4, :3]
    np.testing.assert_allclose(got, [1.0, 0.75, 0.4], atol=1 / 255)
    run(Pass(PIPE, t, _quad(2.0), uniforms={"u_color": (0.5, 0.5, 0.5, 1.0)},
             textures={"u_tex": tex}, blend=MULTIPLY, clear=None, depth_test=False))
    np.testing.assert_allclose(t.read_float()[4, 4, :3], [0.5, 0.375, 0.2], atol=1.5 / 255)


def test_float_target_keeps_hdr_and_nan(ctx):
    t = Target(4, 4)
    t.fbo.clear(2.5, -1.0, float("nan"), 1.0)
    px = t.read()
    assert px.dtype == np.float32 and px[0, 0, 0] == 2.5 and px[0, 0, 1] == -1.0
    assert np.isnan(px[0, 0, 2])


def test_readback_is_top_row_first(ctx):
    """A texture uploaded top-row-first and drawn over the target reads back the same way."""
    img = np.zeros((8, 8, 3))
    img[0, :, 0] = 1.0          # top row red
    img[:, 0, 1] = 1.0          # left column green
    t = Target(8, 8)
    run(Pass(PIPE, t, _quad(2.0), uniforms={"u_color": (1, 1, 1, 1)},
             textures={"u_tex": Texture(img)}, depth_test=False))
    out = t.read()[..., :3]
    np.testing.assert_array_equal(out, img.astype(np.float32))


def test_uint8_texture_quantises_like_hardware(ctx):
    """An 8-bit texture stores round(clamp(v) · 255) / 255, read here texel by texel."""
    from playground.engine.passes import Sampler
    vals = np.array([0.0, 0.5, 1.0, 1.7, -0.2, 0.3])
    t = Target(6, 1, depth=False)
    run(Pass(PIPE, t, _quad(2.0), uniforms={"u_color": (1, 1, 1, 1)},
             textures={"u_tex": (Texture(vals, precision="uint8"), Sampler("nearest"))},
             depth_test=False))
    expect = np.round(np.clip(vals, 0, 1) * 255) / 255
    np.testing.assert_allclose(t.read()[0, :, 0], expect, atol=1e-6)


@pytest.mark.parametrize("precision", ["float32", "float16", "uint8"])
@pytest.mark.parametrize("dtype", [np.float64, np.float32, np.float16])
@pytest.mark.parametrize("channels", [1, 3, 4])
def test_texels_are_the_float64_values_stored_once(ctx, precision, dtype, channels):
    """What a texture stores, read back from GL: each value as float64 would be converted to
    the precision (8-bit: round(clamp(v) · 255), halfway values included), whatever the input's
    float type; RGB gets an alpha of 1."""
    rng = np.random.default_rng(channels)
    a = (rng.random((5, 7, channels)) * 1.4 - 0.2).astype(dtype)
    a.flat[:4] = [0.5 / 255, 127.5 / 255, 1.0, 0.0]
    tex = Texture(a, precision=precision)
    got = np.frombuffer(tex.gl.read(), {"float32": np.float32, "float16": np.float16,
                                        "uint8": np.uint8}[precision])
    got = got.reshape(5, 7, 4 if channels == 3 else channels)[::-1]        # GL rows: bottom first
    v = np.asarray(a, dtype=np.float64)
    want = np.round(np.clip(v, 0, 1) * 255).astype(np.uint8) if precision == "uint8" else \
        v.astype(np.float16 if precision == "float16" else np.float32)
    np.testing.assert_array_equal(got[..., :channels], want)
    if channels == 3:
        assert (got[..., 3] == (255 if precision == "uint8" else 1.0)).all()
    tex.release()


@pytest.mark.parametrize("line", [3, 5])
def test_shader_error_names_file_and_line(ctx, line):
    body = ["vec3 shade(vec3 n) {", "    float x = 1.0;", "    return vec3(x);", "}", ""]
    body[line - 1] = "    this is not glsl;"
    student = Source("students/phong.frag", "\n".join(body))
    main = Source("main.frag", "out vec4 c; void main() { c = vec4(shade(vec3(1.0)), 1.0); }")
    with pytest.raises(ShaderError) as e:
        run(Pass(Pipeline((VERT,), (student, main)), Target(2, 2), _quad()))
    assert f"students/phong.frag:{line}" in str(e.value)


def test_version_line_in_student_code_is_explained(ctx):
    with pytest.raises(ShaderError, match="remove the '#version' line"):
        run(Pass(Pipeline((VERT,), (Source("x.frag", "#version 330\nvoid main(){}"),)),
                 Target(2, 2), _quad()))


def test_uniforms_do_not_leak_between_passes(ctx):
    """Uniforms are GL program state: a pass that does not set one sees zero, not the value the
    previous pass with the same pipeline left behind."""
    tex = Texture(np.ones((2, 2, 3)))
    t = Target(4, 4)
    run(Pass(PIPE, t, _quad(2.0), uniforms={"u_color": (0.5, 0.5, 0.5, 1.0)},
             textures={"u_tex": tex}, depth_test=False))
    assert t.read()[2, 2, 0] == 0.5
    run(Pass(PIPE, t, _quad(2.0), textures={"u_tex": tex}, depth_test=False))
    assert t.read()[2, 2, 0] == 0.0


def _tex_level(t, k, h, w) -> np.ndarray:
    """Mip level k of a 2D texture as GL holds it (glGetTexImage: moderngl reads only levels
    its own build_mipmaps made)."""
    import ctypes
    from playground.engine import gpu
    out = np.empty((h, w, 4), np.float32)
    t.gl.use(location=gpu.context().default_texture_unit)
    gpu.gl_function("glPixelStorei", ctypes.c_uint, ctypes.c_int)(0x0D05, 1)   # PACK_ALIGNMENT
    gpu.gl_function("glGetTexImage", ctypes.c_uint, ctypes.c_int, ctypes.c_uint, ctypes.c_uint,
                    ctypes.c_void_p)(0x0DE1, k, 0x1908, 0x1406, out.ctypes.data)  # RGBA, FLOAT
    return out


def test_mipmaps_are_box_averages_made_here():
    """Texture(mipmaps=True): every level down to 1 × 1, each the 2 × 2 mean of the one above
    computed in float64 (read back from GL), the last the whole texture's mean; sides that are
    not powers of two are refused; Sampler("trilinear") samples them. RGB is stored as RGBA
    with alpha 1 at every level (what GL returns for an RGB texture's alpha)."""
    a = np.random.default_rng(0).uniform(0, 1, (8, 16, 3))
    t = Texture(a, mipmaps=True)
    try:
        level = a[::-1]
        for k in range(1, 5):
            h, w = max(level.shape[0] // 2, 1), max(level.shape[1] // 2, 1)
            level = level.reshape(h, level.shape[0] // h, w, level.shape[1] // w, 3).mean((1, 3))
            got = _tex_level(t, k, h, w)
            assert np.abs(got[..., :3] - level).max() < 1e-6, k
            assert (got[..., 3] == 1.0).all(), k
        assert np.abs(level[0, 0] - a.mean((0, 1))).max() < 1e-6
    finally:
        t.release()
    with pytest.raises(ValueError, match="powers of two"):
        Texture(np.zeros((6, 8, 3)), mipmaps=True)


def test_kept_gpu_objects_live_as_long_as_their_pins_and_within_the_bound(monkeypatch):
    """passes.kept: one upload per key and pinned arrays; an entry whose student array is gone
    is released at the next call (its id may be reused), and the least recently used goes past
    the bound — no GL object is left behind either way."""
    import gc
    import numpy as np
    from playground.engine import passes, resources
    monkeypatch.setattr(resources, "KEPT_GPU", 2)
    resources._KEPT.clear()
    before = passes.live_objects().get("Texture", 0)
    a = np.zeros((2, 2))
    made = []
    make = lambda: made.append(1) or passes.Texture(np.ones((2, 2)))   # noqa: E731
    t1 = passes.kept("k", make, pins=(a,))
    assert passes.kept("k", make, pins=(a,)) is t1 and made == [1]
    del a
    gc.collect()
    passes.kept("other", make)                          # the dead entry is released here
    assert passes.live_objects().get("Texture", 0) == before + 1
    passes.kept("third", make)
    passes.kept("fourth", make)                         # "other" goes: the bound is 2
    assert passes.live_objects().get("Texture", 0) == before + 2 and len(made) == 4
    for _, (_, value) in list(resources._KEPT.items()):
        value.release()
    resources._KEPT.clear()


SWITCH = Source("switch.frag", """
uniform int u_which;
uniform vec4 u_color;
uniform float u_gain;
uniform sampler2D u_tex;
in vec2 v_uv;
out vec4 frag_color;
void main() {
    vec4 c = u_which == 1 ? u_color * u_gain : texture(u_tex, v_uv);
    frag_color = c;
}
""")


def test_a_specialised_pipeline_draws_what_its_uniforms_would(ctx):
    """Pipeline.specialised turns the named uniforms into constants (the program has none of
    them left) and draws exactly what the uniform values draw, floats to the bit."""
    from playground.engine.passes import program
    tex = Texture(np.linspace(0, 1, 4 * 4 * 3).reshape(4, 4, 3))
    plain = Pipeline((VERT,), (SWITCH,))
    values = {"u_which": 1, "u_color": (0.1, 0.7, 1.0 / 3.0, 1.0), "u_gain": 1e-5 * 3.7}
    out = {}
    for name, pipe in (("plain", plain), ("constant", plain.specialised(values))):
        t = Target(8, 8)
        run(Pass(pipe, t, _quad(2.0), uniforms=values, textures={"u_tex": tex}, depth_test=False))
        out[name] = t.read()
        t.release()
    assert np.array_equal(out["plain"], out["constant"])
    assert out["plain"][4, 4, 1] == np.float32(np.float32(0.7) * np.float32(3.7e-5))
    prog = program(plain.specialised(values))
    assert not {"u_which", "u_color", "u_gain", "u_tex"} & set(prog)    # folded: no sampler left
    assert "u_which" in program(plain)
    assert plain.specialised(values).general is plain
    assert plain.specialised({"u_which": 1}).specialised({"u_gain": 2.0}).general is plain


def test_specialised_is_memoised_by_sources_and_values():
    """render() asks for its specialised pipelines on every call: an equal pipeline (the same
    texts, read again) with equal values gets the same object back; other values or another
    text a pipeline of their own; an error is raised again, not remembered."""
    plain = Pipeline((VERT,), (SWITCH,))
    again = Pipeline((VERT,), (Source(SWITCH.name, "".join(SWITCH.text)),))
    a = plain.specialised({"u_which": 1, "u_gain": 2.0})
    assert again.specialised({"u_gain": 2.0, "u_which": 1}) is a
    assert plain.specialised({"u_which": 2, "u_gain": 2.0}) is not a
    edited = Pipeline((VERT,), (Source(SWITCH.name, SWITCH.text + "\n// edited"),))
    assert edited.specialised({"u_which": 1, "u_gain": 2.0}).fragment[0].text.endswith("edited")
    assert plain.specialised({"u_which": 1, "u_gain": 2}) is not a          # an int, not 2.0
    assert plain.specialised({"u_which": 1, "u_color": [0.1, 0.2, 0.3, 1.0]}).fragment[0].text \
        == plain.specialised({"u_which": 1, "u_color": (0.1, 0.2, 0.3, 1.0)}).fragment[0].text
    for _ in range(2):
        with pytest.raises(ValueError, match="no 'uniform TYPE u_missing;'"):
            plain.specialised({"u_missing": 1})


def test_a_student_declaring_a_specialised_uniform_again_is_told_which_files():
    """A student's file that declares a uniform the lesson declares (and a scene fixes) gets
    the shader error a compile would give, naming the files, not an internal error."""
    mine = Source("lessons/x/starter/mine.frag",
                  "uniform int u_which;\nvec3 f() { return vec3(0); }")
    with pytest.raises(ShaderError, match=r"mine\.frag, switch\.frag: uniform u_which is "
                       r"declared 2 times; remove your declaration"):
        Pipeline((VERT,), (mine, SWITCH)).specialised({"u_which": 1})


@pytest.mark.parametrize("values, says", [
    ({"u_missing": 1}, "has no 'uniform TYPE u_missing;'"),
    ({"u_color": (1.0, 2.0)}, "u_color (vec4) cannot be the constant"),
    ({"u_gain": float("nan")}, "u_gain (float) cannot be the constant"),
    ({"u_tex": 0}, "u_tex (sampler2D) cannot be the constant"),
])
def test_specialising_what_is_not_a_plain_uniform_is_an_error(values, says):
    with pytest.raises(ValueError, match=re.escape(says)):
        Pipeline((VERT,), (SWITCH,)).specialised(values)


def test_a_released_target_is_reused_by_the_next_of_its_size_and_format(ctx):
    """Lessons make a target per render: the framebuffer of a released one serves the next of
    the same size, format and depth (none made per re-render), at most SPARE_TARGETS kept."""
    from playground.engine import passes
    tex = Texture(np.ones((2, 2, 3)))
    first = Target(24, 16)
    fbo = first.fbo
    first.release()
    again = Target(24, 16)
    assert again.fbo is fbo and Target(24, 16, depth=False).fbo is not fbo
    assert Target(24, 16, "uint8").fbo is not fbo
    run(Pass(PIPE, again, _quad(2.0), uniforms={"u_color": (0.25, 0.5, 1.0, 1.0)},
             textures={"u_tex": tex}, depth_test=False))
    np.testing.assert_array_equal(again.read()[8, 12], [0.25, 0.5, 1.0, 1.0])
    many = [Target(8 + i, 8) for i in range(3 * passes.SPARE_TARGETS)]
    for t in many:
        t.release()
    assert len(passes._SPARE_TARGETS) == passes.SPARE_TARGETS
    freed = [type(t.fbo.mglo).__name__ == "InvalidObject" for t in many]
    assert all(freed[:-passes.SPARE_TARGETS]) and not any(freed[-passes.SPARE_TARGETS:])


@pytest.mark.parametrize("precision, tol", [("float32", 1e-6), ("float16", 5e-4)])
def test_a_texture_array_holds_each_layers_own_float64_mip_levels(ctx, precision, tol):
    """TextureArray: a layer is chosen by the third coordinate, every mip level of every layer
    is the float64 box mean of its own texels (written here, not by the driver), and the
    layers do not mix at any level."""
    from playground.engine.passes import TextureArray
    layers = np.random.default_rng(1).random((2, 8, 16, 3))
    layers[1] += 10.0                       # a mixed level would show at once
    arr = TextureArray(layers, precision=precision, mipmaps=True)
    frag = Source("array.frag", """
uniform sampler2DArray u_a;
uniform float u_layer;
uniform float u_lod;
out vec4 frag_color;
void main() {
    vec2 st = gl_FragCoord.xy / vec2(16.0, 8.0) * exp2(u_lod);
    frag_color = vec4(textureLod(u_a, vec3(st, u_layer), u_lod).rgb, 1.0);
}""")
    pipe = Pipeline((render.FULLSCREEN_VERT,), (frag,))
    for layer in (0, 1):
        for lod in (0, 1, 3, 4):
            h, w = max(8 >> lod, 1), max(16 >> lod, 1)
            t = Target(w, h, depth=False)
            run(Pass(pipe, t, render.fullscreen_quad(), depth_test=False,
                     textures={"u_a": (arr, Sampler("trilinear"))},
                     uniforms={"u_layer": float(layer), "u_lod": float(lod)}))
            got = t.read()[..., :3]
            t.release()
            want = layers[layer].reshape(h, 8 // h, w, 16 // w, 3).mean(axis=(1, 3))
            np.testing.assert_allclose(got, want, rtol=tol, atol=tol, err_msg=f"{layer} {lod}")
    arr.release()
    with pytest.raises(ValueError, match="powers of two"):
        TextureArray(np.zeros((2, 6, 8, 3)), mipmaps=True)
    with pytest.raises(ValueError, match=r"\(L, H, W"):
        TextureArray(np.zeros((8, 3)))


def test_per_vertex_extras_upload_only_themselves_and_leave_the_mesh_drawable(ctx):
    """gpu_geometry(mesh, a_texcoord0=...) shares the cached mesh's buffers and triangles: only
    the extra attribute is a new buffer, released with the transient geometry, after which
    the mesh still draws."""
    mesh = geometry.quad(2.0, 2.0)
    base = render.gpu_geometry(mesh)
    extra = render.gpu_geometry(mesh, a_texcoord0=np.zeros((len(mesh.positions), 2)))
    assert extra.transient and not base.transient and extra.ibo is base.ibo
    assert all(extra.buffers[k][0] is base.buffers[k][0] for k in base.buffers)
    assert extra.buffers["a_texcoord0"][0] not in [b for b, _ in base.buffers.values()]
    extra.release()
    target, tex = Target(4, 4), Texture(np.ones((2, 2, 3)))
    run(Pass(PIPE, target, base, uniforms={"u_color": (0.5, 0.25, 1.0, 1.0)},
             textures={"u_tex": tex}, depth_test=False))
    np.testing.assert_array_equal(target.read()[2, 2], [0.5, 0.25, 1.0, 1.0])
