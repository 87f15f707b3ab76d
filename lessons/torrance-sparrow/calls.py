"""Lesson torrance-sparrow, the calls: which of the student's functions to call, with which inputs
(the tables each scene needs and the probe tables, the texture coordinates on test normals and on
the 1999 paths' meshes). Runs in the student's sandboxed process, so it holds inputs only, never
the truth.

Every input the student's code reads takes a non-default, distinct value in some probe, so that a
hard-coded constant or a mixed-up argument changes an answer: table sizes no scene uses (and
different for T1 and T2), an index η other than the scenes' 1.5, several light directions, a view
direction of its own for every test vertex, normals of other lengths than 1.
"""
from __future__ import annotations

import math

import numpy as np

from playground.engine.scenesetup import setup
from playground.engine.camera import normalize

PROBE_SIZE = 256
PROBE_LIGHTS = (normalize([0.6, 0.5, 0.62]), normalize([0.97, 0.05, 0.2]))
# the probe tables: t1_table(m, eta, size), t2_table(m, size)
T1_PROBE = (0.27, 1.33, 77)
T2_PROBE = (0.42, 61)


def grid(size):
    """The cosines a table of ``size`` entries is for, per axis: c_i = i/(size − 1)."""
    return np.linspace(0.0, 1.0, size)


def rows_at(cos_theta, size):
    """The two rows of a ``size``-entry axis a linear lookup at ``cos_theta`` blends, and the
    weight of the second: (i0, i1, w). T1's one row where cos θ is constant (passes.collapse_t1,
    truth.t1_row_truth)."""
    x = float(np.clip(cos_theta, 0, 1)) * (size - 1)
    i0 = int(np.floor(x))
    return i0, min(i0 + 1, size - 1), x - i0


def probe_inputs(lights=PROBE_LIGHTS):
    """Deterministic test inputs for the given lights (rows split evenly among them): normals,
    their lengths 0.6–1.4 (texcoords and the shader get unnormalised normals), and a view
    direction per row within about 35° of +z. Per light, 4 rows have the light exactly behind
    (n = −l), 4 sit exactly at the highlight's peak (n = h), 2 have l = −v (no half vector) and
    8 are at grazing light and view on either side of n (cos θ = 0.15 … 0.45: Fresnel and the
    1/cos β of T2 at work)."""
    lights = np.atleast_2d(np.asarray(lights, dtype=np.float64))
    rng = np.random.default_rng(1999)
    n = normalize(rng.normal(size=(PROBE_SIZE, 3)) + [0.0, 0.0, 1.3])
    v = normalize(rng.normal(scale=0.35, size=(PROBE_SIZE, 3)) + [0.1, 0.2, 1.0])
    scale = rng.uniform(0.6, 1.4, size=(PROBE_SIZE, 1))
    part = np.arange(PROBE_SIZE) * len(lights) // PROBE_SIZE
    l = lights[part]
    side = normalize(np.cross(l, rng.normal(size=(PROBE_SIZE, 3))))
    wobble = rng.normal(scale=0.03, size=(PROBE_SIZE, 3))
    for k in range(len(lights)):
        rows = np.flatnonzero(part == k)
        n[rows[:4]] = -l[rows[:4]]                                   # light exactly behind
        n[rows[4:8]] = normalize(l[rows[4:8]] + v[rows[4:8]])        # at the highlight peak
        v[rows[8:10]] = -l[rows[8:10]]                               # l = −v: h undefined
        g = rows[10:18]                                              # grazing, mirrored
        c = np.linspace(0.15, 0.45, len(g))[:, None]
        h = c * l[g] + np.sqrt(1 - c * c) * side[g]
        v[g] = 2 * c * h - l[g]
        n[g] = normalize(h + wobble[g] * (np.arange(len(g)) % 2)[:, None])
    return n, l, v, scale


def entries_for_error(m, error) -> int:
    """The entries a table uniform in cos δ (the 1999 layout) needs for D looked up in it to be
    within ``error`` of D's peak: near the peak D ≈ D(1) exp(−2(1 − c)/m²), so linear
    interpolation errs by h²/8 · |D''| = h²/(2m⁴) of the peak, and N − 1 = 1/h ≥ 1/(m² √(2e)).
    Measured to be enough for m from 0.05 to 0.5 (the lesson text, "How many entries T1
    needs"); 16 at least, 16384 at most."""
    return int(min(16384, max(16, 1 + math.ceil(1.0 / (m * m * math.sqrt(2.0 * error))))))


def table_size(scene) -> int:
    """The scene's table size: ``[table] error`` sizes it for the roughness (entries_for_error,
    rounded up to a power of two), else ``[table] size``. A power of two, as OpenGL 1.2's
    textures had to be: llvmpipe also compiles a program again for textures whose sizes differ
    in being powers of two (a sampler's wrap code depends on it), so scenes whose tables all
    are share one compile of the student's shader (40–50 ms after every edit)."""
    error = scene.table.get("error")
    if error is not None:
        n = entries_for_error(float(scene.material["roughness"]), float(error))
        return 1 << (n - 1).bit_length()
    return int(scene.table.get("size", 128))


def table_keys(scene):
    m, eta = float(scene.material["roughness"]), float(scene.material.get("eta", 1.5))
    size = table_size(scene)
    return f"t1/{m:g}/{eta:g}/{size}", f"t2/{m:g}/{size}", (m, eta, size)


def probe_table_keys():
    m, eta, size = T1_PROBE
    m2, size2 = T2_PROBE
    return f"t1/{m:g}/{eta:g}/{size}", f"t2/{m2:g}/{size2}"


def table_requests(scenes):
    """Every table call, each once: [(which, key, args)], the scenes' then the probes'."""
    out = {}
    for sc in scenes:
        k1, k2, (m, eta, size) = table_keys(sc)
        out.setdefault(k1, ("t1", k1, (m, eta, size)))
        out.setdefault(k2, ("t2", k2, (m, size)))
    p1, p2 = probe_table_keys()
    out.setdefault(p1, ("t1", p1, T1_PROBE))
    out.setdefault(p2, ("t2", p2, T2_PROBE))
    return list(out.values())


def uses_vertex_coords(scene) -> bool:
    return scene.render.get("path", "pixel") != "pixel"


_asked: set = set()


def _call_table(call, which, key, args):
    if key not in _asked:
        _asked.add(key)
        call(key, "ts", "t1_table" if which == "t1" else "t2_table", *args)


def compute(student, scene, call):
    k1, k2, (m, eta, size) = table_keys(scene)
    _call_table(call, "t1", k1, (m, eta, size))
    _call_table(call, "t2", k2, (m, size))
    if "probe" not in _asked:
        _asked.add("probe")
        p1, p2 = probe_table_keys()
        _call_table(call, "t1", p1, T1_PROBE)
        _call_table(call, "t2", p2, T2_PROBE)
        for i, light in enumerate(PROBE_LIGHTS):
            n, _, v, scale = probe_inputs(light)
            call(f"probe/texcoords/{i}", "ts", "texcoords", n * scale, light.copy(), v)
    if uses_vertex_coords(scene):              # only the 1999 paths need per-vertex coordinates
        s = setup(scene)
        call(f"{scene.name}/texcoords", "ts", "texcoords", s.mesh.normals.copy(),
             s.lights[0].direction.copy(), s.camera.view_dir(s.mesh.positions))
