"""playground.optics.mapbuild: box-filtered environment maps, the guard band, bad environments; and the
GL side of cube maps (CubeTexture, seamless state, the border sampler)."""
import numpy as np
import pytest

from playground.optics import envmap as E
from playground.optics import environment as V
from playground.engine import geometry, images, render, scene
from playground.optics import mapbuild as M
from playground.engine.passes import (CubeTexture, Pass, Pipeline, Sampler, Source, Target, Texture, run)

RNG = np.random.default_rng(5)


@pytest.mark.parametrize("kind", E.KINDS)
def test_one_sample_is_the_texel_centre(kind):
    """samples = 1 is point sampling at the texel centres of playground.optics.envmap's layout."""
    m = M.build(kind, V.default_environment, 16, 1)
    d, inside = E.texel_dirs(kind, 16)
    np.testing.assert_allclose(m[inside], V.default_environment(d[inside]), rtol=1e-6)


@pytest.mark.parametrize("kind", E.KINDS)
def test_box_filter_is_the_mean_of_its_sub_samples(kind):
    """Each texel is the plain mean of a samples × samples grid inside it: a linear function
    of (s, t) is reproduced at the texel centre, and nothing leaves the range it covers."""
    d, valid = M.sample_dirs(kind, 8, 4)
    assert valid.all() and d.shape[-2] == 16
    np.testing.assert_allclose(np.linalg.norm(d, axis=-1), 1, atol=1e-12)
    smooth = lambda x: np.repeat(1.5 + x @ np.array([[0.3, -0.2, 0.4]]).T, 3, -1)   # noqa: E731
    m = M.build(kind, smooth, 8, 4)
    np.testing.assert_allclose(m, smooth(d.reshape(-1, 3)).reshape(d.shape).mean(-2), rtol=1e-6)
    sun = M.build(kind, V.default_environment, 8, 4)
    assert sun.min() > 0 and sun.max() <= V.SUN_RADIANCE.max()


def test_guard_band_continues_into_the_other_half():
    """Past the rim the front half holds the back half's directions: front (x, y) with ρ > 1 is
    the back half's (x, y)/ρ² (the paraboloid's inversion), so the seam has no edge."""
    d, _ = M.sample_dirs("paraboloid", 32, 1)
    s = (np.arange(32) + 0.5) / 32
    x, y = np.meshgrid(2 * s - 1, 2 * s[::-1] - 1)
    rho2 = x * x + y * y
    out = rho2 > 1
    back = E.paraboloid_dir(1, (x[out] / rho2[out] + 1) / 2, (y[out] / rho2[out] + 1) / 2)
    np.testing.assert_allclose(d[0][out][:, 0], back, atol=1e-12)
    assert (d[0][out][:, 0, 2] < 0).all() and (d[1][out][:, 0, 2] > 0).all()
    bare = M.build("paraboloid", V.default_environment, 32, 3, guard=False)
    full = M.build("paraboloid", V.default_environment, 32, 3)
    outside = ~M.sample_dirs("paraboloid", 32, 3, guard=False)[1].any(-1)    # no sub-sample in
    assert outside[0].sum() > 100
    assert (bare[outside] == 0).all() and (full[outside] > 0).all()
    inner = rho2 < (1 - 3 / 32) ** 2
    np.testing.assert_array_equal(bare[:, inner], full[:, inner])


def test_sphere_map_past_the_rim_is_minus_z():
    d, _ = M.sample_dirs("sphere", 16, 2)
    s = (np.arange(16) + 0.5) / 16
    far = np.hypot(*np.meshgrid(2 * s - 1, 2 * s - 1)) > 1 + 2 / 16
    np.testing.assert_allclose(d[far], np.broadcast_to([0, 0, -1.0], d[far].shape), atol=1e-7)


def test_eye_to_world_rotates_the_map():
    """A sphere map made for a view is the world-space map seen from that view: built with
    eye_to_world = R, its texel directions are R times those of the unrotated map."""
    q, _ = np.linalg.qr(RNG.normal(size=(3, 3)))
    env = lambda x: np.abs(x) + 0.1                                 # noqa: E731
    d, _ = M.sample_dirs("sphere", 8, 2)
    np.testing.assert_allclose(M.build("sphere", env, 8, 2, eye_to_world=q),
                               env(d @ q.T).mean(-2), rtol=1e-6)


