"""Lesson envmaps, the calls: which of the student's map builders to call, with which inputs.
Runs in the student's sandboxed process, loaded on its own, so it holds inputs only, never the
truth; the other lesson files take the scene's map description from here.

A scene's own ``[map]`` table says which map it uses: ``kind``, ``res``, ``samples`` (sub-samples
per texel and axis), ``precision``, ``seamless`` (cube maps), ``view`` (a sphere map's view:
``{eye, target}``, default the camera's) and ``environment`` ("default", "probe" or a lat-long file).

Besides the scenes' maps the checker asks for one small map of each kind (:data:`PROBES`), with
inputs no scene has: resolutions that differ between the kinds and from the scenes' (and from
constants such as 64 or 256, odd ones among them), 3 × 3 sub-samples instead of 2 × 2, another
environment (:func:`probe_environment`) and a sphere-map view from behind and above, so that a
hard-coded size, sample count, environment or view changes an answer.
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


# ---- the probes: maps no scene uses, with inputs no scene has ------------------------------------
PROBE_SUN = np.array([-0.48, 0.36, 0.8])


def probe_environment(dirs) -> np.ndarray:
    """The probes' environment: smooth, different in each channel, with no symmetry in x, y or z,
    and a bright blob (radiance about 40) towards (−0.48, 0.36, 0.8). Smooth, so that the float32
    rounding of a direction changes a texel by far less than the checker's tolerance; varied
    enough within a texel that a wrong sub-sample grid, sample count or orientation does not.
    It normalises its directions, as every environment of the playground does."""
    d = np.asarray(dirs, dtype=np.float64)
    d = d / np.linalg.norm(d, axis=-1, keepdims=True)
    x, y, z = d[..., 0], d[..., 1], d[..., 2]
    rgb = np.stack([1.0 + 0.6 * np.sin(5 * x + 2 * y + 1.3) * np.cos(3 * z - 0.4),
                    0.8 + 0.5 * np.cos(4 * y - 3 * z + 0.7 * x),
                    0.6 + 0.4 * np.sin(6 * z + x - 2 * y)], -1)
    blob = 40.0 * np.exp((d @ (PROBE_SUN / np.linalg.norm(PROBE_SUN)) - 1.0) / 0.01)
    return rgb + blob[..., None] * np.array([1.0, 0.8, 0.6])


class MapProbe:
    """A map the checker asks for that no scene draws: quacks like a scene for :func:`map_spec`,
    :func:`eye_to_world` and :func:`map_key` (a name, a [map] table, a camera for the view)."""

    def __init__(self, name, map_table, view=None):
        self.name, self.path = name, None
        self.extra = {"map": dict(map_table)}
        self.camera = dict(view or {})

    def __repr__(self):
        return f"MapProbe({self.name!r}, {self.extra['map']!r})"

    def to_dict(self) -> dict:
        return {"name": self.name, "map": self.extra["map"], "camera": self.camera}


PROBES = (
    MapProbe("probe_sphere", {"kind": "sphere", "res": 40, "samples": 3, "environment": "probe"},
             {"eye": [-2.6, 1.9, -2.9], "target": [0.2, -0.1, 0.3], "up": [0.3, 1.0, 0.1]}),
    MapProbe("probe_cube", {"kind": "cube", "res": 21, "samples": 3, "environment": "probe"}),
    MapProbe("probe_paraboloid", {"kind": "paraboloid", "res": 37, "samples": 3,
                                  "environment": "probe"}),
)


def env_function(spec):
    """The environment as a function of directions: the default, the probes', or a lat-long file."""
    if spec["environment"] == "default":
        return environment.default_environment
    if spec["environment"] == "probe":
        return probe_environment
    return environment.latlong_env(images.load_latlong(
        spec["environment"], spec.get("environment_convention", "playground")))


def builder_args(scene) -> tuple:
    s = map_spec(scene)
    args = (env_function(s), int(s["res"]), int(s["samples"]))
    return args + ((eye_to_world(scene),) if s["kind"] == "sphere" else ())


# ---- child process -------------------------------------------------------------------------------
_asked: set = set()


def compute(student, scene, call):
    for sc in [scene] + probes_for([scene]):   # the scene's map, then its kind's probe
        key = map_key(sc)
        if key not in _asked:              # scenes that share a map get one build
            _asked.add(key)
            call(key, "maps", BUILDER[map_spec(sc)["kind"]], *builder_args(sc))


def probes_for(scenes) -> list:
    """The probes of the map kinds that ``scenes`` use: what :func:`compute` asks for besides
    the scenes' own maps."""
    kinds = {map_spec(sc)["kind"] for sc in scenes}
    return [p for p in PROBES if map_spec(p)["kind"] in kinds]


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
