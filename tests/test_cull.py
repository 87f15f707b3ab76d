"""Back-face culling: a pass culls only where no back face can be seen (SceneSetup.cull), and
there it draws exactly what the unculled pass draws."""
import numpy as np
import pytest

from playground import bench
from playground.checking import lessons
from playground.checking.submission import render_submission
from playground.engine import camera, geometry, render, scenesetup
from playground.engine.passes import Pass, Pipeline, Source, Target, run


VERT = Source("ndc.vert", "in vec3 a_position;\n"
              "void main() { gl_Position = vec4(a_position.xy, 0.0, 1.0); }\n")
FRAG = Source("white.frag", "out vec4 c;\nvoid main() { c = vec4(1.0); }\n")


def _box_file(tmp_path, drop_face=False, flip=False):
    import trimesh
    box = trimesh.creation.box((1.0, 2.0, 3.0))
    faces = box.faces[:-1] if drop_face else box.faces
    if flip:
        faces = faces[:, ::-1]
    path = tmp_path / "box.ply"
    trimesh.Trimesh(box.vertices, faces, process=False).export(path)
    return path


def test_closed_meshes_are_the_generated_solids_and_volumes_from_files(tmp_path):
    assert geometry.sphere().closed and geometry.torus().closed
    assert not geometry.quad().closed
    assert not geometry.sphere(-1.0).closed and not geometry.torus(1.0, -0.4).closed   # inside out
    assert geometry.instances(geometry.sphere(), [[0, 0, 0], [3, 0, 0]]).closed
    assert not geometry.instances(geometry.quad(), [[0, 0, 0], [3, 0, 0]]).closed
    assert geometry.load(_box_file(tmp_path)).closed
    # a hole, or faces wound inwards (a negative volume), and back faces may show
    assert not geometry.load(_box_file(tmp_path, drop_face=True)).closed
    assert not geometry.load(_box_file(tmp_path, flip=True)).closed


def _setup(mesh, eye, projection="perspective", near=0.1):
    cam = camera.from_spec({"projection": projection, "eye": eye, "target": [0, 0, 0],
                            "near": near, "half_height": 1.5}, 64, 64)
    return scenesetup.SceneSetup(mesh, cam, [])


@pytest.mark.parametrize("projection", ["perspective", "orthographic"])
def test_culling_only_where_the_viewer_is_outside_and_nothing_is_clipped(projection):
    sphere = geometry.sphere(1.0)
    assert _setup(sphere, [0, 0, 5], projection).cull
    assert not _setup(sphere, [0, 0, 1.05], projection).cull      # the near plane cuts it open
    assert not _setup(geometry.quad(), [0, 0, 5], projection).cull
    if projection == "perspective":
        assert not _setup(sphere, [0, 0, 0.5]).cull                  # inside the sphere
        far = geometry.instances(sphere, [[0, 0, 0], [0, 0, 8]])     # one copy behind the eye
        assert not _setup(far, [0, 0, 5]).cull


def test_a_viewer_inside_a_sphere_sees_its_inside(ctx):
    """The decision matters: culled, the inside of the sphere would not be drawn at all."""
    s = _setup(geometry.sphere(2.0), [0, 0, 0.5])
    assert not s.cull
    pipe = Pipeline((Source.fixed("lighting.glsl"), Source.fixed("transform.vert")), (FRAG,))
    target = Target(64, 64)
    try:
        for cull, covered in ((s.cull, 1.0), (True, 0.0)):
            run(Pass(pipe, target, render.gpu_geometry(s.mesh), uniforms=s.uniforms(), cull=cull))
            assert target.read()[..., 0].mean() == covered
    finally:
        target.release()


def test_every_culled_scene_draws_what_it_draws_unculled(monkeypatch):
    """Every lesson scene with its solution, culled as the scene allows and with nothing culled:
    the same image (the two differ at most where a silhouette pixel's depths tie)."""
    culled = 0
    for lesson in lessons.all_lessons():
        scenes = [lesson.scene(n) for n in lesson.scenes]
        culled += sum(render.setup(sc).cull for sc in scenes)
        ours = render_submission(lesson, lesson.solution_dir, scenes)
        with monkeypatch.context() as m:
            m.setattr(scenesetup.SceneSetup, "cull", property(lambda self: False))
            full = render_submission(lesson, lesson.solution_dir, scenes)
        for sc in scenes:
            a, b = ours[sc.name], full[sc.name]
            assert np.isfinite(a).all()
            scale = max(float(np.abs(b).max()), 1e-6)
            diff = np.abs(a - b).max(axis=-1)
            assert diff.max() <= 2e-3 * scale, (lesson.id, sc.name, diff.max())
            assert np.mean(diff > 1e-6 * scale) <= 1e-3, (lesson.id, sc.name)
        # and every pass of the scene culls as its setup allows (a lesson that forgot draws
        # the same image, only slower)
        lctx = bench._solution_context(lesson, scenes)
        for sc in scenes:
            passes, _, resources = lesson.module("passes").build(sc, lctx)
            render.release_built(passes, resources)
            assert {p.cull for p in passes} == {render.setup(sc).cull}, (lesson.id, sc.name)
    assert culled >= 40              # most scenes are closed meshes seen from outside


def test_culling_is_the_pass_own_state(ctx):
    """A clockwise quad is culled only by the pass that asks, and the next pass draws it."""
    pipe = Pipeline((VERT,), (FRAG,))
    back = render.gpu_geometry(geometry.quad(-1.0, 1.0))     # mirrored in x: clockwise
    target = Target(8, 8)
    try:
        run(Pass(pipe, target, back, cull=True, depth_test=False))
        assert target.read().max() == 0.0
        run(Pass(pipe, target, back, depth_test=False))
        assert target.read()[4, 4, 0] == 1.0
        front = render.gpu_geometry(geometry.quad(1.0, 1.0))
        run(Pass(pipe, target, front, cull=True, depth_test=False))
        assert target.read()[4, 4, 0] == 1.0
    finally:
        target.release()
