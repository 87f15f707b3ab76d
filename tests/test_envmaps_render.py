"""The envmaps lesson's renderer against independent truth: a float64 numpy model of GL_LINEAR
lookups of the same maps, the exact environment at the exact reflection vector, and the lesson's
own claims (guard band, seamless cube filtering, view independence, the 1999 texture-matrix path).

Tolerances: the GPU's bilinear weights have 8 fractional bits on some hardware (1/256 of a texel
step), so lookups are compared to 1 % of the local texel contrast plus 1e-3 relative.
"""
from __future__ import annotations


import numpy as np
import pytest

from playground.engine import camera as cam
from playground.optics import envmap as E
from playground.optics import environment as V
from playground.checking import lessons
from playground.optics import mapbuild
from playground.engine import render

LESSON = lessons.get("envmaps")
CALLS = LESSON.module("calls")
TRUTH = LESSON.module("truth")
PASSES = LESSON.module("passes")
PIXEL = [n for n in LESSON.scenes if LESSON.scene(n).render.get("path", "pixel") == "pixel"]


variant = PASSES.variant


def bilinear(img, s, t):
    """GL_LINEAR + CLAMP_TO_EDGE of a top-row-first image (H, W, C) at (s, t), float64."""
    h, w = img.shape[:2]
    x = np.clip(s * w - 0.5, 0, w - 1)
    y = np.clip((1 - t) * h - 0.5, 0, h - 1)
    x0, y0 = np.floor(x).astype(int), np.floor(y).astype(int)
    x1, y1 = np.minimum(x0 + 1, w - 1), np.minimum(y0 + 1, h - 1)
    fx, fy = (x - x0)[..., None], (y - y0)[..., None]
    return ((img[y0, x0] * (1 - fx) + img[y0, x1] * fx) * (1 - fy)
            + (img[y1, x0] * (1 - fx) + img[y1, x1] * fx) * fy)


def cube_lookup(faces, r):
    """GL_LINEAR per face (not seamless) of a cube map in envmap's layout; also how far each
    lookup is from its face's edge, in texels."""
    face, s, t = E.cube_map_coords(r)
    res = faces.shape[1]
    out = np.stack([bilinear(faces[f][::-1], s, t) for f in range(6)])    # row 0 is t = 0
    margin = np.minimum.reduce([s * res, (1 - s) * res, t * res, (1 - t) * res]) - 0.5
    return out[face, np.arange(len(r))], margin


def model(scene, g):
    """What the pixel path should give at each covered pixel: the map looked up at the exact
    reflection vector, bilinearly, in float64 (cube: and the distance to the face edges)."""
    cov = g["coverage"]
    r = E.reflect(g["view"][cov], cam.normalize(g["normal"][cov]))
    r = r @ CALLS.eye_to_world(scene)                       # into the map's frame
    m = TRUTH.truth(scene).astype(np.float64)
    kind = CALLS.map_spec(scene)["kind"]
    if kind == "sphere":
        return bilinear(m, *E.sphere_map_coords(r)), None
    if kind == "cube":
        return cube_lookup(m, r)
    half, s, t = E.paraboloid_coords(r)
    both = np.stack([bilinear(m[h], s, t) for h in (0, 1)])
    return both[half, np.arange(len(r))], None


@pytest.mark.parametrize("name", PIXEL)
def test_pixel_path_is_a_bilinear_lookup_at_the_exact_reflection(ctx, name):
    sc = LESSON.scene(name)
    img = PASSES.render_with(sc)
    assert img.dtype == np.float32 and np.isfinite(img).all()
    g = render.gbuffer(sc)
    want, margin = model(sc, g)
    got = img[g["coverage"], :3].astype(np.float64)
    keep = np.ones(len(got), bool) if margin is None else margin > 1.0   # away from face edges
    # the texel contrast around each lookup bounds what 8-bit bilinear weights can change
    err = np.abs(got - want)[keep]
    tol = 1e-3 * np.abs(want[keep]) + 0.01 * np.abs(want[keep]).max(-1, keepdims=True) + 1e-4
    assert np.mean(err <= tol) > 0.99, np.percentile(err / tol, [50, 99, 100])


