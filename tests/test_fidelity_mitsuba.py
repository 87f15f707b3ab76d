"""The lessons against Mitsuba 3, an independent renderer (tools/mitsuba_refs.py made the EXRs in
tests/fidelity/mitsuba/ and holds the comparison; its docstring gives the conversions). The same
mesh, camera and light, one ray through each pixel's centre: where the physics is the same the
images must be too.

Compared away from silhouettes (pixels whose four neighbours are covered) and away from the
terminator (pixels whose four neighbours Mitsuba lights): there Mitsuba, a ray tracer, drops
light below a triangle's own plane, which the interpolated normals of a rasteriser still see
(tens of pixels per scene, ambient against ambient plus a sliver of diffuse).
"""
import importlib.util
import json
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
spec = importlib.util.spec_from_file_location("mitsuba_refs", REPO / "tools" / "mitsuba_refs.py")
TOOL = importlib.util.module_from_spec(spec)
spec.loader.exec_module(TOOL)
META = json.loads((TOOL.OUT / "meta.json").read_text())
TS = sorted(n for n, about in META["scenes"].items() if about["lesson"] == "torrance-sparrow")
MIRRORS = sorted(n for n, about in META["scenes"].items() if about["lesson"] == "envmaps")


@pytest.fixture(scope="module", params=TS)
def compared(request):
    return request.param, TOOL.compare(request.param)


def test_float64_shading_matches_mitsuba(compared):
    """The optics' float64 truth at the rasteriser's own normals: Lambert within 0.05 % mean, the
    microfacet lobe with exact Smith G within 0.3 % mean (the half-float EXRs hold 0.05 %),
    nowhere 2 % off; and the very pixels are covered."""
    name, c = compared
    assert c["coverage_same"], name
    for part, mean in (("lambert", 5e-4), ("lobe", 3e-3)):
        rel = c[part]
        assert rel.size > 300 and rel.mean() < mean and rel.max() < 0.02, (name, part, rel.mean(), rel.max())


def test_the_lessons_tables_match_mitsuba_with_exact_g(compared):
    """The lesson's own GL render (the solution's shader, float32 tables) with T2 made from the
    exact Smith–Beckmann G: within 0.5 % mean of Mitsuba's image composed as the lesson's model
    (k_a + π k_d · Lambert + 4 k_s · microfacet), fewer than 0.5 % of pixels 2 % off. With the
    lesson's Smith–Schlick G the same render is measurably further away at m ≥ 0.3."""
    name, c = compared
    exact, schlick = c["gl_exact_g"], c["gl_schlick_g"]
    assert exact.mean() < 5e-3 and (exact > 0.02).mean() < 0.005, (name, exact.mean())
    if TOOL.lessons.get("torrance-sparrow").scene(name).material["roughness"] >= 0.3:
        assert schlick.mean() > 4 * exact.mean(), name


def test_the_sphere_mesh_costs_what_the_readme_says():
    """The 96 × 48 sphere's interpolated normals against Mitsuba's exact sphere (both Mitsuba):
    measurable, and within the README's statement (under 0.3 % mean, 2 % at most)."""
    spheres = [n for n in TS if (TOOL.OUT / f"{n}.analytic.diffuse.exr").is_file()]
    assert spheres
    for name in spheres:
        c = TOOL.compare(name)
        rel = c["tessellation"]
        assert 1e-4 < rel.mean() < 3e-3 and rel.max() < 0.02, (name, rel.mean(), rel.max())
        # with [mesh] normals = "exact" the lesson's render meets Mitsuba's exact sphere as
        # closely as its mesh render meets Mitsuba's mesh: the tessellation is gone
        exact = c["gl_exact_g_exact_normals"]
        assert exact.mean() < rel.mean() / 2 and exact.max() < 5e-3, (name, exact.mean())


@pytest.mark.parametrize("name", MIRRORS)
def test_a_mirror_in_an_environment_matches_mitsuba(name):
    """A mirror sphere in the probes' environment, given to Mitsuba as a lat-long image in its
    own convention (u = atan2(x, −z)/2π, rows pole to pole): the project's exact mirror image
    within 0.05 % mean (the EXR's half floats), the lesson's render through a 512² cube map
    within 0.1 % mean, through the scene's own 48² map within 0.5 % mean — so the
    environment conventions agree, orientation and all."""
    c = TOOL.compare(name)
    assert c["coverage_same"]
    for what, mean, most in (("exact_mirror", 5e-4, 2e-3), ("gl_cube_512", 1e-3, 1e-2),
                             ("gl_scene_map", 5e-3, 0.1)):
        rel = c[what]
        assert rel.size > 5000 and rel.mean() < mean and rel.max() < most, (what, rel.mean(), rel.max())
