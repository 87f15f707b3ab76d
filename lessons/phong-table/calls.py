"""Lesson phong-table, the calls: which of the student's functions to call, with which inputs.
Runs in the student's sandboxed process, so it holds inputs only, never the truth."""
from __future__ import annotations

import numpy as np

from playground.engine import render as rnd
from playground.engine.camera import normalize

PROBE_SIZE = 256


PROBE_LIGHTS = {"phong": normalize([0.6, 0.5, 0.62]), "blinn": normalize([0.95, 0.05, 0.3])}


def probe_inputs():
    """Deterministic test directions: random normals (lengths 0.6–1.4), a grazing light, fixed v."""
    rng = np.random.default_rng(1999)
    n = normalize(rng.normal(size=(PROBE_SIZE, 3)) + [0.0, 0.0, 1.2])
    l = np.tile(PROBE_LIGHTS["phong"], (PROBE_SIZE, 1))
    l[PROBE_SIZE // 2:] = PROBE_LIGHTS["blinn"]               # the second half: grazing light
    v = np.tile([0.0, 0.0, 1.0], (PROBE_SIZE, 1))
    n[:8] = -l[:8]                                            # light exactly behind
    n[8:16] = normalize(l[8:16] + v[8:16])                    # exactly at the highlight peak
    return n, l, v, rng.uniform(0.6, 1.4, size=(PROBE_SIZE, 1))


def table_key(scene):
    return f"table/{float(scene.material['exponent']):g}/{int(scene.table.get('size', 256))}"


_asked: set = set()


def compute(student, scene, call):
    key = table_key(scene)
    if key not in _asked:
        _asked.add(key)
        call(key, "phong", "phong_table", float(scene.material["exponent"]),
             int(scene.table.get("size", 256)))
    if "probe" not in _asked:
        _asked.add("probe")
        n, l, v, _ = probe_inputs()
        for model, light in PROBE_LIGHTS.items():
            call(f"probe/texcoords/{model}", "phong", "texcoords", n.copy(), light.copy(), v.copy(),
                 model)
    if scene.render.get("path") == "vertex":
        s = rnd.setup(scene)
        call(f"{scene.name}/texcoords", "phong", "texcoords", s.mesh.normals.copy(),
             s.lights[0].direction.copy(), s.camera.view_dir(s.mesh.positions),
             scene.material.get("model", "phong"))
