"""Lesson normal-maps: realistic submissions (each wrong one fails its one check with the fitting
hint, each correct one passes), the hard cases of the issue (exact decoding, renormalisation
after filtering, the zero-vector fallback, mirrored UVs, normals below the surface, maps of the
wrong size or channel count) and the truth against independent closed forms."""
from __future__ import annotations

import copy
from pathlib import Path

import numpy as np
import pytest

from lesson_helpers import Verdicts, copy_solution, edit, get, submission_tests
from playground.checking import lessons, submission
from playground.checking.mutants import read_correct
from playground.checking.sandbox import StudentRun
from playground.checking.submission import Context
from playground.engine import geometry, images

SUBMISSIONS = Path(__file__).resolve().parent / "submissions" / "normal-maps"
LESSON = lessons.get("normal-maps")
NUMERIC = ("tangents", "bump", "shader")
SHARED_MAP = Path(__file__).resolve().parents[1].parent / "shared" / "data" / \
    "rosewood_veneer1_nor_gl_1k.png"

WRONG = {
    "glsl_no_renormalise": ("shader", "normalise the decoded vector"),
    "glsl_y_flipped": ("shader", "y is flipped"),
    "glsl_not_orthogonalised": ("shader", "Gram–Schmidt"),
    "glsl_handedness_ignored": ("shader", "t.w"),
    "glsl_srgb": ("shader", "never through sRGB"),
    "glsl_object_ignored": ("shader", "object-space map as tangent-space"),
    "glsl_always_object": ("shader", "x·T + y·B + z·n"),
    "glsl_no_decode": ("shader", "c·2 - 1"),
    "glsl_transposed": ("shader", "the wrong way"),
    "glsl_tb_swapped": ("shader", "swapped"),
    "glsl_no_fallback": ("shader", "fall back to the geometric normal"),
    "py_not_orthogonalised": ("tangents", "Gram–Schmidt"),
    "py_handedness_ignored": ("tangents", "always +1"),
    "py_w_inverted": ("tangents", "wrong sign"),
    "py_tangent_is_v": ("tangents", "follows v, not u"),
    "py_unnormalised": ("tangents", "unit tangents"),
    "bump_sign": ("bump", "slope's top"),
    "bump_rows_as_v": ("bump", "rows run down"),
    "bump_swapped": ("bump", "u and v are swapped"),
    "bump_strength_ignored": ("bump", "ignore `strength`"),
    "bump_unnormalised": ("bump", "not unit length"),
    "bump_forward": ("bump", "central ones"),
}
IMAGE_HINTS = [
    ("glsl_tb_swapped", "image: sphere_phong_wallpaper", "brighter at the highlight"),
    ("glsl_transposed", "image: torus_ts_wallpaper", "less light"),
]
CORRECT = read_correct(SUBMISSIONS)
verdict = Verdicts(LESSON).get

globals().update(submission_tests(LESSON, SUBMISSIONS, verdict, numeric=NUMERIC, wrong=WRONG,
                                  correct=CORRECT, image_hints=IMAGE_HINTS, hints=WRONG,
                                  starter_hint=("bump", "expected")))


def _solution_ctx():
    return Context(LESSON, LESSON.solution_dir, StudentRun(), [])


def test_enough_wrong_and_correct_submissions():
    """The issue's floor: at least 12 wrong submissions with a fitting hint, 4 correct ones."""
    assert len(WRONG) >= 12 and len(CORRECT) >= 4


# ---- the shader's hard cases, on the GPU ---------------------------------------------------------
def _map_normal(texels, uv, n=(0.0, 0.0, 1.0), t=(1.0, 0.0, 0.0, 1.0), object_space=0):
    k = len(uv)
    return LESSON.module("passes").probe_map_normal(
        _solution_ctx(), np.tile(n, (k, 1)), np.tile(t, (k, 1)), np.asarray(uv, float),
        np.asarray(texels, float), object_space)


def test_decode_is_exact_and_128_is_not_zero():
    """c·2 − 1 on 8-bit codes: 255 → 1, 0 → −1, and 128 → 1/255, not 0 (so an "up" texel
    (128, 128, 255) leans by 0.22°)."""
    texels = np.array([[[128, 128, 255], [255, 128, 128], [0, 128, 128], [128, 0, 128]]]) / 255
    uv = [((i + 0.5) / 4, 0.5) for i in range(4)]
    got = _map_normal(texels, uv, object_space=1)
    m = texels[0] * 2 - 1
    want = m / np.linalg.norm(m, axis=1, keepdims=True)
    assert np.abs(got - want).max() < 1e-5
    assert got[0, 0] == pytest.approx(1 / 255 / np.linalg.norm(m[0]), abs=1e-6)


