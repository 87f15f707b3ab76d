"""Lesson phong-table, the calls: which of the student's functions to call, with which inputs.
Runs in the student's sandboxed process, so it holds inputs only, never the truth.

Every input the student's code reads takes a non-default, distinct value in some probe, so that a
hard-coded constant or a mixed-up argument changes an answer: table sizes other than the scenes'
(one above and one below them, neither 256 nor 1024), several light directions per model, a view
direction of its own for every test vertex.
"""
from __future__ import annotations

import numpy as np

from playground.engine.scenesetup import setup
from playground.engine.camera import normalize

PROBE_SIZE = 256

# phong_table(exponent, size) on sizes no scene uses: a table that ignores `size` (or hard-codes
# 256 or 1024) is too short for one of them
TABLE_PROBES = ((13.0, 333), (64.0, 1500))

# two lights per model for texcoords(); the shader probe uses all four in one run
PROBE_LIGHTS = {"phong": (normalize([0.6, 0.5, 0.62]), normalize([-0.45, 0.8, 0.4])),
                "blinn": (normalize([0.95, 0.05, 0.3]), normalize([-0.3, -0.55, 0.78]))}


def probe_inputs(lights):
    """Deterministic test inputs for the given light directions (rows split evenly among them):
    unit normals, a view direction per row (within about 35° of +z), and lengths 0.6–1.4 for
    the shader's unnormalised normals. Per light, 4 rows have the light exactly behind (n = −l),
    4 sit exactly at the highlight's peak (n = normalize(l + v): r = v and h = n), and in 4 the
    viewer is below the surface while the light is above (n·l > 0 > n·h: a negative cosine
    where the highlight is not gated, so that a lookup of negative cosines shows)."""
    lights = np.atleast_2d(np.asarray(lights, dtype=np.float64))
    rng = np.random.default_rng(1999)
    n = normalize(rng.normal(size=(PROBE_SIZE, 3)) + [0.0, 0.0, 1.2])
    v = normalize(rng.normal(scale=0.35, size=(PROBE_SIZE, 3)) + [0.1, 0.2, 1.0])
    scale = rng.uniform(0.6, 1.4, size=(PROBE_SIZE, 1))
    part = np.arange(PROBE_SIZE) * len(lights) // PROBE_SIZE
    l = lights[part]
    for k in range(len(lights)):
        rows = np.flatnonzero(part == k)
        n[rows[:4]] = -l[rows[:4]]                                   # light exactly behind
        n[rows[4:8]] = normalize(l[rows[4:8]] + v[rows[4:8]])        # exactly at the peak
        below = rows[8:12]
        n[below] = normalize(n[below] + 2 * l[below])
        nl = np.sum(n[below] * l[below], axis=-1, keepdims=True)
        v[below] = normalize(l[below] - 3 * nl * n[below])           # n·v = −2 n·l/|…|
    return n, l, v, scale


def table_size(scene) -> int:
    return int(scene.table.get("size", 256))


def table_key_for(exponent, size) -> str:
    return f"table/{float(exponent):g}/{int(size)}"


def table_key(scene):
    return table_key_for(scene.material["exponent"], table_size(scene))


def table_requests(scenes):
    """(key, exponent, size) of every phong_table() call: each scene's, then the probes."""
    asked = [(float(sc.material["exponent"]), table_size(sc)) for sc in scenes]
    return [(table_key_for(e, s), e, s) for e, s in dict.fromkeys(asked + list(TABLE_PROBES))]


_asked: set = set()


def compute(student, scene, call):
    key = table_key(scene)
    if key not in _asked:
        _asked.add(key)
        call(key, "phong", "phong_table", float(scene.material["exponent"]), table_size(scene))
    if "probe" not in _asked:
        _asked.add("probe")
        for exponent, size in TABLE_PROBES:
            key = table_key_for(exponent, size)
            if key not in _asked:
                _asked.add(key)
                call(key, "phong", "phong_table", exponent, size)
        for model, lights in PROBE_LIGHTS.items():
            for i, light in enumerate(lights):
                n, _, v, _ = probe_inputs(light)
                call(f"probe/texcoords/{model}/{i}", "phong", "texcoords", n, light.copy(), v,
                     model)
    if scene.render.get("path") == "vertex":
        s = setup(scene)
        call(f"{scene.name}/texcoords", "phong", "texcoords", s.mesh.normals.copy(),
             s.lights[0].direction.copy(), s.camera.view_dir(s.mesh.positions),
             scene.material.get("model", "phong"))
