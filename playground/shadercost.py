"""Where a frame's time goes beyond the floor: ``playground bench --shader-cost``.

Each lesson scene (the solution's tables and maps) is drawn five ways, frame by frame
interleaved, with the same mesh, camera, target, pass count and readback:

* **floor**: a constant colour (what rasterising and reading back alone cost),
* **+ varyings**: a fragment stage that reads the interpolated position and normal,
* **no sampling**: the lesson's own passes with every texture lookup of their fragment stages
  replaced by a constant (a function-like macro ahead of the sources; the lookup's coordinate is
  still computed, through one ``fract``),
* **full**: the lesson's passes,
* **uniforms**: the same with the constants its pipelines were specialised with
  (``Pipeline.specialised``) left as uniforms: what the branches on them cost.

Differences between the first four are the cost of interpolation, of the shader's arithmetic and
of its texture lookups. The split is an estimate: a constant texel can change which branches a
shader takes (a normal map's zero fallback, a cube face), and a GPU overlaps these costs where
llvmpipe adds them.
"""
from __future__ import annotations

import dataclasses
import statistics
import sys
from pathlib import Path

from .bench import _floor_pipeline, interleaved, solution_scenes, write_report

NO_SAMPLING = """\
vec4 ablate_(float c) { return vec4(fract(c) * 1e-3 + 0.5); }
#define texture(s, c) ablate_((c).x)
#define textureLod(s, c, l) ablate_((c).x)
#define textureProj(s, c) ablate_((c).x)
#define texelFetch(s, c, l) ablate_(float((c).x))
"""
VARYINGS_FRAG = """\
in vec3 v_position;
in vec3 v_normal;
out vec4 frag_color;
void main() { frag_color = vec4(v_position + v_normal, 1.0); }
"""
VARIANTS = ("floor", "varyings", "no_sampling", "full", "uniforms")


def _no_sampling(p):
    from .engine.passes import Pipeline, Source
    pipe = Pipeline(p.pipeline.vertex, (Source("no_sampling.glsl", NO_SAMPLING),)
                    + tuple(p.pipeline.fragment))
    return dataclasses.replace(p, pipeline=pipe)


def _general(p):
    return dataclasses.replace(p, pipeline=p.pipeline.general or p.pipeline)


def _variants(passes, sc):
    """The pass lists of a scene: two stand-ins, the lesson's own without lookups, as it is and
    unspecialised."""
    from .engine import render as rnd
    from .engine.passes import Pass, Pipeline, Source, Target
    s = rnd.setup(sc)
    target = passes[0].target
    own = Target(sc.width, sc.height, target.precision)
    varyings = Pipeline(_floor_pipeline().vertex, (Source("varyings.frag", VARYINGS_FRAG),))
    made = {"floor": [Pass(_floor_pipeline(), own, rnd.gpu_geometry(s.mesh), uniforms=s.uniforms(),
                           cull=s.cull) for _ in passes],
            "varyings": [Pass(varyings, own, rnd.gpu_geometry(s.mesh), uniforms=s.uniforms(),
                              cull=s.cull) for _ in passes],
            "no_sampling": [_no_sampling(p) for p in passes], "full": passes,
            "uniforms": [_general(p) for p in passes]}
    return made, own


def measure(lesson, sc, lctx, repeats: int, rounds: int) -> dict:
    """Median ms per variant (medians of ``rounds`` rounds of ``repeats`` interleaved frames)."""
    from .engine import gpu
    from .engine.render import release_built
    passes, target, resources = lesson.module("passes").build(sc, lctx)
    made, own = _variants(passes, sc)
    targets = {"floor": own, "varyings": own, "no_sampling": target, "full": target,
               "uniforms": target}
    try:
        t = interleaved(gpu.context(), {v: (made[v], targets[v]) for v in VARIANTS}, repeats,
                        rounds)
        return {v: statistics.median(t[v]) for v in VARIANTS} | {"passes": len(passes)}
    finally:
        release_built(passes, [*resources, own])


def shader_cost(size: int = 512, repeats: int = 30, rounds: int = 3, out: Path | None = None,
                lesson_ids=None) -> int:
    """The table of every lesson scene's split, written to ``out/bench/shader_cost.{md,json}``."""
    import platform
    from .engine import gpu
    rows = []
    for lesson, lctx, sc in solution_scenes(size, lesson_ids, "bench --shader-cost"):
        r = {"lesson": lesson.id, "scene": sc.name, **measure(lesson, sc, lctx, repeats, rounds)}
        rows.append(r)
        print(f"{lesson.id}/{sc.name}: " + ", ".join(f"{v} {r[v]:.2f}" for v in VARIANTS)
              + " ms", file=sys.stderr)
    info = {"size": size, "repeats": repeats, "rounds": rounds, "renderer": gpu.info(),
            "machine": platform.platform(), "python": platform.python_version()}
    lines = [f"{size}² frames, medians of {rounds} rounds of {repeats} interleaved frames "
             f"({info['renderer'].get('renderer')}); shares of the full frame", "",
             "| lesson | scene | passes | full ms | floor | interpolation | arithmetic | "
             "texture lookups | full / floor | unspecialised / floor |", "|---" * 10 + "|"]
    for r in rows:
        f = r["full"]
        parts = (r["floor"], r["varyings"] - r["floor"], r["no_sampling"] - r["varyings"],
                 f - r["no_sampling"])
        lines.append(f"| {r['lesson']} | {r['scene']} | {r['passes']} | {f:.2f} | "
                     + " | ".join(f"{100 * x / f:.0f} %" for x in parts)
                     + f" | {f / r['floor']:.2f} | {r['uniforms'] / r['floor']:.2f} |")
    write_report(out, "shader_cost", info, rows, lines)
    return 0