def test_filtered_texels_are_renormalised_and_zero_falls_back():
    """Halfway between texels 74° apart the filtered vector is 0.8 long, and between opposite
    ones it is zero: the solution returns unit normals, and the geometric normal for the zero."""
    m = np.array([[[0.6, 0.0, 0.8], [-0.6, 0.0, 0.8], [1.0, 0.0, 0.0], [-1.0, 0.0, 0.0]]])
    n = np.array([0.3, 0.4, 0.866])
    got = _map_normal((m + 1) / 2, [(0.25, 0.5), (0.75, 0.5)], n=n, t=(1.0, 0.0, 0.0, 1.0))
    assert np.isfinite(got).all()
    assert np.linalg.norm(got, axis=1) == pytest.approx([1.0, 1.0], abs=1e-5)
    assert np.abs(got[1] - n / np.linalg.norm(n)).max() < 1e-5


def test_normals_below_the_surface_stay_finite_and_below():
    """A texel pointing into the surface (z < 0) is returned as it is, not clamped or NaN."""
    m = np.array([[[0.3, 0.2, -0.93]]])
    got = _map_normal((m + 1) / 2, [(0.5, 0.5)])
    assert np.isfinite(got).all() and got[0, 2] < -0.9


# ---- the truth against closed forms ---------------------------------------------------------------
@pytest.mark.parametrize("kind", ["sphere", "torus", "quad"])
def test_tangent_truth_against_the_parametric_derivative(kind):
    """T = dP/du from the mesh's UVs against the shapes' own parametric derivative (u runs with
    the longitude φ = 2πu on sphere and torus: dP/dφ ∝ (cos φ, 0, −sin φ); x on the quad):
    within 3° (the faces' tangents sit half a segment away), handedness +1 everywhere."""
    truth = LESSON.module("truth")
    m = {"sphere": geometry.sphere(1, 64, 32), "torus": geometry.torus(1, 0.45, 64, 32),
         "quad": geometry.quad()}[kind]
    frames = truth.tangent_truth(m.positions, m.normals, m.uvs, m.faces.astype(int))
    defined = truth.tangent_defined(m.positions, m.normals, m.uvs, m.faces.astype(int))
    phi = 2 * np.pi * m.uvs[:, 0]
    want = np.tile([1.0, 0, 0], (len(phi), 1)) if kind == "quad" else \
        np.stack([np.cos(phi), 0 * phi, -np.sin(phi)], -1)
    cos = np.sum(frames[:, :3] * want, 1)[defined]
    assert np.degrees(np.arccos(np.clip(cos, -1, 1))).max() < 3.0
    assert (frames[defined, 3] == 1).all() and defined.mean() > 0.9


def test_tangent_truth_knows_mirrored_uvs():
    truth = LESSON.module("truth")
    m = geometry.quad()
    mirrored = truth.tangent_truth(m.positions, m.normals, m.uvs * [-1, 1], m.faces.astype(int))
    assert (mirrored[:, 3] == -1).all() and np.allclose(mirrored[:, :3], [-1, 0, 0])


def test_bump_truth_against_the_analytic_slope():
    """h = A sin(2π k u) sampled per texel: the normals against the closed form of a sine's
    central difference, A cos(2πku) sin(2πk/W), to 1e-12; and that difference against the
    analytic slope per texel, A (2πk/W) cos(2πku), within its O(Δ²) error x²/6 (x = 2πk/W)."""
    truth = LESSON.module("truth")
    w, k, a, s = 64, 3, 0.4, 2.5
    u = (np.arange(w) + 0.5) / w
    h = np.tile(a * np.sin(2 * np.pi * k * u), (8, 1))
    n = truth.bump_truth(h, s)
    dh = a * np.cos(2 * np.pi * k * u) * np.sin(2 * np.pi * k / w)     # central difference
    want = np.stack([-s * dh, 0 * dh, np.ones(w)], -1)
    want /= np.linalg.norm(want, axis=1, keepdims=True)
    assert np.abs(n[3] - want).max() < 1e-12
    slope = a * 2 * np.pi * k / w * np.cos(2 * np.pi * k * u)          # analytic, per texel
    x = 2 * np.pi * k / w
    assert np.abs(dh - slope).max() <= 1.01 * x * x / 6 * np.abs(slope).max()


