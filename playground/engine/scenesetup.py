"""A scene's mesh, camera and lights, ready to draw: what every renderer and the lessons' calls
(in the student's child process, which never imports GL) make of a scene's spec."""
from __future__ import annotations

import json
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from . import camera as cam
from . import geometry


@dataclass
class SceneSetup:
    mesh: geometry.Mesh
    camera: cam.Camera
    lights: list
    exact_sphere: tuple = (0.0, 0.0, 0.0, 0.0)   # centre, radius: [mesh] normals = "exact"

    def uniforms(self) -> dict:
        """The uniforms every pipeline of the playground understands."""
        light = self.lights[0] if self.lights else cam.DirectionalLight(np.array([0, 0, 1.0]),
                                                                        np.zeros(3))
        return {"u_view_projection": self.camera.view_projection, "u_view": self.camera.view,
                "u_eye": self.camera.eye,
                "u_forward": self.camera.forward, "u_orthographic": int(self.camera.orthographic),
                "u_light_dir": light.direction, "u_light_color": light.color,
                "u_exact_sphere": self.exact_sphere}

    @cached_property
    def cull(self) -> bool:
        """Whether the scene's passes may cull back faces, as pyrender does for one-sided
        materials: only where no back face can be seen. That holds for a closed mesh
        (``Mesh.closed``) wholly in front of the near plane: the viewer is then outside it, every
        ray meets a front face before any back face, and no clipping opens the surface. Half the
        triangles are then neither set up nor shaded (`playground bench --frames`)."""
        if not self.mesh.closed:
            return False
        p = self.mesh.positions
        clip = p @ self.camera.view_projection[:3, :3].T + self.camera.view_projection[:3, 3]
        w = p @ self.camera.view_projection[3, :3] + self.camera.view_projection[3, 3]
        return bool(np.all(w > 0) and np.all(clip[:, 2] > -w))

    def constants(self) -> dict:
        """The uniforms of glsl_fixed/surface.glsl that a scene fixes, for
        ``Pipeline.specialised``: a pipeline made for this scene has no branch on them."""
        u = self.uniforms()
        return {k: u[k] for k in ("u_orthographic", "u_exact_sphere")}


_MESHES: dict = {}


def setup(scene) -> SceneSetup:
    """Mesh (cached per mesh spec: several scenes share one), camera and lights of a scene."""
    key = json.dumps(scene.mesh, sort_keys=True)
    if key not in _MESHES:
        base = scene.path.parent if scene.path else None
        _MESHES[key] = geometry.build(scene.mesh, base)
    return SceneSetup(_MESHES[key], cam.from_spec(scene.camera, scene.width, scene.height),
                      cam.lights_from_spec(scene.lights), _exact_sphere(scene))


def _exact_sphere(scene) -> tuple:
    """(centre, radius) for glsl_fixed/surface.glsl where a sphere scene asks for exact normals."""
    mesh = scene.mesh
    if mesh.get("kind") != "sphere" or mesh.get("normals", "interpolated") != "exact":
        return (0.0, 0.0, 0.0, 0.0)
    if mesh.get("instances"):
        raise ValueError(f"{scene.path or scene.name}: [mesh] normals = \"exact\" is for one "
                         "sphere; remove instances or the exact normals")
    return (0.0, 0.0, 0.0, float(mesh.get("radius", 1.0)))
