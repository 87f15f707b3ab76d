"""Lesson torrance-sparrow, the calls: which of the student's functions to call, with which inputs
(the tables each scene needs, the texture coordinates on test normals and on the 1999 paths'
meshes). Runs in the student's sandboxed process, so it holds inputs only, never the truth."""
from __future__ import annotations

import numpy as np

from playground.engine import render as rnd
from playground.engine.camera import normalize

PROBE_SIZE = 256
PROBE_LIGHTS = (normalize([0.6, 0.5, 0.62]), normalize([0.97, 0.05, 0.2]))


def probe_inputs():
    rng = np.random.default_rng(1999)
    n = normalize(rng.normal(size=(PROBE_SIZE, 3)) + [0.0, 0.0, 1.3])
    l = np.tile(PROBE_LIGHTS[0], (PROBE_SIZE, 1))
    l[PROBE_SIZE // 2:] = PROBE_LIGHTS[1]
    v = np.tile([0.0, 0.0, 1.0], (PROBE_SIZE, 1))
    n[:6] = -l[:6]                                   # light exactly behind
    n[6:12] = normalize(l[6:12] + v[6:12])           # at the highlight peak
    v[12:14] = -l[12:14]                             # l = -v: h undefined
    return n, l, v, rng.uniform(0.6, 1.4, size=(PROBE_SIZE, 1))


def table_keys(scene):
    m, eta = float(scene.material["roughness"]), float(scene.material.get("eta", 1.5))
    size = int(scene.table.get("size", 128))
    return f"t1/{m:g}/{eta:g}/{size}", f"t2/{m:g}/{size}", (m, eta, size)


def uses_vertex_coords(scene) -> bool:
    return scene.render.get("path", "pixel") != "pixel"


_asked: set = set()


def compute(student, scene, call):
    k1, k2, (m, eta, size) = table_keys(scene)
    for key, fn, args in ((k1, "t1_table", (m, eta, size)), (k2, "t2_table", (m, size))):
        if key not in _asked:
            _asked.add(key)
            call(key, "ts", fn, *args)
    if "probe" not in _asked:
        _asked.add("probe")
        n, _, v, scale = probe_inputs()
        for i, light in enumerate(PROBE_LIGHTS):
            call(f"probe/texcoords/{i}", "ts", "texcoords", n * scale, light.copy(), v.copy())
    if uses_vertex_coords(scene):              # only the 1999 paths need per-vertex coordinates
        s = rnd.setup(scene)
        call(f"{scene.name}/texcoords", "ts", "texcoords", s.mesh.normals.copy(),
             s.lights[0].direction.copy(), s.camera.view_dir(s.mesh.positions))
