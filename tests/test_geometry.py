"""Meshes, cameras and conventions, pinned to independent truth (closed forms, trimesh, pyrender)."""
import numpy as np
import pytest

from playground.engine import camera, geometry, render, scene


@pytest.mark.parametrize("mesh", [geometry.sphere(1.3, 24, 12), geometry.torus(1.0, 0.4, 32, 16),
                                  geometry.quad(2, 1)], ids=["sphere", "torus", "quad"])
def test_winding_is_ccw_outside_and_normals_unit(mesh):
    p, f = mesh.positions, mesh.faces.astype(int)
    cross = np.cross(p[f[:, 1]] - p[f[:, 0]], p[f[:, 2]] - p[f[:, 0]])
    area = np.linalg.norm(cross, axis=1)
    facing = np.einsum("ij,ij->i", cross, mesh.normals[f].mean(axis=1))
    assert (facing[area > 1e-12] > 0).all()
    np.testing.assert_allclose(np.linalg.norm(mesh.normals, axis=1), 1.0, atol=1e-12)


def test_analytic_normals_agree_with_trimesh_vertex_normals():
    """Our exact normals vs trimesh's area-weighted face-normal average on the same triangles."""
    mesh = geometry.torus(1.0, 0.4, 96, 48)
    tm = mesh.to_trimesh()
    tm.merge_vertices()                       # weld the parametric seam like any mesh file
    ours = geometry.torus(1.0, 0.4, 96, 48)
    import trimesh
    welded = trimesh.Trimesh(ours.positions, ours.faces, process=True)
    idx = welded.kdtree.query(ours.positions)[1]
    cos = np.einsum("ij,ij->i", welded.vertex_normals[idx], ours.normals)
    assert cos.min() > 0.999


def test_sphere_surface_area_converges():
    m = geometry.sphere(1.0, 256, 128)
    p, f = m.positions, m.faces.astype(int)
    area = 0.5 * np.linalg.norm(np.cross(p[f[:, 1]] - p[f[:, 0]], p[f[:, 2]] - p[f[:, 0]]), axis=1)
    assert abs(area.sum() - 4 * np.pi) / (4 * np.pi) < 1e-3


def test_look_at_convention():
    """The camera looks down its −z; +x is to the right, +y up (right-handed)."""
    v = camera.look_at([0, 0, 5], [0, 0, 0])
    np.testing.assert_allclose(v @ [0, 0, 0, 1], [0, 0, -5, 1])
    v = camera.look_at([5, 0, 0], [0, 0, 0])
    np.testing.assert_allclose(v[:3, :3] @ [0, 0, 1], [-1, 0, 0], atol=1e-12)  # world +z: left
    with pytest.raises(ValueError, match="parallel"):
        camera.look_at([0, 5, 0], [0, 0, 0], up=[0, 1, 0])


def _scene(projection, mesh):
    cam = {"projection": projection, "eye": [1.5, 2.0, 4.0], "target": [0.5, 0.4, 0],
           "half_height": 1.6, "fov_y": 38.0}
    # pyrender samples its depth at MSAA sample 0, about (-0.1, +0.4) px off the pixel centre,
    # so edges differ by a fraction of a pixel: the image must be large enough for IoU ≥ 0.99.
    return scene.from_dict({"technique": "none", "output": {"width": 480, "height": 384},
                            "mesh": mesh, "camera": cam,
                            "lights": [{"direction": [0, 0, 1]}]}, "x")


def _pyrender_mask(sc, setup):
    import pyrender
    cam_spec = sc.camera
    aspect = sc.width / sc.height
    if setup.camera.orthographic:
        cam = pyrender.OrthographicCamera(xmag=cam_spec["half_height"] * aspect,
                                          ymag=cam_spec["half_height"], znear=0.1, zfar=100)
    else:
        cam = pyrender.PerspectiveCamera(yfov=np.radians(cam_spec["fov_y"]), aspectRatio=aspect,
                                         znear=0.1, zfar=100)
    s = pyrender.Scene()
    s.add(pyrender.Mesh.from_trimesh(setup.mesh.to_trimesh(), smooth=False))
    s.add(cam, pose=np.linalg.inv(setup.camera.view))
    # One renderer, never deleted: pyrender's delete() calls eglTerminate on the display that our
    # own context shares, which would kill it.
    if (sc.width, sc.height) not in _RENDERERS:
        _RENDERERS[sc.width, sc.height] = pyrender.OffscreenRenderer(sc.width, sc.height)
    depth = _RENDERERS[sc.width, sc.height].render(s, flags=pyrender.RenderFlags.DEPTH_ONLY)
    return depth > 0


_RENDERERS: dict = {}


