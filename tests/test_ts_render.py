"""Torrance–Sparrow rendering against float64 truth: the four paths, constancy, hard cases."""
import numpy as np
import pytest

from playground.checking import lessons
from playground.engine import render, scene as scene_mod

LESSON = lessons.get("torrance-sparrow")
TRUTH = LESSON.module("truth")
PASSES = LESSON.module("passes")
BENCH = LESSON.module("bench")
SOL = BENCH._solution()


def variant(name, **sections):
    return BENCH._variant(LESSON.scene(name), name, **sections)


def render_solution(sc):
    ctx = BENCH._BenchContext(LESSON, BENCH._outputs(SOL, sc))
    return PASSES.render(sc, ctx), ctx.stats[sc.name]


@pytest.mark.parametrize("name", ["torus_m010", "torus_m020", "torus_m030", "torus_m050",
                                  "sphere_m030_grazing"])
def test_pixel_path_matches_float64(name):
    """Path 4 (float tables, per pixel) against playground.optics.brdf at the rasterised normals:
    max 0.02 absolute (the m = 0.1 peak is 4.2), RMS 0.002 — the tolerance the lesson states."""
    sc = LESSON.scene(name)
    img, _ = render_solution(sc)
    ref = BENCH.reference(sc)
    cov = ref[..., 3] > 0
    err = np.abs(img[..., :3] - ref[..., :3]).max(axis=2)[cov]
    assert np.isfinite(img).all()
    assert err.max() < 0.02 and np.sqrt((err ** 2).mean()) < 0.002, (err.max(), ref.max())


def test_multipass_with_diffuse_matches_float64_within_8_bits():
    sc = LESSON.scene("torus_m030_two_pass")
    img, stats = render_solution(sc)
    ref = BENCH.reference(sc)
    cov = ref[..., 3] > 0
    err = np.abs(img[..., :3] - np.minimum(ref[..., :3], 1))[cov].max(axis=1)
    # the frame holds T1·T2·L/(scale) in 8 bits before the doubling passes multiply it back
    doublings = stats["passes"] - 3
    assert err.max() <= (2 ** doublings + 1) / 255 + 0.01, (err.max(), stats)


def test_paths_1_and_2_agree_within_8_bit_quantisation():
    base = dict(table={"size": 128, "precision": "uint8", "scale": False},
                material={"roughness": 0.3})
    one, _ = render_solution(variant("torus_m030_multitexture", **base,
                                     render={"path": "multitexture", "framebuffer": "uint8"}))
    two, st = render_solution(variant("torus_m030_multitexture", **base,
                                      render={"path": "two_pass", "framebuffer": "uint8"}))
    assert st["passes"] == 2
    diff = np.abs(one[..., :3] - two[..., :3])
    assert diff.max() <= 2 / 255 + 1e-6 and one.max() > 0.1


def test_cos_theta_constancy_builds_a_1d_t1():
    """Light and viewer at infinity: h, hence cos θ, is constant, so T1 is one row; with a
    perspective camera it is not, and T1 stays 2D. The image is right either way."""
    ortho = LESSON.scene("torus_m030")
    _, st = render_solution(ortho)
    n = LESSON.module("calls").table_size(ortho)
    assert st["cos_theta_constant"] and st["t1_texels"] == [1, n]
    assert st["table_bytes"] == 4 * (n + n * n)                  # float32 R textures
    persp = variant("torus_m030", camera={"projection": "perspective", "fov_y": 30.0,
                                          "eye": [0.0, 4.4, 8.0]})
    img, st = render_solution(persp)
    assert not st["cos_theta_constant"] and st["t1_texels"] == [n, n]
    ref = BENCH.reference(persp)
    cov = ref[..., 3] > 0
    assert np.abs(img[..., :3] - ref[..., :3])[cov].max() < 0.02


@pytest.mark.parametrize("m", [0.01, 1.0])
@pytest.mark.parametrize("eta", [1.0, 1.0 + 1e-9, 1.5])
def test_tables_are_finite_at_the_extremes(m, eta):
    for t in (SOL.t1_table(m, eta, 64), SOL.t2_table(m, 64), TRUTH.t1_truth(m, eta, 64),
              TRUTH.t2_truth(m, 64)):
        assert np.isfinite(t).all()
    assert (TRUTH.t2_truth(m, 64)[0] == 0).all() and (TRUTH.t2_truth(m, 64)[:, 0] == 0).all()