@pytest.mark.parametrize("name", ["sphere_phong_wallpaper", "torus_ts_wallpaper"])
def test_pixel_tables_against_the_model(name):
    """A + C·B at a normal's cosines, looked up as GL does (texel centres, bilinear), against
    the model evaluated in float64 at the same normal (Phong's r·v, playground.optics' T1·T2):
    within 3 % of the peak over normals facing the viewer (measured: 2.4 % for Phong n = 30,
    where the bilinear 256² table flattens the lobe's tip; the benchmark has it by size)."""
    truth, passes = LESSON.module("truth"), LESSON.module("passes")
    from playground.engine import render as rnd
    sc = LESSON.scene(name)
    s = rnd.setup(sc)
    size = int(sc.table["size"])
    l, c = s.lights[0], s.camera.view_dir()
    a, cc, b = truth.pixel_tables(dict(sc.material), l.direction, l.color, c, size)
    rng = np.random.default_rng(5)
    n = rng.normal(size=(4000, 3))
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    n = n[n @ c > 0.05]
    coords = (passes.colour_matrix(l.direction, c, size) @ np.c_[n, np.ones(len(n))].T).T
    x, y, z = (coords[:, i] * size - 0.5 for i in range(3))     # texel space: column, row, B

    def bilinear(t, r, q):
        r0, q0 = np.clip(np.floor(r).astype(int), 0, size - 2), np.clip(np.floor(q).astype(int), 0, size - 2)
        fr, fq = np.clip(r - r0, 0, 1)[:, None], np.clip(q - q0, 0, 1)[:, None]
        return ((1 - fr) * (1 - fq) * t[r0, q0] + fr * (1 - fq) * t[r0 + 1, q0]
                + (1 - fr) * fq * t[r0, q0 + 1] + fr * fq * t[r0 + 1, q0 + 1])
    z0 = np.clip(np.floor(z).astype(int), 0, size - 2)
    fz = np.clip(z - z0, 0, 1)[:, None]
    got = bilinear(a, y, x) + bilinear(cc, y, x) * ((1 - fz) * b[z0] + fz * b[z0 + 1])
    want = truth.radiance_truth(dict(sc.material), l.direction, l.color, n, c)
    assert np.abs(got - want).max() < 0.03 * want.max()


def test_vertex_path_renders_without_the_map():
    """The 1999 per-vertex path on the same mesh: finite, lit, and without the map's detail
    (its image's second differences, the relief, a sixth of the per-pixel one's)."""
    sc = copy.deepcopy(LESSON.scene("sphere_phong_wallpaper"))
    vertex = copy.deepcopy(sc)
    vertex.render["path"], vertex.name = "vertex", "vertex"
    out = submission.render_submission(LESSON, LESSON.solution_dir, [sc, vertex])
    px, vx = out[sc.name], out["vertex"]
    assert np.isfinite(vx).all() and vx[..., :3].max() > 0.2
    cov = (px[..., 3] > 0) & (vx[..., 3] > 0)
    inner = cov[:, 2:] & cov[:, 1:-1] & cov[:, :-2]

    def detail(img):        # the second difference along rows: the map's relief, not the shading
        g = img[..., 1]
        return np.abs(g[:, 2:] - 2 * g[:, 1:-1] + g[:, :-2])[inner].mean()
    assert detail(vx) < 0.3 * detail(px)          # measured 0.17


# ---- maps from files -------------------------------------------------------------------------------
def _write(path, px, fmt):
    import OpenImageIO as oiio
    spec = oiio.ImageSpec(px.shape[1], px.shape[0], px.shape[2], fmt)
    buf = oiio.ImageBuf(spec)
    buf.set_pixels(oiio.ROI(), px)
    assert buf.write(str(path)), buf.geterror()


@pytest.mark.parametrize("ext,fmt,bits", [("png", "uint8", 8), ("png", "uint16", 16),
                                          ("exr", "half", 0)])