@pytest.mark.parametrize("bad,match", [
    (lambda d: np.ones((len(d), 4)), r"shape \(N, 3\)"),
    (lambda d: np.full((len(d), 3), np.nan), "NaN, Inf or negative"),
    (lambda d: -np.ones((len(d), 3)), "NaN, Inf or negative"),
])
def test_bad_environment_raises(bad, match):
    with pytest.raises(ValueError, match=match):
        M.build("cube", bad, 4, 1)
    with pytest.raises(ValueError, match="samples"):
        M.build("cube", V.default_environment, 4, 0)
    with pytest.raises(ValueError, match="eye_to_world"):
        M.build("sphere", V.default_environment, 4, 1, eye_to_world=np.eye(4))


def test_chunks_do_not_change_the_result(monkeypatch):
    a = M.build("paraboloid", V.default_environment, 16, 3)
    monkeypatch.setattr(M, "CHUNK", 1000)
    np.testing.assert_array_equal(M.build("paraboloid", V.default_environment, 16, 3), a)


def test_latlong_environment_reproduces_the_procedural_one():
    """A 512 × 1024 bake of the default environment, resampled into a paraboloid map, is close to
    the map built from the function itself (the bake's own blur aside)."""
    d, _ = E.texel_dirs("latlong", 512)
    bake = V.default_environment(d)
    a = M.build("paraboloid", V.latlong_env(bake), 32, 3)
    b = M.build("paraboloid", V.default_environment, 32, 3)
    rel = np.abs(a - b) / (b + 0.05)
    assert np.median(rel) < 0.01 and np.mean(rel < 0.05) > 0.9


def test_real_hdri_builds_finite_maps(shared_data):
    img = images.load_latlong(shared_data / "royal_esplanade_1k.hdr")
    for kind in ("cube", "paraboloid", "sphere"):
        m = M.build(kind, V.latlong_env(img), 32, 2)
        assert np.isfinite(m).all() and m.min() >= 0 and m.max() <= img.max() * (1 + 1e-6)


# --- cube maps on the GPU -------------------------------------------------------------------------

CUBE_FRAG = """uniform samplerCube u_cube; uniform sampler2D u_dirs; out vec4 frag_color;
void main() { frag_color = texture(u_cube, texelFetch(u_dirs, ivec2(gl_FragCoord.xy), 0).xyz); }"""
PIPE = Pipeline((Source.file(render.SHADERS / "fullscreen.vert"),), (Source("cube.frag", CUBE_FRAG),))


def _sample(cube, dirs, sampler):
    target = Target(len(dirs), 1, depth=False)
    d = Texture(np.asarray(dirs, np.float32)[None])
    try:
        run(Pass(PIPE, target, render.gpu_geometry(geometry.quad(2.0, 2.0)), depth_test=False,
                 textures={"u_cube": (cube, sampler), "u_dirs": (d, Sampler("nearest"))}))
        return target.read()[0]
    finally:
        target.release()
        d.release()


@pytest.mark.parametrize("precision", ["float32", "float16", "uint8"])
def test_cube_texture_faces_and_orientation(ctx, precision):
    """Faces labelled (face, column, row) / 8, read with NEAREST: GL's face and texel are those
    of cube_map_coords, in every precision."""
    res = 8
    f, i, j = np.meshgrid(np.arange(6), np.arange(res), np.arange(res), indexing="ij")
    faces = np.stack([f / 8, j / 8, i / 8, np.ones_like(f / 8)], -1)
    cube = CubeTexture(faces, precision)
    dirs = E.directions(RNG.normal(size=(500, 3)))
    got = _sample(cube, dirs, Sampler("nearest")).astype(np.float64)   # normalised, any format
    cube.release()
    face, s, t = E.cube_map_coords(dirs)
    fs, ft = s * res, t * res
    away = (np.abs(fs - np.round(fs)) > 1e-3) & (np.abs(ft - np.round(ft)) > 1e-3)
    want = np.stack([face, np.minimum(fs.astype(int), res - 1),
                     np.minimum(ft.astype(int), res - 1)], -1) / 8
    np.testing.assert_allclose(got[away, :3], want[away], atol=2 / 255)


def test_seamless_is_per_pass_and_reset(ctx):
    """Seamless off clamps at a face edge, on blends the faces; a pass that turns it off leaves
    the context seamless again (run() leaves no state behind). Two cube maps of one pass must
    agree."""
    faces = np.zeros((6, 4, 4, 3))
    faces[0] = 1.0                                    # +X white, the rest black
    cube = CubeTexture(faces)
    edge = [[1.0, 0.99, 0.3], [1.0, 0.3, 0.2]]        # next to +X's edge with +Y; well inside
    on = _sample(cube, edge, Sampler())
    off = _sample(cube, edge, Sampler(seamless=False))
    again = _sample(cube, edge, Sampler())
    assert on[1, 0] == off[1, 0] == 1.0
    assert off[0, 0] == 1.0 and 0.4 < on[0, 0] < 0.9
    np.testing.assert_array_equal(again, on)
    with pytest.raises(ValueError, match="agree"):
        run(Pass(PIPE, Target(1, 1, depth=False), render.gpu_geometry(geometry.quad(2.0, 2.0)),
                 textures={"u_cube": (cube, Sampler()), "u_b": (cube, Sampler(seamless=False))}))
    cube.release()