def _lit(name, light, **sections):
    sc = variant(name, **sections)
    d = sc.to_dict()
    d["lights"] = [{"direction": list(map(float, light)), "color": [1.0, 1.0, 1.0]}]
    return scene_mod.from_dict(d, name, sc.path)


@pytest.mark.parametrize("path", ["pixel", "multitexture"])
def test_no_light_through_the_horizon(path):
    """Where n·l ≤ 0 the specular term is exactly 0, bilinear filtering at the table edge
    included: only ambient (per pixel) or nothing (the specular-only multitexture pass)."""
    sc = _lit("sphere_m030_grazing", [1.0, 0.35, -0.45], render={"path": path,
              "framebuffer": "float32"}, table={"size": 64, "precision": "float32"})
    img, _ = render_solution(sc)
    aux = render.aux_buffer(sc)
    # per vertex, a pixel is surely unlit only if the vertices around it are too: stay a
    # triangle's width (n·l < −0.15 on this 96×48 sphere) away from the terminator
    below = 0.0 if path == "pixel" else -0.15
    dark = (aux[..., 2] > 0.5) & (aux[..., 0] < below)
    assert dark.sum() > 100 and np.isfinite(img).all()
    expect = np.asarray(sc.material["ambient"]) if path == "pixel" else np.zeros(3)
    np.testing.assert_allclose(img[dark][:, :3], np.broadcast_to(expect, (dark.sum(), 3)),
                               atol=1e-6)


@pytest.mark.parametrize("light", ["l=-v", "exactly grazing", "l=v"])
@pytest.mark.parametrize("path", ["pixel", "two_pass_diffuse"])
def test_hard_light_directions_no_nan(light, path):
    """RGBA32F readback is finite for l = −v (no half vector), a light exactly at 90° to the
    view, and l = v; so are the per-vertex coordinates."""
    v = render.setup(LESSON.scene("sphere_m030_grazing")).camera.view_dir()
    direction = {"l=-v": -v, "exactly grazing": np.cross(v, [1.0, 0.0, 0.0]), "l=v": v}[light]
    sc = _lit("sphere_m030_grazing", direction, render={"path": path, "framebuffer": "float32"},
              table={"size": 64, "precision": "float32", "scale": True})
    img, _ = render_solution(sc)
    assert np.isfinite(img).all() and img[..., :3].max() > 0
    s = render.setup(sc)
    coords = SOL.texcoords(s.mesh.normals, s.lights[0].direction, s.camera.view_dir(s.mesh.positions))
    assert np.isfinite(coords).all()


def test_singularity_is_shown_and_fixed(tmp_path):
    """The analysis behind the lesson's figure: clamped 8-bit tables are too dark towards the
    silhouette, scale factors bring the error back to a few per cent, float tables below 1 %."""
    rows = BENCH.singularity(tmp_path)
    by = {}
    for r in rows:
        if r["pixels"]:
            by.setdefault(r["tables"], []).append(r)
    clamped = by["8-bit tables, clamped to [0, 1]"]
    assert min(r["mean_relative_error"] for r in clamped if r["cos_beta_hi"] <= 0.3) < -0.15
    for label, bound in (("8-bit tables, scale factors restored", 0.05), ("float32 tables", 0.01)):
        assert max(abs(r["mean_relative_error"]) for r in by[label]) < bound, label
    assert (tmp_path / "ts_singularity.png").is_file()


@pytest.mark.parametrize("m", [0.01, 1.0])
@pytest.mark.parametrize("path", ["pixel", "two_pass_diffuse"])
def test_extreme_roughness_renders_finite(m, path):
    """m → 0 (a near-mirror: T1 peaks at F/m², hundreds) and m = 1: the frame stays finite; at
    m = 1 the per-pixel path also matches float64 (at m = 0.01 a 256-entry table cannot)."""
    sc = variant("torus_m030", material={"roughness": m}, render={"path": path,
                 "framebuffer": "float32"}, table={"size": 256, "scale": True})
    img, _ = render_solution(sc)
    assert np.isfinite(img).all() and img[..., :3].max() > 0
    if path == "pixel" and m == 1.0:
        ref = BENCH.reference(sc)
        cov = ref[..., 3] > 0
        assert np.abs(img[..., :3] - ref[..., :3])[cov].max() < 0.02