@pytest.mark.parametrize("projection", ["orthographic", "perspective"])
@pytest.mark.parametrize("mesh", [{"kind": "torus", "segments": 48, "sides": 24},
                                  {"kind": "sphere", "radius": 1.0, "segments": 32, "rings": 16}],
                         ids=["torus", "sphere"])
def test_coverage_matches_pyrender(ctx, projection, mesh):
    """Same trimesh mesh and camera through pyrender and through us: coverage IoU ≥ 0.99."""
    sc = _scene(projection, mesh)
    setup = render.setup(sc)
    ours = render.aux_buffer(sc, setup)[..., 2] > 0.5
    theirs = _pyrender_mask(sc, setup)
    iou = (ours & theirs).sum() / (ours | theirs).sum()
    assert ours.sum() > 10000
    assert iou >= 0.99, f"IoU {iou:.4f}"
    centroid = np.subtract(np.argwhere(ours).mean(axis=0), np.argwhere(theirs).mean(axis=0))
    assert np.abs(centroid).max() < 0.6, f"centroids differ by {centroid} px"
    # the masks are not symmetric images, so a flipped convention would fail
    assert (ours[::-1] & theirs).sum() / (ours[::-1] | theirs).sum() < 0.99


def test_view_dir_points_to_viewer():
    cam = camera.from_spec({"projection": "perspective", "eye": [0, 0, 5]}, 64, 64)
    np.testing.assert_allclose(cam.view_dir(np.array([[0.0, 0.0, 1.0]])), [[0, 0, 1]])
    ortho = camera.from_spec({"eye": [0, 3, 0], "up": [0, 0, -1]}, 64, 64)
    np.testing.assert_allclose(ortho.view_dir(), [0, 1, 0])


def test_mesh_file_through_trimesh(tmp_path):
    tm = geometry.sphere(1.0, 16, 8).to_trimesh()
    path = tmp_path / "ball.ply"
    tm.export(path)
    m = geometry.build({"kind": "file", "path": "ball.ply"}, tmp_path)
    assert len(m.faces) == len(tm.faces)
    np.testing.assert_allclose(np.linalg.norm(m.normals, axis=1), 1.0, atol=1e-6)
    with pytest.raises(FileNotFoundError):
        geometry.build({"kind": "file", "path": "nope.obj"}, tmp_path)
    with pytest.raises(ValueError, match="kind must be one of"):
        geometry.build({"kind": "teapot"})


@pytest.mark.parametrize("projection", ["orthographic", "perspective"])
def test_exact_sphere_normals_are_the_spheres_own_on_the_pixels_ray(projection):
    """[mesh] normals = "exact": per pixel, the point where the pixel's ray meets the sphere
    and its normal p/r (glsl_fixed/surface.glsl), on the same ray as the mesh's point; the
    mesh's interpolated normals differ from it by up to a degree or two."""
    import copy
    from playground.checking import lessons
    from playground.engine import render
    sc = copy.deepcopy(lessons.get("torrance-sparrow").scene("sphere_m030_grazing"))
    if projection == "perspective":
        sc.camera = {"projection": "perspective", "eye": [0.0, 2.2, 4.0], "fov_y": 40.0}
    exact = copy.deepcopy(sc)
    exact.mesh = {**sc.mesh, "normals": "exact"}
    g0, g1 = render.gbuffer(sc), render.gbuffer(exact)
    cov = g1["coverage"]
    assert np.array_equal(cov, g0["coverage"]) and cov.sum() > 1000
    r = sc.mesh["radius"]
    p, n = g1["position"][cov], g1["normal"][cov]
    assert np.abs(np.linalg.norm(p, axis=1) - r).max() < 1e-5
    assert np.abs(n - p / r).max() < 1e-5
    s = render.setup(exact)
    eye = s.camera.eye
    ray = (np.broadcast_to(s.camera.forward, p.shape) if projection == "orthographic"
           else g0["position"][cov] - eye)
    ray = ray / np.linalg.norm(ray, axis=1, keepdims=True)
    off = p - g0["position"][cov]
    assert np.abs(off - np.sum(off * ray, 1, keepdims=True) * ray).max() < 1e-5
    angle = np.degrees(np.arccos(np.clip(np.sum(g0["normal"][cov] * n, 1), -1, 1)))
    assert 0.3 < angle.max() < 3.0


def test_exact_normals_are_for_one_sphere():
    import copy
    from playground.checking import lessons
    from playground.engine import render
    sc = copy.deepcopy(lessons.get("torrance-sparrow").scene("sphere_m030_grazing"))
    sc.mesh = {**sc.mesh, "normals": "exact", "instances": [[0, 0, 0], [2, 0, 0]]}
    with pytest.raises(ValueError, match="is for one sphere"):
        render.setup(sc)
