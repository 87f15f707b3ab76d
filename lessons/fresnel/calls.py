"""Lesson fresnel, the calls: which of the student's functions to call, with which inputs.
Runs in the student's sandboxed process, loaded on its own, so it holds inputs only, never the
truth.

Besides each scene's table the checker asks for tables no scene uses (:data:`DIELECTRIC_PROBES`,
:data:`CONDUCTOR_PROBES`): indices on both sides of the scenes' (water, a diamond-like 2.4; a
bluish and a reddish made-up metal whose channels all differ), and sizes that are neither the
scenes' nor 256 nor a power of two, so that a hard-coded index, size or channel shows.
"""
from __future__ import annotations

# GL's blend-factor enums (glBlendFunc), the values blend_factors() returns
GL_ZERO, GL_ONE = 0, 1
GL_SRC_COLOR, GL_ONE_MINUS_SRC_COLOR = 0x0300, 0x0301
GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA = 0x0302, 0x0303
GL_DST_ALPHA, GL_ONE_MINUS_DST_ALPHA = 0x0304, 0x0305
GL_DST_COLOR, GL_ONE_MINUS_DST_COLOR = 0x0306, 0x0307
FACTOR_NAMES = {GL_ZERO: "zero", GL_ONE: "one", GL_SRC_COLOR: "src_color",
                GL_ONE_MINUS_SRC_COLOR: "one_minus_src_color", GL_SRC_ALPHA: "src_alpha",
                GL_ONE_MINUS_SRC_ALPHA: "one_minus_src_alpha", GL_DST_ALPHA: "dst_alpha",
                GL_ONE_MINUS_DST_ALPHA: "one_minus_dst_alpha", GL_DST_COLOR: "dst_color",
                GL_ONE_MINUS_DST_COLOR: "one_minus_dst_color"}

VARIANTS = ("add", "blend")          # L = F·Lm + Ld;  L = F·Lm + (1 − F)·Ld

DIELECTRIC_PROBES = ((1.33, 77), (2.4, 300))
CONDUCTOR_PROBES = (((0.35, 0.95, 1.6), (3.1, 2.5, 1.95), 45),
                    ((1.2, 0.6, 0.25), (6.5, 4.0, 2.8), 500))


def table_size(scene) -> int:
    return int(scene.table.get("size", 256))


def dielectric_key(eta, size) -> str:
    return f"dielectric/{float(eta):g}/{int(size)}"


def conductor_key(n, k, size) -> str:
    return "conductor/" + ",".join(f"{float(x):g}" for x in (*n, *k)) + f"/{int(size)}"


def table_request(scene) -> tuple:
    """(key, function, args) of the scene's own table."""
    m, size = scene.material, table_size(scene)
    if m.get("kind", "dielectric") == "conductor":
        n, k = tuple(map(float, m["n"])), tuple(map(float, m["k"]))
        return conductor_key(n, k, size), "conductor_table", (n, k, size)
    eta = float(m.get("eta", 1.5))
    return dielectric_key(eta, size), "dielectric_table", (eta, size)


def requests(scenes) -> list[tuple]:
    """Every table call, (key, function, args): the scenes' and then the probes."""
    asked = [table_request(sc) for sc in scenes]
    asked += [(dielectric_key(e, s), "dielectric_table", (e, s)) for e, s in DIELECTRIC_PROBES]
    asked += [(conductor_key(n, k, s), "conductor_table", (n, k, s))
              for n, k, s in CONDUCTOR_PROBES]
    return list({key: (key, fn, args) for key, fn, args in asked}.values())


_asked: set = set()


def compute(student, scene, call):
    for key, fn, args in requests([scene]) + [(f"blend/{v}", "blend_factors", (v,))
                                              for v in VARIANTS]:
        if key not in _asked:
            _asked.add(key)
            call(key, "fresnel", fn, *args)