def test_maps_load_from_png_8_and_16_bit_and_exr(tmp_path, ext, fmt, bits):
    """Encoded texels come back as written (an 8-bit code exactly k/255, 16-bit k/65535, EXR's
    half floats), never gamma-decoded; a DirectX map has its green inverted."""
    rng = np.random.default_rng(3)
    enc = rng.uniform(0, 1, (6, 5, 3))
    if bits:
        codes = np.round(enc * (2 ** bits - 1)).astype(np.uint8 if bits == 8 else np.uint16)
        want = codes / (2 ** bits - 1)
        _write(tmp_path / f"m.{ext}", codes, fmt)
    else:
        want = enc.astype(np.float16).astype(np.float64)
        _write(tmp_path / f"m.{ext}", enc.astype(np.float16), fmt)
    load = LESSON.module("passes").load_normal_map
    assert np.abs(load(tmp_path / f"m.{ext}") - want).max() < 1e-6
    dx = load(tmp_path / f"m.{ext}", "directx")
    assert np.abs(dx[..., 1] - (1 - want[..., 1])).max() < 1e-6


@pytest.mark.parametrize("what", ["one_channel", "too_small", "out_of_range", "missing", "convention"])
def test_bad_map_files_get_a_clear_error(tmp_path, what):
    load = LESSON.module("passes").load_normal_map
    path = tmp_path / "m.exr"
    if what == "one_channel":
        _write(path, np.full((4, 4, 1), 0.5, np.float32), "float")
    elif what == "too_small":
        _write(path, np.full((1, 4, 3), 0.5, np.float32), "float")
    elif what == "out_of_range":
        _write(path, np.full((4, 4, 3), -0.7, np.float32), "float")
    elif what == "convention":
        _write(path, np.full((4, 4, 3), 0.5, np.float32), "float")
    with pytest.raises(images.ImageError) as err:
        load(path, "unreal" if what == "convention" else "opengl")
    assert str(path) in str(err.value)
    assert {"one_channel": "three channels", "too_small": "too small", "out_of_range": "[0, 1]",
            "missing": "no such image", "convention": "convention"}[what] in str(err.value)


def test_student_bump_of_the_wrong_shape_is_named(tmp_path):
    """height_to_normals() returning (H, W) instead of (H, W, 3): the bump scene's image check
    says which shape it wants, the bump check too; no traceback."""
    sub = copy_solution(LESSON, tmp_path)
    edit(sub / "normalmap.py", "    return n / np.linalg.norm(n, axis=-1, keepdims=True)",
         "    return (n / np.linalg.norm(n, axis=-1, keepdims=True))[..., 2]")
    v = verdict(sub)
    assert not get(v, "bump").passed
    msgs = " ".join(get(v, "image: torus_student_bump").messages + get(v, "bump").messages)
    assert "3-D" in msgs or "(128, 128, 3)" in msgs, msgs


@pytest.mark.skipif(not SHARED_MAP.is_file(), reason="../shared/data not present")
def test_the_photo_scanned_16_bit_map_loads():
    """The CC0 photo-scanned map in ../shared/data: 16-bit, OpenGL convention; decoded, its
    normals are unit within the 16-bit steps and lean little (mean z near 1)."""
    enc = LESSON.module("passes").load_normal_map(SHARED_MAP)
    assert enc.shape[2] == 3 and min(enc.shape[:2]) >= 512
    m = enc.astype(np.float64) * 2 - 1
    assert np.isfinite(m).all() and np.median(np.linalg.norm(m, axis=-1)) == pytest.approx(1, abs=0.02)
    assert m[..., 2].mean() > 0.8
    codes = enc.astype(np.float64) * 255                        # 16-bit steps, not 8-bit
    assert (np.abs(codes - np.round(codes)) > 1e-3).mean() > 0.5


def test_pixel_path_converges_to_the_float64_image():
    """The benchmark's float64 image (the map's normal at each pixel's exact sphere point, out
    of the sphere's analytic frame, shaded by the model) against the per-pixel path: a mean
    relative error within 2 % on the scene's 64 × 32 sphere at 128² (measured 0.5 %), and
    the per-vertex path, which never sees the map, far off (45 %)."""
    bench = LESSON.module("bench")
    from playground.bench import image_errors
    sc = LESSON.scene("sphere_phong_wallpaper")
    ref = bench.truth_image(LESSON, sc)
    vertex = copy.deepcopy(sc)
    vertex.render["path"], vertex.name = "vertex", "vertex"
    out = submission.render_submission(LESSON, LESSON.solution_dir, [sc, vertex])
    assert np.isfinite(ref).all()
    assert image_errors(out[sc.name], ref)["mean"] < 0.02
    assert image_errors(out["vertex"], ref)["mean"] > 0.3