@pytest.mark.parametrize("name", [n for n in PIXEL if "half_height" not in LESSON.scene(n).camera
                                  or LESSON.scene(n).camera["half_height"] > 0.5])
def test_pixel_path_approaches_the_exact_mirror(ctx, name):
    """Against the environment at the exact reflection vector the error is the map's blur: it
    shrinks as the map grows (half the texels a side is worse), is small in the median (the sun
    and the thin lines aside) and nowhere NaN. (Not for the magnified views, where a texel covers
    many pixels and blur is all there is to see.)"""
    sc = LESSON.scene(name)
    img, ex = PASSES.render_with(sc), PASSES.exact(sc)
    cov = ex[..., 3] > 0
    assert ((img[..., 3] > 0) == cov).mean() > 0.995
    rel = np.abs(img[cov, :3] - ex[cov, :3]).max(-1) / (ex[cov, :3].max(-1) + 0.05)
    assert np.median(rel) < 0.1, np.median(rel)
    coarse = variant(name, map={"res": int(CALLS.map_spec(sc)["res"]) // 2})
    assert _exact_error(sc, img) < _exact_error(coarse, PASSES.render_with(coarse))


def _exact_error(sc, img):
    """Mean relative error against the exact mirror, the sun's pixels aside (one of them would
    outweigh the rest of the image)."""
    ex = PASSES.exact(sc)
    keep = (ex[..., 3] > 0) & (ex[..., :3].max(-1) < 5)
    return float(np.mean(np.abs(img[keep, :3] - ex[keep, :3]).max(-1) / (ex[keep, :3].max(-1) + 0.05)))


def test_guard_band_removes_the_seam(ctx):
    """At the magnified rim a map without guard band is darker and further from the exact
    image; with it the rim is not darker than the exact mirror."""
    sc = LESSON.scene("paraboloid_seam")
    with_guard = PASSES.render_with(sc)
    without = PASSES.render_with(sc, TRUTH.truth(sc, guard=False))
    ex = PASSES.exact(sc)
    g = render.gbuffer(sc)
    r = E.reflect(g["view"], cam.normalize(g["normal"]))
    rim = np.abs(r[..., 2]) < 0.02                          # the pixels that look up the rim
    assert rim.sum() > 100
    assert without[rim, :3].mean() < 0.9 * with_guard[rim, :3].mean()
    assert with_guard[rim, :3].mean() > 0.97 * ex[rim, :3].mean()
    err = lambda img: np.abs(img[rim, :3] - ex[rim, :3]).mean()      # noqa: E731
    assert err(with_guard) < 0.5 * err(without)


def test_seamless_cube_filtering_is_continuous_across_the_edge(ctx):
    """With seamless filtering off, GL clamps at each face's edge: a step where the magnified
    view crosses from +Z to +Y; on, the image changes there no faster than elsewhere."""
    sc = LESSON.scene("cube_edge")
    on = PASSES.render_with(sc)
    off = PASSES.render_with(variant("cube_edge", map={"seamless": False}))
    assert np.isfinite(off).all()
    g = render.gbuffer(sc)
    face = np.full(g["coverage"].shape, -1)
    face[g["coverage"]] = E.cube_map_coords(E.reflect(g["view"][g["coverage"]],
                                                      cam.normalize(g["normal"][g["coverage"]])))[0]
    assert set(np.unique(face)) == {2, 4}                   # +Y and +Z, nothing else
    across = face[1:] != face[:-1]                          # vertical neighbours on two faces

    def step_ratio(img):
        steps = np.abs(np.diff(img[..., :3].sum(-1), axis=0))
        return steps[across].mean() / np.median(steps[~across])

    assert step_ratio(off) > 3 * step_ratio(on)
    assert _exact_error(sc, on) < _exact_error(sc, off)


def test_paraboloid_map_is_view_independent_sphere_map_is_not(ctx):
    """One paraboloid map serves a rotated view as well as the original one. A sphere map made
    for the original view is wrong under the rotated one in the 1999 pipeline (GL_SPHERE_MAP
    texgen works in the current eye space) and fine again when rebuilt for it."""
    rotated = {"eye": [3.0, 2.0, 2.4], "target": [0.0, 0.0, 0.0]}
    para = variant("mirror_paraboloid", camera=rotated)
    original = _exact_error(LESSON.scene("mirror_paraboloid"),
                            PASSES.render_with(LESSON.scene("mirror_paraboloid")))
    assert _exact_error(para, PASSES.render_with(para)) < 1.5 * original
    base = LESSON.scene("sphere_map_vertex")
    cam_rot = dict(base.camera, **rotated)
    stale = variant("sphere_map_vertex", camera=cam_rot, map={"view": base.camera})
    fresh = variant("sphere_map_vertex", camera=cam_rot)
    stale_err = _exact_error(stale, PASSES.render_with(stale))
    fresh_err = _exact_error(fresh, PASSES.render_with(fresh))
    assert stale_err > 2 * fresh_err, (stale_err, fresh_err)
    # per pixel, r goes into the old map's eye space: the values stay right, even seen from
    # behind, where the middle of the ball looks up the map's singular point (the rim); the
    # unbounded anisotropy there blurs a few pixels, not the image
    behind = dict(LESSON.scene("mirror_sphere_map").camera, eye=[0.0, -0.6, -4.0])
    per_pixel = variant("mirror_sphere_map", camera=behind,
                        map={"view": LESSON.scene("mirror_sphere_map").camera})
    img = PASSES.render_with(per_pixel)
    assert np.isfinite(img).all()
    assert _exact_error(per_pixel, img) < 1.5 * _exact_error(
        LESSON.scene("mirror_sphere_map"), PASSES.render_with(LESSON.scene("mirror_sphere_map")))


@pytest.mark.parametrize("kind", ["paraboloid", "sphere", "cube"])
def test_1999_vertex_path_converges_to_the_pixel_path(ctx, kind):
    """Per-vertex reflection vectors (texgen, texture matrix, projective divide) agree with the
    per-pixel lookup up to the interpolation of r across triangles: 4× the tessellation shrinks
    the difference (second order), and the texture matrix gets the halves right everywhere."""
    name = {"paraboloid": "paraboloid_texmatrix", "sphere": "sphere_map_vertex",
            "cube": "paraboloid_texmatrix"}[kind]
    maps = {"cube": {"kind": "cube", "res": 48}}.get(kind, {})

    def diff(segments):
        mesh = {"segments": segments, "rings": segments // 2}
        v = variant(name, mesh=mesh, map=maps)
        p = variant(name, mesh=mesh, map=maps, render={"path": "pixel"})
        a, b = PASSES.render_with(v), PASSES.render_with(p)
        assert np.isfinite(a).all()
        cov = (a[..., 3] > 0) & (b[..., 3] > 0)
        return np.abs(a[cov, :3] - b[cov, :3]).max(-1) / (b[cov, :3].max(-1) + 0.05)

    coarse, fine = diff(24), diff(96)
    assert np.median(fine) < 0.3 * np.median(coarse), (np.median(coarse), np.median(fine))
    assert np.percentile(fine, 95) < 0.05


def test_bright_sun_filters_without_ringing_or_nan(ctx):
    """The box filter keeps every texel within the range of the radiance it covers: the sun's
    texels are bright, none overshoots 500, none goes negative, and the GPU lookup stays finite
    (RGBA32F read back, where an 8-bit target would hide NaN)."""
    for kind, res in (("cube", 8), ("paraboloid", 16), ("sphere", 16), ("cube", 128)):
        m = mapbuild.build(kind, V.default_environment, res, 4,
                           eye_to_world=np.eye(3) if kind != "sphere" else None)
        assert np.isfinite(m).all() and m.min() > 0 and m.max() <= V.SUN_RADIANCE.max()
        assert m.max() > 2                      # the sun is in, smeared over its texels
    sc = LESSON.scene("mirror_cube")
    img = PASSES.render_with(sc)
    assert img[..., :3].max() <= V.SUN_RADIANCE.max() and img.min() >= 0


def test_8_bit_maps_clamp_the_sun(ctx):
    """A 1999 RGBA8 map cannot hold radiance above 1: the reflected sun is clipped to white."""
    sc = variant("mirror_paraboloid", map={"precision": "uint8"})
    img = PASSES.render_with(sc)
    assert img[..., :3].max() <= 1.0 + 1e-6
    assert PASSES.render_with(LESSON.scene("mirror_paraboloid"))[..., :3].max() > 100


def test_scenes_build_only_what_they_use(ctx):
    """Model only what a scene needs: one map of the scene's kind, one pass (two for the 1999
    paraboloid), and scenes that share a map share one build."""
    for name in LESSON.scenes:
        sc = LESSON.scene(name)
        c = PASSES.context_with(sc)
        PASSES.render(sc, c)
        st = c.stats[name]
        kind = CALLS.map_spec(sc)["kind"]
        res = int(CALLS.map_spec(sc)["res"])
        assert st["map"] == kind
        assert st["texels"] == {"sphere": 1, "cube": 6, "paraboloid": 2}[kind] * res * res
        assert st["passes"] == (2 if (kind == "paraboloid" and sc.render["path"] == "vertex") else 1)
    keys = [CALLS.map_key(LESSON.scene(n)) for n in LESSON.scenes]
    assert keys.count(CALLS.map_key(LESSON.scene("mirror_paraboloid"))) == 4   # one build for four
    assert len(set(keys)) == 4                  # four builds for the nine scenes (the held-back
    #                                             ball's sphere map is made for its own view)


def test_bench_quick_run_and_its_claims(ctx, tmp_path):
    """`playground bench envmaps --quick`: finite frames, every kind at two equal texel budgets,
    and the error against the exact mirror falls as the budget grows."""
    import csv
    bench = LESSON.module("bench")
    assert bench.main(tmp_path, quick=True) == 0
    with open(tmp_path / "envmaps_speed_error.csv") as f:
        rows = [{k: (v if k in ("kind", "path") else float(v)) for k, v in r.items()}
                for r in csv.DictReader(f)]
    for kind in bench.KINDS:
        sel = [r for r in rows if r["kind"] == kind and r["path"] == "per pixel"]
        assert len(sel) == 2 and sel[0]["texels"] < sel[1]["texels"]
        assert abs(sel[0]["texels"] / bench.BUDGETS[1] - 1) < 0.05
        assert sel[1]["mean_rel"] < 0.8 * sel[0]["mean_rel"]
    table = (tmp_path / "envmaps_sampling.md").read_text()
    assert "| cube | 1024 |" in table and (tmp_path / "envmaps_solid_angle.png").stat().st_size > 0


def test_figures_are_written(ctx, tmp_path):
    paths = LESSON.module("figures").main(tmp_path)
    assert len(paths) == 4 and all(p.stat().st_size > 10_000 for p in paths)


def test_the_blend_alpha_is_the_share_of_sub_samples_in_the_disk():
    """passes.disk_alpha (what the 1999 path blends the paraboloid halves with) is computed in
    the lesson without mapbuild, which the student pack leaves behind: the same numbers."""
    from playground.optics import mapbuild
    for res, samples in ((37, 3), (64, 2), (8, 1)):
        want = mapbuild.sample_dirs("paraboloid", res, samples, guard=False)[1][0].mean(-1)
        assert np.array_equal(PASSES.disk_alpha(res, samples), want)
