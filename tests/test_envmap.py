"""Environment-map parametrisations (playground.optics.envmap) and environments (playground.optics.environment):
round trips, hard cases, exact texel solid angles, the sampling limits, GL's own cube-map lookup,
the procedural default environment and lat-long files.

Tolerances: directions and coordinates round-trip to 1e-12 (float64, well-conditioned cases);
total solid angles are exact up to rounding, checked to 1e-12 relative; per-texel solid angles
agree with adaptive quadrature to 1e-10 relative.
"""
import numpy as np
import pytest

from playground.optics import envmap as E
from playground.optics import environment as V
from playground.engine import images

RNG = np.random.default_rng(1999)
DIRS = RNG.normal(size=(4000, 3))
DIRS /= np.linalg.norm(DIRS, axis=-1, keepdims=True)
AXES = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]], float)
CORNERS = np.array([[x, y, z] for x in (1, -1) for y in (1, -1) for z in (1, -1)], float)
EDGES = np.array([[1, 1, 0], [1, -1, 0], [-1, 0, 1], [0, 1, 1], [0, -1, -1], [1, 0, -1]], float)
HARD = np.concatenate([AXES, CORNERS, EDGES, [[1, 0, -0.0], [0, -1, 0.0], [1e-300, 0, -1],
                                              [1e300, 1e300, 0], [3e-9, -4e-9, -1]]])


def _unit(a):
    a = np.asarray(a, float)
    a = a / np.max(np.abs(a), axis=-1, keepdims=True)        # 1e300 and 1e-300 survive
    return a / np.linalg.norm(a, axis=-1, keepdims=True)


def _forward(kind, r):
    """Each map's coordinates as one tuple: (index, s, t) with index 0 for single-image maps."""
    if kind == "sphere":
        return (np.zeros(np.shape(r)[:-1], int),) + E.sphere_map_coords(r)
    if kind == "latlong":
        return (np.zeros(np.shape(r)[:-1], int),) + E.latlong_coords(r)
    return {"cube": E.cube_map_coords, "paraboloid": E.paraboloid_coords}[kind](r)


def _inverse(kind, i, s, t):
    return {"sphere": lambda i, s, t: E.sphere_map_dir(s, t), "cube": E.cube_map_dir,
            "paraboloid": E.paraboloid_dir,
            "latlong": lambda i, s, t: E.latlong_dir(s, t)}[kind](i, s, t)


# --- round trips ----------------------------------------------------------------------------------

@pytest.mark.parametrize("kind", E.KINDS)
def test_dir_coords_dir_round_trip(kind):
    raw = np.concatenate([DIRS, HARD])
    r = _unit(raw)
    if kind == "sphere":        # the rim is one point, −z: near it the inverse is ill-conditioned
        raw, r = raw[r[:, 2] > -0.999], r[r[:, 2] > -0.999]
    i, s, t = _forward(kind, raw)                 # not normalised: the functions do it
    assert np.isfinite(s).all() and np.isfinite(t).all()
    assert (s >= 0).all() and (s <= 1).all() and (t >= 0).all() and (t <= 1).all()
    np.testing.assert_allclose(_inverse(kind, i, s, t), r, atol=1e-12)


@pytest.mark.parametrize("kind", E.KINDS)
def test_coords_dir_coords_round_trip(kind):
    n = 3000
    s, t = RNG.uniform(0, 1, n), RNG.uniform(0, 1, n)
    i = RNG.integers(0, {"cube": 6, "paraboloid": 2}.get(kind, 1), n)
    if kind in ("sphere", "paraboloid"):
        keep = (2 * s - 1) ** 2 + (2 * t - 1) ** 2 <= (0.99 if kind == "sphere" else 1.0)
        i, s, t = i[keep], s[keep], t[keep]
    j, s2, t2 = _forward(kind, _inverse(kind, i, s, t))
    np.testing.assert_array_equal(j, i)
    np.testing.assert_allclose(s2, s, atol=1e-12)
    np.testing.assert_allclose(t2, t, atol=1e-12)


def test_sphere_map_is_gl_texgen():
    """The GL formula literally, m = 2·sqrt(rx² + ry² + (rz + 1)²), away from the singular point."""
    r = DIRS[DIRS[:, 2] > -0.9]
    m = 2 * np.sqrt(r[:, 0] ** 2 + r[:, 1] ** 2 + (r[:, 2] + 1) ** 2)
    s, t = E.sphere_map_coords(r)
    np.testing.assert_allclose(s, r[:, 0] / m + 0.5, atol=1e-14)
    np.testing.assert_allclose(t, r[:, 1] / m + 0.5, atol=1e-14)


