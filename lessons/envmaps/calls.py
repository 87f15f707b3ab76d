"""Lesson envmaps, the calls: which of the student's map builders to call, with which inputs.
Runs in the student's sandboxed process, loaded on its own, so it holds inputs only, never the
truth; the other lesson files take the scene's map description from here.

A scene's own ``[map]`` table says which map it uses: ``kind``, ``res``, ``samples`` (sub-samples
per texel and axis), ``precision``, ``seamless`` (cube maps), ``view`` (a sphere map's view:
``{eye, target}``, default the camera's) and ``environment`` ("default" or a lat-long file).
"""
from __future__ import annotations

import numpy as np

from playground.engine import camera as cam
from playground.engine import images
from playground.optics import environment

KIND_ID = {"sphere": 0, "cube": 1, "paraboloid": 2}
BUILDER = {"sphere": "sphere_map", "cube": "cube_map", "paraboloid": "paraboloid_map"}


# ---- the scene's map -----------------------------------------------------------------------------
def map_spec(scene) -> dict:
    spec = {"kind": "paraboloid", "res": 64, "samples": 2, "precision": "float32",
            "seamless": True, "environment": "default", **scene.extra.get("map", {})}
    if spec["kind"] not in KIND_ID:
        # only on this error path: this file runs beside the student's code, without the checker
        from playground.checking.submission import StudentError
        raise StudentError(f"{scene.path or scene.name}: [map] kind must be one of "
                           f"{sorted(KIND_ID)}, got {spec['kind']!r}")
    return spec


def eye_to_world(scene) -> np.ndarray:
    """The rotation from a map's own frame to the world: a sphere map's eye space (the camera's,
    or [map] view's), the world itself for cube and paraboloid maps."""
    spec = map_spec(scene)
    if spec["kind"] != "sphere":
        return np.eye(3)
    view = spec.get("view") or scene.camera
    return cam.look_at(view.get("eye", [0, 0, 5.0]), view.get("target", [0, 0, 0.0]),
                       view.get("up", [0, 1.0, 0]))[:3, :3].T


def map_key(scene) -> str:
    s = map_spec(scene)
    key = f"{s['kind']}/{s['res']}/{s['samples']}/{s['environment']}"
    return key + ("/" + ",".join(f"{x:.6f}" for x in eye_to_world(scene).ravel())
                  if s["kind"] == "sphere" else "")


def env_function(spec):
    """The environment as a function of directions: the default, or a lat-long file."""
    if spec["environment"] == "default":
        return environment.default_environment
    return environment.latlong_env(images.load_latlong(spec["environment"]))


def builder_args(scene) -> tuple:
    s = map_spec(scene)
    args = (env_function(s), int(s["res"]), int(s["samples"]))
    return args + ((eye_to_world(scene),) if s["kind"] == "sphere" else ())


# ---- child process -------------------------------------------------------------------------------
_asked: set = set()


def compute(student, scene, call):
    key = map_key(scene)
    if key not in _asked:                  # scenes that share a map get one build
        _asked.add(key)
        call(key, "maps", BUILDER[map_spec(scene)["kind"]], *builder_args(scene))


# ---- the GLSL probe's inputs ---------------------------------------------------------------------
def probe_inputs():
    """(n, v, r): random unit vectors plus the hard cases of each lookup."""
    rng = np.random.default_rng(1999)
    k = 256
    n = cam.normalize(rng.normal(size=(k, 3)))
    v = cam.normalize(rng.normal(size=(k, 3)))
    v *= np.sign(np.sum(n * v, -1, keepdims=True))             # the viewer on the normal's side
    v[:4] = n[:4]                                              # head on: r = n
    r = cam.normalize(rng.normal(size=(k, 3)))
    hard = np.array([[0, 0, 1], [0, 0, -1], [1, 0, 0], [-1, 0, 0], [0, 1, 0], [0.6, 0.8, 0],
                     [0.6, -0.8, 1e-7], [0.6, 0.8, -1e-7], [1e-3, 0, -1], [0, -1e-3, -1],
                     [1, 1, 1], [-1, 1, -1], [0.3, -0.2, -0.95], [0.01, 0.02, 0.9999]], float)
    r[:len(hard)] = cam.normalize(hard)
    return n, v, r
