"""Debug views (`playground render --view`): what a scene feeds a shader, per pixel, from the
G-buffer — finite, not blank, black off the mesh, and what they say they are."""
import numpy as np
import pytest

from playground.checking import lessons, submission
from playground.engine import images, render, views

SCENES = [(l.id, l.scenes[0]) for l in lessons.all_lessons()]


@pytest.mark.parametrize("lesson_id,name", SCENES)
def test_every_view_of_every_lesson_renders(lesson_id, name):
    sc = lessons.get(lesson_id).scene(name)
    cov = render.gbuffer(sc)["coverage"]
    for view in views.VIEWS:
        img = views.view(sc, view)
        assert img.shape == (sc.height, sc.width, 3) and np.isfinite(img).all(), view
        assert (img[~cov] == 0).all(), view                 # black off the mesh
        assert img[cov].std() > 0.01 or view == "paraboloid-half", view   # not blank
        assert 0 <= img.min() and img.max() <= 1, view


def test_views_show_what_they_name():
    sc = lessons.get("torrance-sparrow").scene("sphere_m030_grazing")   # an orthographic sphere
    s = render.setup(sc)
    g = render.gbuffer(sc, s)
    cy, cx = sc.height // 2, sc.width // 2
    # the centre pixel of a sphere seen straight on faces the camera: n = v = −forward
    n = views.view(sc, "normals")[cy, cx]
    assert np.abs(n - (0.5 - 0.5 * s.camera.forward)).max() < 0.05
    assert np.allclose(views.view(sc, "n.v")[cy, cx], images.colormap(np.ones((1, 1)))[0, 0],
                       atol=0.02)
    # r = 2(n·v)n − v is v there; r's largest component picks the face
    r = views.view(sc, "reflect")[cy, cx] * 2 - 1
    assert np.abs(r + s.camera.forward).max() < 0.1
    axis = int(np.argmax(np.abs(r)))
    want = views.FACE_COLOURS[2 * axis + int(r[axis] < 0)]
    assert np.allclose(views.view(sc, "cube-face")[cy, cx], want)
    # n·l is 0 on the terminator: the magma map's middle
    nl = np.sum(g["normal"] * s.lights[0].direction, -1)
    on = g["coverage"] & (np.abs(nl) < 0.01)
    mid = images.colormap(np.full((1, 1), 0.5))[0, 0]
    assert on.any() and np.abs(views.view(sc, "n.l")[on] - mid).max() < 0.05


def test_an_unknown_view_is_named(tmp_path):
    with pytest.raises(ValueError, match="the views are: normals"):
        views.view(lessons.get("phong-table").scene("torus_phong_n5"), "tangents")
    from playground import cli
    assert set(cli._VIEW_NAMES) == set(views.VIEWS)


LESSON_VIEWS = [(l.id, name) for l in lessons.all_lessons()
                for name in submission.lesson_views(l)]


@pytest.mark.parametrize("lesson_id,name", LESSON_VIEWS)
def test_every_lesson_view_renders(lesson_id, name):
    """A lesson's own views (made with the solution's code here) of every scene: the scene's
    size, finite, display colours in [0, 1], not blank (not all black; a slab seen straight on
    has one F everywhere, so not "not flat")."""
    lesson = lessons.get(lesson_id)
    scenes = [lesson.scene(n) for n in lesson.scenes]
    for sc_name, img in submission.render_lesson_view(lesson, lesson.solution_dir, scenes,
                                                      name).items():
        sc = lesson.scene(sc_name)
        assert img.shape == (sc.height, sc.width, 3) and np.isfinite(img).all(), sc_name
        assert 0 <= img.min() and 0.01 < img.max() <= 1, sc_name


def test_lesson_views_show_what_they_name():
    """F of glass head-on is 0.04 (fresnel's view and refraction's), and refract_dir() at a
    sphere's centre seen straight on goes on straight (t = −v); a normal map's normal is unit."""
    for lesson_id, scene in (("fresnel", "glass_sphere_blend"), ("refraction", "sphere_eta15")):
        lesson = lessons.get(lesson_id)
        sc = lesson.scene(scene)
        img = submission.render_lesson_view(lesson, lesson.solution_dir, [sc], "fresnel")[scene]
        g = render.gbuffer(sc)
        nv = np.sum(g["normal"] * g["view"], -1)
        centre = g["coverage"] & (nv > 0.995)
        assert centre.any() and np.abs(img[centre] - 0.04).max() < 2e-3, lesson_id
    lesson = lessons.get("refraction")
    sc = lesson.scene("sphere_eta15")
    t = submission.render_lesson_view(lesson, lesson.solution_dir, [sc], "refract")[sc.name]
    g = render.gbuffer(sc)
    centre = g["coverage"] & (np.sum(g["normal"] * g["view"], -1) > 0.999)
    assert np.abs(t[centre] * 2 - 1 + g["view"][centre]).max() < 0.02
    lesson = lessons.get("normal-maps")
    sc = lesson.scene("sphere_phong_wallpaper")
    n = submission.render_lesson_view(lesson, lesson.solution_dir, [sc], "map-normal")[sc.name]
    cov = render.gbuffer(sc)["coverage"]
    assert np.abs(np.linalg.norm(n[cov] * 2 - 1, axis=-1) - 1).max() < 0.01