def test_border_sampler_is_transparent_outside(ctx):
    frag = """uniform sampler2D u_tex; out vec4 frag_color;
    void main() { frag_color = texture(u_tex, vec2(gl_FragCoord.x - 1.0, 0.5)); }"""
    pipe = Pipeline((Source.file(render.SHADERS / "fullscreen.vert"),), (Source("b.frag", frag),))
    tex = Texture(np.ones((2, 2, 4)))
    out = {}
    for wrap in ("clamp", "border"):
        target = Target(3, 1, depth=False)
        run(Pass(pipe, target, render.gpu_geometry(geometry.quad(2.0, 2.0)), depth_test=False,
                 textures={"u_tex": (tex, Sampler("nearest", wrap))}))
        out[wrap] = target.read()[0, :, 3]
        target.release()
    tex.release()
    # s = −0.5, 0.5, 1.5: outside, inside, outside
    np.testing.assert_array_equal(out["clamp"], [1, 1, 1])
    np.testing.assert_array_equal(out["border"], [0, 1, 0])


def test_mesh_instances_and_scene_extras():
    m = geometry.build({"kind": "sphere", "segments": 8, "rings": 4,
                        "instances": [[-1, 0, 0], [2, 0, 0]]})
    one = geometry.sphere(segments=8, rings=4)
    assert len(m.positions) == 2 * len(one.positions) and len(m.faces) == 2 * len(one.faces)
    np.testing.assert_allclose(m.positions[len(one.positions):] - [2, 0, 0], one.positions, atol=1e-12)
    assert m.faces.max() == len(m.positions) - 1
    sc = scene.from_dict({"technique": "envmaps", "mesh": {"kind": "sphere"},
                          "map": {"kind": "cube", "res": 8}}, "x")
    assert sc.extra == {"map": {"kind": "cube", "res": 8}}
    assert scene.from_dict(sc.to_dict(), "x").extra == sc.extra


def test_irradiance_of_a_white_furnace_and_against_the_texel_by_texel_sum():
    """A constant environment L gives E/π = L within 0.05 % (the cube's exact solid angles sum
    to 4π, the cosine lobe to π); the 2 × 2 grouping stays within 0.2 % of the texel-by-texel
    sum on the lessons' environment, soft sun included."""
    from playground.optics import environment
    white = M.irradiance(np.full((6, 32, 32, 3), 2.5), 8)
    assert np.abs(white / 2.5 - 1).max() < 5e-4           # the horizon cuts texels: 1.5e-4
    radiance = M.build("cube", environment.soft_sun_environment, 64, samples=2)
    grouped, full = M.irradiance(radiance, 16), M.irradiance(radiance, 16, group=1)
    assert np.isfinite(grouped).all() and np.abs(grouped / full - 1).max() < 0.002
    with pytest.raises(ValueError, match="cube map"):
        M.irradiance(np.ones((6, 30, 30, 3)), 8, group=4)


def test_soft_sun_keeps_the_suns_power():
    """The soft sun: the default's power in a σ = 2.5° lobe, no trace of the old disk: within
    15° of the sun both environments hold the same light (Monte Carlo, 400 000 directions
    uniform in solid angle; the old disk is 1 % of them)."""
    from playground.optics import environment as E
    rng = np.random.default_rng(3)
    cos_max = np.cos(np.radians(15))
    z = rng.uniform(cos_max, 1.0, 400_000)
    phi = rng.uniform(0, 2 * np.pi, len(z))
    s = E.SUN_DIRECTION
    a = np.cross(s, [0.0, 1.0, 0.0])
    a /= np.linalg.norm(a)
    b = np.cross(s, a)
    r = np.sqrt(1 - z * z)
    d = z[:, None] * s + (r * np.cos(phi))[:, None] * a + (r * np.sin(phi))[:, None] * b
    soft, default = E.soft_sun_environment(d), E.default_environment(d)
    assert np.allclose(soft.mean(axis=0), default.mean(axis=0), rtol=0.05)
    assert soft.max() < 0.25 * E.SUN_RADIANCE.max() and soft.min() > 0