@pytest.mark.parametrize("kind", ["sphere", "torus", "quad"])
def test_object_and_tangent_space_maps_agree(kind):
    """The same relief as a tangent-space map (turned out of the student's — here the
    solution's — tangent frames from the mesh's UVs, per pixel) and as an object-space map
    (turned out of the shape's analytic frame when it was made, truth.object_map): on a sphere,
    a torus and a quad the two renders agree: the median pixel within 0.2 % and the light within
    0.1 % (measured 0.025 %, 0.034 % and 0 on the quad, whose frame is constant; the light within
    0.005 %) — what differs is the tangent frame interpolated across each triangle."""
    base = {"sphere": "sphere_phong_wallpaper", "torus": "torus_ts_wallpaper",
            "quad": "quad_mirrored_phong_8bit"}[kind]
    tangent = copy.deepcopy(LESSON.scene(base))
    tangent.extra["map"].update(uv_scale=[1.0, 1.0], precision="float32", strength=2.0)
    tangent.name = f"{kind}_tangent"
    obj = copy.deepcopy(tangent)
    obj.extra["map"].update(source="object")
    obj.name = f"{kind}_object"
    out = submission.render_submission(LESSON, LESSON.solution_dir, [tangent, obj])
    a, b = out[tangent.name], out[obj.name]
    assert np.isfinite(a).all() and np.isfinite(b).all()
    cov = (a[..., 3] > 0) & (b[..., 3] > 0)
    x, y = a[..., :3][cov], b[..., :3][cov]
    assert np.median(np.abs(x - y).max(-1) / np.maximum(y.max(-1), 1e-3)) < 0.002
    assert abs(x.sum() / y.sum() - 1) < 0.001


def test_renormalised_after_mip_mapping():
    """The mip-mapped sphere (the map minified about twice, its levels 2 × 2 box means, which
    shorten the normals): the normal the solution's map_normal() returns is unit everywhere
    (within 1e-4), the unrenormalising submission's short everywhere (measured 0.06–3.3 %,
    median 0.9 %), and its image fails (the highlight 14 % too dark)."""
    sc = LESSON.scene("sphere_mipmapped")
    cov = (references_of("sphere_mipmapped")[..., 3] > 0)
    good, bad = (submission.render_lesson_view(LESSON, folder, [sc], "map-normal")[sc.name]
                 for folder in (LESSON.solution_dir, SUBMISSIONS / "glsl_no_renormalise"))
    length = lambda img: np.linalg.norm(img[cov] * 2 - 1, axis=-1)   # noqa: E731
    assert np.abs(length(good) - 1).max() < 1e-4
    assert length(bad).max() < 0.9996 and np.median(length(bad)) < 0.995
    assert not get(verdict(SUBMISSIONS / "glsl_no_renormalise"), "image: sphere_mipmapped").passed


def references_of(name):
    from playground.checking import references
    return references.load(LESSON)[name]


def test_the_scenes_tables_kept_on_disk_are_the_truths_and_a_recording_asks_the_truth(
        tmp_path, monkeypatch):
    """passes._pixel_tables keeps truth.pixel_tables on disk as the float32 texels they are
    uploaded as: the truth's values rounded once, from a fresh process's disk as from memory;
    while a student pack's answers are recorded it calls the truth itself, so the pack holds
    the answer."""
    from playground.checking import answers
    from playground.engine import cache, scenesetup
    monkeypatch.setenv("PLAYGROUND_CACHE", str(tmp_path))
    passes, truth = LESSON.module("passes"), LESSON.module("truth")
    sc = LESSON.scene(LESSON.scenes[1])
    s = scenesetup.setup(sc)
    args = (dict(sc.material), s.lights[0].direction, s.lights[0].color, s.camera.view_dir(),
            int(sc.table.get("size", 256)))
    want = truth.pixel_tables(*args)
    for _ in ("computed and written", "read from the disk"):
        cache._MEMORY.clear()
        got = passes._pixel_tables(*args)
        for w, g in zip(want, got):
            assert g.dtype == np.float32
            np.testing.assert_array_equal(np.asarray(w, dtype=np.float32).reshape(g.shape), g)
    assert list(tmp_path.glob("normal-maps-tables/*.npy"))
    with answers.recording() as rec:
        passes._pixel_tables(*args)
    assert any("pixel_tables" in k for k in rec.calls)