def test_sphere_map_hard_cases():
    assert E.sphere_map_coords([0, 0, 1]) == (0.5, 0.5)             # centre: r = +z
    assert E.sphere_map_coords([0, 0, -1]) == (1.0, 0.5)            # singular point: rim, +x side
    assert E.sphere_map_coords([-0.0, 0.0, -1]) == (1.0, 0.5)
    s, t = E.sphere_map_coords([[1e-300, 0, -1], [0, -3e-9, -1], [-1e-12, 1e-12, -1]])
    # on the rim, each in its own azimuth
    np.testing.assert_allclose(s, [1.0, 0.5, 0.5 - 0.5 / np.sqrt(2)], atol=1e-12)
    np.testing.assert_allclose(t, [0.5, 0.0, 0.5 + 0.5 / np.sqrt(2)], atol=1e-12)
    rim = np.linspace(0, 2 * np.pi, 13)
    np.testing.assert_allclose(E.sphere_map_dir(0.5 + 0.5 * np.cos(rim), 0.5 + 0.5 * np.sin(rim)),
                               np.tile([0, 0, -1.0], (13, 1)), atol=1e-7)
    # the map is equal-area: the hemisphere r_z > 0 fills the disk of radius sin(45°)/2
    s, t = E.sphere_map_coords([[1, 0, 0], [0, 1, 0]])
    np.testing.assert_allclose([s[0] - 0.5, t[1] - 0.5], [0.5 * np.sqrt(0.5)] * 2, atol=1e-15)


def test_cube_map_table_and_ties():
    face, s, t = E.cube_map_coords(AXES)
    np.testing.assert_array_equal(face, np.arange(6))
    assert (s == 0.5).all() and (t == 0.5).all()
    # one point per face, off centre, against the spec's table written out by hand
    for f in range(6):
        r = AXES[f] * 2 + [0.3, -0.2, 0.1]
        ma = abs(r[f // 2])
        sc_tc = {0: (-r[2], -r[1]), 1: (r[2], -r[1]), 2: (r[0], r[2]), 3: (r[0], -r[2]),
                 4: (r[0], -r[1]), 5: (-r[0], -r[1])}[f]
        face, s, t = E.cube_map_coords(r)
        assert face == f
        np.testing.assert_allclose((s, t), (np.array(sc_tc) / ma + 1) / 2, atol=1e-15)
    # ties: x over y over z, on the edges and corners; both faces give the same direction
    face, s, t = E.cube_map_coords(CORNERS)
    np.testing.assert_array_equal(face, [0, 0, 0, 0, 1, 1, 1, 1])
    assert set(np.concatenate([s, t])) <= {0.0, 1.0}
    np.testing.assert_allclose(E.cube_map_dir(face, s, t), _unit(CORNERS), atol=1e-15)
    face, s, t = E.cube_map_coords(EDGES)
    np.testing.assert_array_equal(face, [0, 0, 1, 2, 3, 0])
    np.testing.assert_allclose(E.cube_map_dir(face, s, t), _unit(EDGES), atol=1e-15)
    np.testing.assert_array_equal(E.cube_map_coords([[1, 1, 1], [2, 2, 2]])[0], [0, 0])


def test_paraboloid_rim_and_poles():
    half, s, t = E.paraboloid_coords([[0, 0, 1], [0, 0, -1], [1, 0, 0], [0, -1, 0], [1, 0, -0.0],
                                      [0.6, 0.8, 0.0]])
    np.testing.assert_array_equal(half, [0, 1, 0, 0, 0, 0])          # the rim is the front's
    np.testing.assert_allclose(s, [0.5, 0.5, 1.0, 0.5, 1.0, 0.8], atol=1e-15)
    np.testing.assert_allclose(t, [0.5, 0.5, 0.5, 0.0, 0.5, 0.9], atol=1e-15)
    # the back half is not mirrored: a direction just behind the rim has (nearly) the same (s, t)
    h1, s1, t1 = E.paraboloid_coords([0.6, 0.8, -1e-9])
    assert h1 == 1 and abs(s1 - 0.8) < 1e-8 and abs(t1 - 0.9) < 1e-8
    # a back-half rim texel maps to r_z = 0, which is on the front, at the very same (s, t)
    r = E.paraboloid_dir(1, 0.8, 0.9)
    assert abs(r[2]) < 1e-15 and E.paraboloid_coords(r)[1:] == pytest.approx((0.8, 0.9), abs=1e-15)
    # f(x, y) = ½ − ½(x² + y²): its normal at (x, y) reflects the axis view into r
    x, y = 0.3, -0.5
    n = _unit([x, y, 1.0])                         # gradient of z − f(x, y)
    r = E.reflect([0, 0, 1.0], n)
    np.testing.assert_allclose(E.paraboloid_dir(0, (x + 1) / 2, (y + 1) / 2), r, atol=1e-15)


def test_latlong_convention():
    u, v = E.latlong_coords([[0, 0, -1], [1, 0, 0], [0, 0, 1], [-1, 0, 0], [0, 1, 0], [0, -1, 0]])
    np.testing.assert_allclose(u, [0.5, 0.75, 0.0, 0.25, 0.5, 0.5], atol=1e-15)
    np.testing.assert_allclose(v, [0.5, 0.5, 0.5, 0.5, 0.0, 1.0], atol=1e-15)
    assert (E.latlong_coords(DIRS)[0] < 1).all()
    np.testing.assert_allclose(E.latlong_dir(1.0, 0.3), E.latlong_dir(0.0, 0.3), atol=1e-15)
    # the seam: u grows from −z towards +x and reaches 1 at +z, where it starts again at 0
    u, _ = E.latlong_coords([[1e-9, 0, 1], [-1e-9, 0, 1]])
    assert u[0] > 1 - 1e-9 and u[1] < 1e-9
    # near the poles atan2 keeps v exact where acos would lose half the digits
    assert E.latlong_coords([1e-10, 1, 0])[1] == pytest.approx(1e-10 / np.pi, rel=1e-12)


@pytest.mark.parametrize("kind", E.KINDS)
def test_bad_directions_raise(kind):
    for bad in ([0, 0, 0], [np.nan, 0, 1], [np.inf, 0, 0], [[1, 0, 0], [0, 0, 0]]):
        with pytest.raises(ValueError, match="zero vector|NaN or Inf"):
            _forward(kind, bad)
    with pytest.raises(ValueError, match=r"shape \(\.\.\., 3\)"):
        _forward(kind, [1.0, 0.0])


def test_bad_coordinates_raise():
    with pytest.raises(ValueError, match="disk"):
        E.sphere_map_dir(0.0, 0.0)
    with pytest.raises(ValueError, match="disk"):
        E.paraboloid_dir(0, 0.95, 0.95)
    with pytest.raises(ValueError, match=r"\[0, 1\]"):
        E.cube_map_dir(0, 1.1, 0.5)
    with pytest.raises(ValueError, match="0..5"):
        E.cube_map_dir(6, 0.5, 0.5)
    with pytest.raises(ValueError, match="0..1"):
        E.paraboloid_dir(2, 0.5, 0.5)
    with pytest.raises(ValueError, match="v must"):
        E.latlong_dir(0.5, 1.5)
    with pytest.raises(ValueError, match="NaN"):
        E.cube_map_dir(0, np.nan, 0.5)
    # rounding just outside the domain is accepted and clamped
    assert np.isfinite(E.sphere_map_dir(1 + 1e-12, 0.5)).all()
    assert np.isfinite(E.cube_map_dir(0, -1e-12, 1 + 1e-12)).all()


def test_reflect_and_glsl_sign():
    n = DIRS[:100]
    v = DIRS[100:200] * np.sign(np.sum(DIRS[100:200] * n, -1, keepdims=True))   # v on n's side
    r = E.reflect(v, n)
    np.testing.assert_allclose(np.linalg.norm(r, axis=-1), 1, atol=1e-14)
    np.testing.assert_allclose(np.sum(r * n, -1), np.sum(v * n, -1), atol=1e-14)  # mirror angle
    np.testing.assert_allclose(np.linalg.det(np.stack([v, n, r], -2)), 0, atol=1e-13)  # coplanar
    glsl = lambda i, nn: i - 2 * np.sum(nn * i, -1, keepdims=True) * nn   # GLSL reflect(I, N)
    np.testing.assert_allclose(glsl(-v, n), r, atol=1e-15)
    np.testing.assert_allclose(glsl(v, n), -r, atol=1e-15)           # the sign error it invites
    np.testing.assert_array_equal(E.reflect([0, 0, 1.0], [0, 0, 1.0]), [0, 0, 1.0])


# --- texel grids, solid angles, sampling limits ------------------------------------------------

@pytest.mark.parametrize("kind", E.KINDS)
def test_texel_dirs_land_on_texel_centres(kind):
    res = 8
    d, inside = E.texel_dirs(kind, res)
    shape = {"cube": (6, res, res), "paraboloid": (2, res, res), "sphere": (res, res),
             "latlong": (res, 2 * res)}[kind]
    assert d.shape == shape + (3,) and inside.shape == shape and np.isfinite(d).all()
    i, s, t = _forward(kind, d[inside])
    c = (np.arange(res) + 0.5) / res
    rows, cols = np.indices(shape[-2:])
    idx = np.indices(shape)[0]
    if kind == "cube":
        es, et = c[cols], c[rows]                      # GL cube faces: row i is t = (i + ½)/res
    elif kind == "latlong":
        es, et = ((np.arange(2 * res) + 0.5) / (2 * res))[cols], c[rows]
    else:
        es, et = c[cols], c[::-1][rows]                # top row first: row 0 is t near 1
    es, et, idx = (np.broadcast_to(a, shape)[inside] for a in (es, et, idx))
    if kind in ("cube", "paraboloid"):
        np.testing.assert_array_equal(i, idx)
    np.testing.assert_allclose(s, es, atol=1e-12)
    np.testing.assert_allclose(t, et, atol=1e-12)


@pytest.mark.parametrize("res", [1, 2, 3, 7, 64, 257])
def test_total_solid_angles(res):
    """Each cube face 4π/6, each paraboloid half 2π, the sphere map and lat-long 4π (1e-12 rel.)."""
    cube = E.texel_solid_angles("cube", res)
    np.testing.assert_allclose(cube.sum(axis=(1, 2)), 4 * np.pi / 6, rtol=1e-12)
    assert cube.sum() == pytest.approx(4 * np.pi, rel=1e-12)
    para = E.texel_solid_angles("paraboloid", res)
    np.testing.assert_allclose(para.sum(axis=(1, 2)), 2 * np.pi, rtol=1e-12)
    assert E.texel_solid_angles("sphere", res).sum() == pytest.approx(4 * np.pi, rel=1e-12)
    assert E.texel_solid_angles("latlong", res).sum() == pytest.approx(4 * np.pi, rel=1e-12)
    for kind in E.KINDS:
        assert (E.texel_solid_angles(kind, res) >= 0).all()


@pytest.mark.parametrize("kind", ["sphere", "paraboloid"])
def test_disk_texels_match_quadrature(kind):
    """Every texel of a 6 × 6 disk map, rim-cut ones included, against scipy's dblquad."""
    from scipy.integrate import dblquad
    res = 6
    f = (lambda y, x: 4.0) if kind == "sphere" else (lambda y, x: 4.0 / (1 + x * x + y * y) ** 2)
    omega = E.texel_solid_angles(kind, res)
    omega = omega if kind == "sphere" else omega[0]
    e = 2 * np.arange(res + 1) / res - 1
    for i in range(res):
        for j in range(res):
            x0, x1, y0, y1 = e[j], e[j + 1], e[res - i - 1], e[res - i]
            lo = lambda x: max(y0, -np.sqrt(max(1 - x * x, 0)))
            hi = lambda x: max(lo(x), min(y1, np.sqrt(max(1 - x * x, 0))))
            ref = dblquad(f, max(x0, -1), min(x1, 1), lo, hi, epsabs=1e-13, epsrel=1e-12)[0]
            assert omega[i, j] == pytest.approx(ref, rel=1e-10, abs=1e-13), (i, j)


def test_cube_and_latlong_texels_match_quadrature():
    from scipy.integrate import dblquad
    res = 5
    cube = E.texel_solid_angles("cube", res)[3]
    e = 2 * np.arange(res + 1) / res - 1
    for i, j in [(0, 0), (2, 2), (4, 1), (1, 3)]:
        ref = dblquad(lambda y, x: (1 + x * x + y * y) ** -1.5, e[j], e[j + 1], e[i], e[i + 1],
                      epsabs=1e-14)[0]
        assert cube[i, j] == pytest.approx(ref, rel=1e-11)
    ll = E.texel_solid_angles("latlong", res)
    th = np.pi * np.arange(res + 1) / res
    np.testing.assert_allclose(ll[:, 0], np.pi / res * (np.cos(th[:-1]) - np.cos(th[1:])),
                               rtol=1e-12)


def _stats(kind, resolutions=(16, 64, 256, 1024)):
    return [E.sampling_stats(kind, r) for r in resolutions]


def test_cube_sampling_limit_is_3_sqrt3():
    st = _stats("cube")
    ratios = [s["solid_angle_ratio"] for s in st]
    assert np.all(np.diff(ratios) > 0) and ratios[-1] < 3 * np.sqrt(3)
    assert ratios[-1] == pytest.approx(3 * np.sqrt(3), rel=3e-3)   # 5.186 at res 1024
    assert st[-1]["max_anisotropy"] == pytest.approx(np.sqrt(3), rel=3e-3)


def test_paraboloid_sampling_limit_is_4():
    st = _stats("paraboloid")
    ratios = [s["solid_angle_ratio"] for s in st]
    assert np.all(np.diff(ratios) > 0) and ratios[-1] < 4
    assert ratios[-1] == pytest.approx(4, rel=3e-3)                # 3.991 at res 1024
    assert all(s["max_anisotropy"] == 1.0 for s in st)             # stereographic: conformal


def test_sphere_map_is_equal_area_but_anisotropic_at_the_rim():
    st = _stats("sphere")
    assert all(abs(s["solid_angle_ratio"] - 1) < 0.01 for s in st)     # interior texels, 1 %
    aniso = [s["max_anisotropy"] for s in st]
    assert np.all(np.diff(aniso) > 0) and aniso[-1] > 1e4              # without bound
    assert all(s["partial_texels"] > 0 for s in st)


def test_latlong_ratio_grows_without_bound():
    st = _stats("latlong")
    ratios = [s["solid_angle_ratio"] for s in st]
    assert np.all(np.diff(ratios) > 0)
    # pole row against equator row: about 2·res/π
    np.testing.assert_allclose(ratios, [2 * s["res"] / np.pi for s in st], rtol=0.03)


@pytest.mark.parametrize("kind", E.KINDS)
def test_anisotropy_and_jacobian_match_finite_differences(kind):
    """texel_anisotropy's closed forms against central differences of the inverse maps, and
    |σ1·σ2| · texel area against the exact texel solid angles (midpoint rule, O(1/res²))."""
    res, h = 64, 1e-6
    d, inside = E.texel_dirs(kind, res)
    i, s, t = (a[inside] for a in _forward(kind, d))
    scale = (2.0, 1.0) if kind == "latlong" else (1.0, 1.0)      # square texels: d/d(2u, v)
    keep = (np.minimum(s, t) > 2 * h) & (np.maximum(s, t) < 1 - 2 * h)
    if kind in ("sphere", "paraboloid"):
        keep &= (2 * s - 1) ** 2 + (2 * t - 1) ** 2 < 0.95
    i, s, t = i[keep], s[keep], t[keep]
    js = (_inverse(kind, i, s + h, t) - _inverse(kind, i, s - h, t)) / (2 * h) / scale[0]
    jt = (_inverse(kind, i, s, t + h) - _inverse(kind, i, s, t - h)) / (2 * h) / scale[1]
    g = np.stack([np.sum(js * js, -1), np.sum(js * jt, -1), np.sum(jt * jt, -1)])
    mean, dev = (g[0] + g[2]) / 2, np.sqrt(((g[0] - g[2]) / 2) ** 2 + g[1] ** 2)
    sig_max, sig_min = np.sqrt(mean + dev), np.sqrt(mean - dev)
    np.testing.assert_allclose(sig_max / sig_min, E.texel_anisotropy(kind, res)[inside][keep],
                               rtol=1e-5)
    area = (1 / res) ** 2 * (0.5 if kind == "latlong" else 1.0)      # a texel in (s, t)
    omega = E.texel_solid_angles(kind, res)[inside][keep]
    np.testing.assert_allclose(sig_max * sig_min * scale[0] * area, omega, rtol=2e-3)


def test_sampling_stats_fields():
    st = E.sampling_stats("sphere", 32)
    assert set(st) >= {"total_solid_angle", "solid_angle_ratio", "max_anisotropy", "texels",
                       "partial_texels", "min_solid_angle", "max_solid_angle"}
    with pytest.raises(ValueError, match="res >= 3"):
        E.sampling_stats("paraboloid", 2)
    with pytest.raises(ValueError, match="kind"):
        E.sampling_stats("octahedral", 8)


# --- the cube map against GL's own lookup -------------------------------------------------------

CUBE_FRAG = """
uniform samplerCube u_cube;
uniform sampler2D u_dirs;
out vec4 frag_color;
void main() {
    vec3 d = texelFetch(u_dirs, ivec2(int(gl_FragCoord.x), 0), 0).xyz;
    frag_color = texture(u_cube, d);
}
"""


class _Bound:
    """What playground.engine.passes.run needs of a texture (``.gl``), for a moderngl cube texture."""
    def __init__(self, gl):
        self.gl = gl


def test_cube_faces_match_gl_sampling(ctx):
    """A cube map whose texels hold (face, column, row), read with NEAREST by GL for 3000
    directions: GL's face and texel are those cube_map_coords and cube_faces_to_gl predict."""
    from playground.engine import geometry, render
    from playground.engine.passes import Pass, Pipeline, Sampler, Source, Target, Texture, run
    res = 16
    faces = np.zeros((6, res, res, 4))
    faces[..., 0] = np.arange(6)[:, None, None]
    faces[..., 1] = np.arange(res)[None, None, :]                   # column: s index
    faces[..., 2] = np.arange(res)[None, :, None]                   # row as uploaded: t index
    faces[..., 3] = 1.0
    cube = ctx.texture_cube((res, res), 4, E.cube_faces_to_gl(faces), dtype="f4")
    dirs = np.concatenate([DIRS[:2994], AXES + [0.11, 0.23, 0.37]]).astype(np.float32)
    n = len(dirs)
    pipe = Pipeline((Source.file(render.SHADERS / "fullscreen.vert"),),
                    (Source("cube.frag", CUBE_FRAG),))
    target = Target(n, 1, depth=False)
    run(Pass(pipe, target, render.gpu_geometry(geometry.quad(2.0, 2.0)),
             textures={"u_cube": (_Bound(cube), Sampler("nearest")),
                       "u_dirs": (Texture(dirs[None]), Sampler("nearest"))}, depth_test=False))
    got = target.read()[0]
    cube.release()

    r = dirs.astype(np.float64)                                     # exactly what GL was given
    face, s, t = E.cube_map_coords(r)
    a = np.sort(np.abs(r), axis=-1)
    fs, ft = s * res, t * res
    away = ((a[:, 2] - a[:, 1] > 1e-4 * a[:, 2])                    # a clear major axis
            & (np.abs(fs - np.round(fs)) > 1e-3) & (np.abs(ft - np.round(ft)) > 1e-3))
    assert away.mean() > 0.95 and away[-6:].all()
    want = np.stack([face, np.minimum(fs.astype(int), res - 1),
                     np.minimum(ft.astype(int), res - 1)], -1)
    np.testing.assert_array_equal(got[away, :3], want[away])


# --- the default environment ----------------------------------------------------------------------

def test_default_environment_basics():
    d, _ = E.texel_dirs("latlong", 128)
    env = V.default_environment(d)
    assert env.shape == d.shape and np.isfinite(env).all() and (env > 0).all()
    np.testing.assert_array_equal(env, V.default_environment(d))                  # deterministic
    # brighter towards +y: points of one checker cell, and of two cells alike (same longitude
    # column, same parity) above and below the horizon
    high, low = V.default_environment(E.latlong_dir(0.56, [24 / 180, 43 / 180]))
    assert (high > low).all()
    sky, ground = V.default_environment(E.latlong_dir(0.56, [56 / 180, 146 / 180]))
    assert (sky > 1.5 * ground).all()
    # no texel outside the sun exceeds a few units, every one inside is the sun
    assert env[env.max(-1) < 100].max() < 3


def test_default_environment_sun_where_documented():
    sun = V.SUN_DIRECTION
    assert np.linalg.norm(sun) == pytest.approx(1)
    u, v = E.latlong_coords(sun)
    assert 90 - 180 * v == pytest.approx(35) and 360 * (u - 0.5) == pytest.approx(30)
    np.testing.assert_array_equal(V.default_environment(sun), V.SUN_RADIANCE)
    axis = _unit(np.cross(sun, [0, 1, 0]))

    def tilt(deg):          # rotate the sun direction by deg about an axis perpendicular to it
        a = np.radians(deg)
        return sun * np.cos(a) + np.cross(axis, sun) * np.sin(a)

    assert V.default_environment(tilt(1.4)).min() > 400
    assert V.default_environment(tilt(1.6)).max() < 3
    # the brightest texel of a fine lat-long bake is within a texel of the sun's direction
    d, _ = E.texel_dirs("latlong", 512)
    env = V.default_environment(d).sum(-1)
    best = d.reshape(-1, 3)[np.argmax(env)]
    assert np.degrees(np.arccos(np.clip(best @ sun, -1, 1))) < 1.5


def test_default_environment_grid_shows_cells():
    # across a longitude line the hue changes; across a latitude line the checker flips
    edge = 0.5 + 0.5 / 16                                # the first longitude line right of −z
    a, b = V.default_environment(E.latlong_dir([edge - 0.01, edge + 0.01], [0.3, 0.3]))
    assert np.abs(a / a.sum() - b / b.sum()).max() > 0.02
    line = V.default_environment(E.latlong_dir(edge, 0.3))
    assert line.sum() < 0.5 * min(a.sum(), b.sum())
    # no line on the maps' seams: the paraboloid rim (longitude ±90°), the cube's side edges, −z
    for u in (0.75, 0.25, 0.5, 0.625, 0.875, 0.125, 0.375):
        assert V.default_environment(E.latlong_dir(u, 0.3)).sum() > 0.5 * min(a.sum(), b.sum())


# --- lat-long files and lookups -------------------------------------------------------------------

REAL = {"royal_esplanade_1k.hdr": 342.0, "venice_sunset_1k.hdr": 6496.0,
        "quarry_01_1k.hdr": 86528.0, "blender_studiolight_interior.exr": 33952.0}


@pytest.mark.parametrize("name", sorted(REAL))
def test_load_real_latlong(shared_data, name):
    path = shared_data / name
    if not path.is_file():
        pytest.skip(f"{name} is not in ../shared/data")
    img = images.load_latlong(path)
    assert img.shape == (512, 1024, 3) and img.dtype == np.float32
    assert np.isfinite(img).all() and img.min() >= 0
    assert img.max() == pytest.approx(REAL[name], rel=1e-3)
    if name == "royal_esplanade_1k.hdr":                             # the data README's figures
        np.testing.assert_allclose(img.reshape(-1, 3).mean(0), [2.46, 1.97, 1.20], atol=0.01)
    if name.endswith(".exr"):                # DWAB leaves small negatives; they are clamped to 0
        assert images.read(path).min() < -1e-3 and img.min() == 0.0


def test_load_latlong_errors(tmp_path):
    ok = np.full((8, 16, 3), 0.5, np.float32)
    with pytest.raises(V.EnvironmentMapError, match=r"square\.exr.*twice as wide.*16×16"):
        images.load_latlong(images.write(tmp_path / "square.exr", np.ones((16, 16, 3)), half=False))
    nan = ok.copy()
    nan[3, 5, 1] = np.nan
    with pytest.raises(V.EnvironmentMapError,
                       match=r"nan\.exr: 1 texel.*NaN or Inf.*row 3, column 5.*--fixnan"):
        images.load_latlong(images.write(tmp_path / "nan.exr", nan, half=False))
    neg = ok.copy()
    neg[6, 2, 0] = -0.25
    with pytest.raises(V.EnvironmentMapError,
                       match=r"neg\.exr: 1 texel.*negative.*-0\.25.*row 6, column 2"):
        images.load_latlong(images.write(tmp_path / "neg.exr", neg, half=False))
    dark = np.zeros((8, 16, 3), np.float32)
    dark[1, 1, 2] = -0.01                      # in a black area even −0.01 is not noise
    with pytest.raises(V.EnvironmentMapError, match="negative"):
        images.load_latlong(images.write(tmp_path / "dark.exr", dark, half=False))
    noisy = ok.copy()
    noisy[2, 3, 2], noisy[4, 4, 0] = -5e-4, -0.008     # within 1e-3, and within 2 % of 0.5
    out = images.load_latlong(images.write(tmp_path / "noisy.exr", noisy, half=False))
    assert out.min() == 0.0 and out[2, 3, 2] == 0.0 and out[4, 4, 0] == 0.0
    garbage = tmp_path / "garbage.hdr"
    garbage.write_bytes(b"#?RADIANCE\nthis is not an image\n" * 5)
    with pytest.raises(images.ImageError, match="garbage.hdr"):
        images.load_latlong(garbage)
    with pytest.raises(images.ImageError, match="no such image file"):
        images.load_latlong(tmp_path / "missing.exr")


def test_sample_latlong_centres_seam_and_poles():
    h, w = 8, 16
    img = RNG.uniform(0.1, 1.0, size=(h, w, 3))
    u, v = np.meshgrid((np.arange(w) + 0.5) / w, (np.arange(h) + 0.5) / h)
    np.testing.assert_allclose(V.sample_latlong(img, E.latlong_dir(u, v)), img, atol=1e-12)
    # +z is the seam u = 0: halfway between the last and the first column
    got = V.sample_latlong(img, E.latlong_dir(0.0, 3.5 / h))
    np.testing.assert_allclose(got, (img[3, 0] + img[3, -1]) / 2, atol=1e-12)
    # beyond the first row's centre, v is clamped: the top row itself
    np.testing.assert_allclose(V.sample_latlong(img, E.latlong_dir(2.5 / w, 0.01)), img[0, 2],
                               atol=1e-12)
    # bilinear: exact for a field linear in u and v between texel centres
    lin = np.broadcast_to((3 * u + 2 * v)[..., None], (h, w, 1))
    uu, vv = RNG.uniform(0.5 / w, 1 - 0.5 / w, 50), RNG.uniform(0.5 / h, 1 - 0.5 / h, 50)
    np.testing.assert_allclose(V.sample_latlong(lin, E.latlong_dir(uu, vv))[:, 0], 3 * uu + 2 * vv,
                               atol=1e-12)


def test_sample_latlong_of_baked_default_environment():
    """A 512 × 1024 bake of the default environment, looked up off grid lines and off the sun,
    reproduces it closely (it is piecewise smooth); the sun is found in the bake."""
    d, _ = E.texel_dirs("latlong", 512)
    bake = V.default_environment(d)
    q = DIRS[:500]
    u, v = E.latlong_coords(q)
    theta, phi = 180 * v, 360 * u + 11.25           # degrees; grid lines every 22.5° (phi offset)
    to_line = np.minimum(np.abs(theta - 22.5 * np.round(theta / 22.5)),
                         np.abs(phi - 22.5 * np.round(phi / 22.5)) * np.sin(np.radians(theta)))
    keep = (to_line > 1.2) & (np.abs(90 - theta) > 1.2)   # off lines and horizon by > 2 texels
    keep &= q @ V.SUN_DIRECTION < np.cos(np.radians(3))
    np.testing.assert_allclose(V.sample_latlong(bake, q[keep]), V.default_environment(q[keep]),
                               rtol=0.02)
    assert V.sample_latlong(bake, V.SUN_DIRECTION).min() > 100


# ---- lat-long images from other renderers ---------------------------------------------------------
def _f(d):
    """A smooth environment with a direction in every channel."""
    return np.stack([d[..., 0] + 2, d[..., 1] + 2, d[..., 2] + 2], -1)


def _mitsuba_image(h, w):
    """Mitsuba 3's lat-long layout, from its envmap.cpp (uv_to_direction): texel (row j, column i)
    holds the direction at u = (i + ½)/W, v = j/(H − 1); θ = vπ, φ = 2πu,
    d = (sin φ sin θ, cos θ, −cos φ sin θ)."""
    u = (np.arange(w) + 0.5) / w
    v = np.arange(h) / (h - 1)
    phi, theta = 2 * np.pi * u[None, :], np.pi * v[:, None]
    d = np.stack(np.broadcast_arrays(np.sin(phi) * np.sin(theta), np.cos(theta),
                                     -np.cos(phi) * np.sin(theta)), -1)
    return _f(d)


def _threejs_image(h, w):
    """three.js's layout, from equirectUv(dir) = (atan(z, x)/2π + ½, asin(y)/π + ½) on a flipY
    texture: top-row-first row j is v = 1 − (j + ½)/H, column i is u = (i + ½)/W."""
    u = (np.arange(w) + 0.5) / w
    v = 1 - (np.arange(h) + 0.5) / h
    phi, lat = (u[None, :] - 0.5) * 2 * np.pi, (v[:, None] - 0.5) * np.pi
    d = np.stack(np.broadcast_arrays(np.cos(phi) * np.cos(lat), np.sin(lat),
                                     np.sin(phi) * np.cos(lat)), -1)
    return _f(d)


@pytest.mark.parametrize("convention,make", [("mitsuba", _mitsuba_image),
                                             ("threejs", _threejs_image)])
def test_latlong_conventions_of_other_renderers(convention, make):
    """An image laid out as that renderer's own code reads it, converted, looks up the same
    radiance in every direction here; read as ours (no conversion), it would not."""
    img = make(64, 128)
    dirs = E.directions(np.random.default_rng(7).normal(size=(2000, 3)))
    ours = V.sample_latlong(V.to_playground(img, convention), dirs)
    assert np.abs(ours - _f(dirs)).max() < 0.01
    assert np.abs(V.sample_latlong(img, dirs) - _f(dirs)).max() > 0.5     # the conventions differ
    assert np.array_equal(V.to_playground(img, "playground"), img)
    with pytest.raises(ValueError, match="known: playground, mitsuba, threejs"):
        V.to_playground(img, "blender")
