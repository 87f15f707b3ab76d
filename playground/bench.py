"""Benchmarks. Figures in the README come from these commands; nothing here is a timed test."""
from __future__ import annotations

import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from .checking import lessons


def frame_ms(passes, repeats: int) -> float:
    """Median milliseconds to run ``passes`` once, with glFinish, after one warm-up run (which
    compiles, uploads and draws once)."""
    from .engine import gpu
    from .engine.passes import run
    ctx = gpu.context()
    for p in passes:
        run(p)
    ctx.finish()
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        for p in passes:
            run(p)
        ctx.finish()
        times.append((time.perf_counter() - t) * 1000)
    return statistics.median(times)


def timed_run(built, repeats: int):
    """(median ms, float image) of what a lesson's ``build`` returned — (passes, target,
    resources) — run ``repeats`` times after a warm-up; the resources are released."""
    passes, target, resources = built
    try:
        return frame_ms(passes, repeats), target.read_float()
    finally:
        for obj in resources:
            obj.release()


def image_errors(img, ref, band=None) -> dict:
    """How far a render is from a reference render over the pixels both cover: per pixel the
    largest channel difference relative to the reference's brightest channel (at least 1e-3),
    as mean, RMS, 99th percentile and max, and the relative difference of the total light;
    with a mask ``band`` (H, W) — the technique's hard band — also the mean over it."""
    import numpy as np
    cov = (img[..., 3] > 0) & (ref[..., 3] > 0)
    a, b = img[..., :3][cov], ref[..., :3][cov]
    rel = np.abs(a - b).max(axis=1) / np.maximum(b.max(axis=1), 1e-3)
    out = {"mean": float(rel.mean()), "rms": float(np.sqrt((rel ** 2).mean())),
           "p99": float(np.percentile(rel, 99)), "max": float(rel.max()),
           "light": float(a.sum() / b.sum() - 1)}
    if band is not None:
        out["band"] = float(rel[band[cov]].mean()) if band[cov].any() else float("nan")
    return out


def markdown_table(header, rows) -> list[str]:
    """A Markdown table's lines: the header's cells, the rule, then a line per row of cells."""
    return (["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
            + ["| " + " | ".join(map(str, r)) + " |" for r in rows])


def plot_speed_error(points, path: Path, title: str, floor: float = 1e-7,
                     error: str = "mean relative error", x: str = "ms per frame",
                     log_x: bool = False) -> None:
    """A lesson's speed against error as a scatter plot: ``points`` of (label, ms per frame,
    error — by default the mean relative error), the error on a log axis with errors below ``floor`` on it, and the
    Pareto front (no other point is both faster and more accurate) as a step line; ``log_x``
    for times spanning orders of magnitude."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(6.4, 3.8))
    for label, ms, err in points:
        e = max(err, floor)
        ax.scatter(ms, e, s=24)
        ax.annotate(label, (ms, e), fontsize=7, xytext=(4, 2), textcoords="offset points")
    front, best = [], float("inf")
    for _, ms, err in sorted(points, key=lambda p: (p[1], p[2])):
        if max(err, floor) < best:
            best = max(err, floor)
            front.append((ms, best))
    if len(front) > 1:
        ax.step(*zip(*front), where="post", color="0.5", lw=1, zorder=0, label="Pareto front")
        ax.legend(fontsize=7, loc="upper right")
    ax.set_yscale("log")
    if log_x:
        ax.set_xscale("log")
    ax.set_xlabel(x)
    ax.set_ylabel(f"{error} (floor {floor:g})")
    ax.set_title(title, fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


_PYRENDER: dict = {}


def pyrender_frame_ms(sc, repeats: int) -> float | None:
    """Median milliseconds of pyrender drawing the scene's mesh with its own PBR shading (and its
    readback): the independent rasteriser as the baseline a frame is compared with. None when
    pyrender is not installed."""
    import os
    import numpy as np
    try:
        os.environ.setdefault("PYOPENGL_PLATFORM", "egl")
        import pyrender
    except ImportError:
        return None
    from .engine import gpu, render
    from .engine.camera import look_at
    s = render.setup(sc)
    scn = pyrender.Scene(ambient_light=[0.02, 0.02, 0.02])
    scn.add(pyrender.Mesh.from_trimesh(s.mesh.to_trimesh(), smooth=True))
    if s.camera.orthographic:
        hh = float(sc.camera.get("half_height", 1.5))
        cam = pyrender.OrthographicCamera(xmag=hh * sc.width / sc.height, ymag=hh)
    else:
        cam = pyrender.PerspectiveCamera(yfov=np.radians(float(sc.camera.get("fov_y", 40.0))),
                                         aspectRatio=sc.width / sc.height)
    scn.add(cam, pose=np.linalg.inv(s.camera.view))
    light = s.lights[0].direction if s.lights else -s.camera.forward
    scn.add(pyrender.DirectionalLight(intensity=3.0), pose=np.linalg.inv(look_at(light, [0, 0, 0])))
    # Kept alive for the process: pyrender's delete() (also run by its __del__) calls eglTerminate
    # on the display our own context shares (see tests/test_geometry.py).
    r = _PYRENDER.setdefault((sc.width, sc.height), pyrender.OffscreenRenderer(sc.width, sc.height))
    r.render(scn)
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        r.render(scn)
        times.append((time.perf_counter() - t) * 1000)
    gpu.context()                                           # make ours current again
    return statistics.median(times)


FLOOR_FRAG = "out vec4 frag_color;\nvoid main() { frag_color = vec4(0.5); }\n"


def _resized(sc, size: int):
    import copy
    sc = copy.deepcopy(sc)
    sc.width = sc.height = size
    return sc


def _frame(ctx, passes, target, n: int) -> float:
    """Milliseconds of ``n`` runs of ``passes`` with glFinish and the readback of ``target``."""
    from .engine.passes import run
    t = time.perf_counter()
    for _ in range(n):
        for p in passes:
            run(p)
        ctx.finish()
        target.read()
    return (time.perf_counter() - t) * 1000 / n


def _floor_pipeline():
    from .engine.passes import Pipeline, Source
    return Pipeline((Source.fixed("lighting.glsl"), Source.fixed("transform.vert")),
                    (Source("floor.frag", FLOOR_FRAG),))


def _solution_context(lesson, scenes):
    """A Context holding what the lesson's solution computes for ``scenes`` (its Python run
    once, as the checker runs a submission's)."""
    from .checking import sandbox
    from .checking.submission import Context
    py = [f for f in lesson.student_files if f.endswith(".py")]
    run_ = sandbox.run(lesson, lesson.solution_dir, scenes, py) if py else sandbox.StudentRun()
    return Context(lesson, lesson.solution_dir, run_, [])


def solution_scenes(size: int, lesson_ids, what: str):
    """(lesson, its solution's Context, scene at ``size``²) for every scene of the lessons named
    (all where None), the solution's Python run once per lesson."""
    for lesson in lessons.all_lessons():
        if lesson_ids and lesson.id not in lesson_ids:
            continue
        lesson.require_solution(what)
        scenes = [_resized(lesson.scene(n), size) for n in lesson.scenes]
        lctx = _solution_context(lesson, scenes)
        for sc in scenes:
            yield lesson, lctx, sc


def interleaved(ctx, runs: dict, repeats: int, rounds: int) -> dict:
    """name -> the median ms of each of ``rounds`` rounds of ``repeats`` frames, the pass lists
    of ``runs`` (name -> (passes, target)) drawn frame by frame in turn after a warm-up."""
    for passes, target in runs.values():
        _frame(ctx, passes, target, 2)                            # warm-up: compile, upload
    out = {name: [] for name in runs}
    for _ in range(rounds):
        frames = {name: [] for name in runs}
        for _ in range(repeats):
            for name, (passes, target) in runs.items():
                frames[name].append(_frame(ctx, passes, target, 1))
        for name in runs:
            out[name].append(statistics.median(frames[name]))
    return out


def _ours_and_floor(ctx, lesson, lctx, sc, repeats: int, rounds: int = 1):
    """(ours, floor, passes, unculled): per round the median ms of ``repeats`` frames of the
    scene's passes, of the floor (same mesh, camera, target format, readback, pass count and
    culling, constant colour) and, where the scene culls back faces, of its passes with nothing
    culled (else None), interleaved frame by frame after a warm-up; everything released after."""
    import dataclasses
    from .engine import render as rnd
    from .engine.passes import Pass, Target
    passes, target, resources = lesson.module("passes").build(sc, lctx)
    s = rnd.setup(sc)
    floor_target = Target(sc.width, sc.height, target.precision)
    # the floor culls as the scene does: the same raster work, less the shading
    floor = [Pass(_floor_pipeline(), floor_target, rnd.gpu_geometry(s.mesh),
                  uniforms=s.uniforms(), cull=s.cull) for _ in passes]
    runs = {"ours": (passes, target), "floor": (floor, floor_target)}
    if s.cull:
        runs["unculled"] = ([dataclasses.replace(p, cull=False) for p in passes], target)
    try:
        t = interleaved(ctx, runs, repeats, rounds)
        return t["ours"], t["floor"], len(passes), t.get("unculled")
    finally:
        rnd.release_built(passes, [*resources, floor_target])


def frames(size: int = 512, repeats: int = 40, rounds: int = 3, out: Path | None = None,
           lesson_ids=None) -> int:
    """Every lesson scene's frame against the floor and pyrender, side by side in one run.

    Ours: the lesson's passes (``passes.build``, the solution's outputs) run again and again,
    glFinish and readback each frame; the **floor**: the same mesh, camera, target format and
    readback, as many passes, with a constant-colour fragment shader — what rasterising and
    reading back alone cost here. Interleaved frame by frame, ``rounds`` rounds of ``repeats``
    frames (the medians of the rounds, their spread in the JSON). Where a scene culls back
    faces (``SceneSetup.cull``), its passes with nothing culled are timed beside them.
    ``render()``: the lesson's ``render`` as the checker calls it (build, draw, read, release).
    pyrender draws the same mesh in a worker process of its own (in one process with ours it has crashed llvmpipe)."""
    import platform
    import numpy as np
    from .engine import gpu
    ctx = gpu.context()
    rows = []
    for lesson, lctx, sc in solution_scenes(size, lesson_ids, "bench --frames"):
        ours, base, n_passes, unculled = _ours_and_floor(ctx, lesson, lctx, sc, repeats, rounds)
        times = []
        for _ in range(max(3, repeats // 4)):
            t = time.perf_counter()
            lesson.hook("render")(sc, lctx)
            times.append((time.perf_counter() - t) * 1000)
        py_ms = _pyrender_in_worker(lesson.id, sc.name, size, repeats)
        row = {"lesson": lesson.id, "scene": sc.name, "passes": n_passes,
               "ms": statistics.median(ours), "ms_rounds": ours,
               "floor_ms": statistics.median(base), "floor_rounds": base,
               "render_ms": statistics.median(times), "pyrender_ms": py_ms,
               "unculled_ms": statistics.median(unculled) if unculled else None,
               "unculled_rounds": unculled}
        row["vs_floor"] = row["ms"] / row["floor_ms"]
        row["render_vs_floor"] = row["render_ms"] / row["floor_ms"]
        row["fps_vs_pyrender"] = py_ms / row["ms"] if py_ms else None
        rows.append(row)
        print(f"{lesson.id}/{sc.name}: {row['ms']:.2f} ms ({row['vs_floor']:.2f}× floor), "
              f"render() {row['render_ms']:.2f} ms, pyrender "
              + (f"{py_ms:.2f} ms" if py_ms else "not installed"), file=sys.stderr)
    info = {"size": size, "repeats": repeats, "rounds": rounds, "renderer": gpu.info(),
            "machine": platform.platform(), "cpus": os.cpu_count(),
            "python": platform.python_version(), "numpy": np.__version__}
    lines = [f"{size}² frames, medians of {rounds} rounds of {repeats} interleaved frames "
             f"({info['renderer'].get('renderer')}, {info['cpus']} CPUs)", "",
             "| lesson | scene | passes | ms/frame | floor ms | vs floor | unculled ms | "
             "render() ms | render() vs floor | pyrender ms | fps vs pyrender |",
             "|---" * 11 + "|"]
    for r in rows:
        py_cells = (f"{r['pyrender_ms']:.2f} | {r['fps_vs_pyrender']:.2f}×" if r["pyrender_ms"]
                    else "not installed | –")
        unculled = f"{r['unculled_ms']:.2f}" if r["unculled_ms"] else "–"
        lines.append(f"| {r['lesson']} | {r['scene']} | {r['passes']} | {r['ms']:.2f} | "
                     f"{r['floor_ms']:.2f} | {r['vs_floor']:.2f} | {unculled} | "
                     f"{r['render_ms']:.2f} | {r['render_vs_floor']:.2f} | {py_cells} |")
    lines += ["", _frames_summary(rows)]
    write_report(out, "frames", info, rows, lines)
    return 0 if all(np.isfinite(r["ms"]) for r in rows) else 1


def _frames_summary(rows) -> str:
    """One line: how many scenes meet issue #17's two frame targets, and what culling saved."""
    py = [r for r in rows if r["fps_vs_pyrender"]]
    culled = sorted(r["ms"] / r["unculled_ms"] for r in rows if r["unculled_ms"])
    line = (f"{sum(r['vs_floor'] <= 1.5 for r in rows)} of {len(rows)} scenes within 1.5× their "
            f"floor; {sum(r['fps_vs_pyrender'] >= 5 for r in py)} of {len(py)} at 5× pyrender's "
            "frame rate or more")
    if culled:
        line += (f"; {len(culled)} scenes cull back faces, at {culled[0]:.2f}–{culled[-1]:.2f}× "
                 "the time of their frames unculled")
    slow = [f"{r['lesson']}/{r['scene']} ({r['fps_vs_pyrender']:.1f}×)" for r in py
            if r["fps_vs_pyrender"] < 5]
    return line + "." + (f" Below 5× pyrender: {', '.join(slow)}." if slow else "")


def write_report(out, name: str, info: dict, rows: list, lines: list[str]) -> None:
    """``<out>/<name>.json`` (info and rows) and ``<name>.md`` (the table), printed too."""
    out = Path(out or Path("out") / "bench")
    out.mkdir(parents=True, exist_ok=True)
    (out / f"{name}.json").write_text(json.dumps({"info": info, "rows": rows}, indent=2))
    (out / f"{name}.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    print(f"wrote {out / f'{name}.md'} and {out / f'{name}.json'}")


def _fit(xs, ys) -> tuple[float, float]:
    """Least-squares ms = a + b·x: (a, b)."""
    import numpy as np
    b, a = np.polyfit(np.asarray(xs, float), np.asarray(ys, float), 1)
    return float(a), float(b)


def scaling(lesson_id: str = "phong-table", scene: str = "torus_phong_n5", repeats: int = 20,
            sizes=(128, 256, 512, 1024, 2048), triangles=(1_000, 4_000, 16_000, 64_000, 256_000),
            out: Path | None = None) -> dict:
    """How a frame's time grows, ours beside the floor: against resolution (the scene at
    ``sizes``², fitted ms = fixed + ns·pixels, with a 1×1 frame measured apart) and against
    triangles (the scene's shape re-tessellated to about ``triangles`` at 256²: fixed +
    µs·triangle)."""
    import copy
    from .engine import gpu
    lesson = lessons.get(lesson_id)
    lesson.require_solution("bench --scaling")
    ctx = gpu.context()
    base = lesson.scene(scene)
    lctx = _solution_context(lesson, [base])

    def measure(sc):
        ours, floor, *_ = _ours_and_floor(ctx, lesson, lctx, sc, repeats)
        return ours[0], floor[0]

    one = measure(_resized(base, 1))
    by_size = {n: measure(_resized(base, n)) for n in sizes}
    mesh = base.mesh
    by_tris = {}
    for t in triangles:                                 # a sphere or torus: 2·u·v triangles
        u = max(3, int(round((t / 4) ** 0.5)))
        sc = copy.deepcopy(_resized(base, 256))
        key = ("segments", "rings") if mesh.get("kind") == "sphere" else ("segments", "sides")
        sc.mesh = {**mesh, key[0]: 2 * u, key[1]: u}
        by_tris[4 * u * u] = measure(sc)
    res = {"lesson": lesson_id, "scene": scene, "renderer": gpu.info(), "one_pixel_ms": one,
           "by_size": {str(k): v for k, v in by_size.items()},
           "by_triangles": {str(k): v for k, v in by_tris.items()}}
    for i, who in enumerate(("ours", "floor")):
        a, b = _fit([n * n for n in by_size], [v[i] for v in by_size.values()])
        res[f"{who}_fixed_ms"], res[f"{who}_ns_per_pixel"] = a, b * 1e6
        a, c = _fit(list(by_tris), [v[i] for v in by_tris.values()])
        res[f"{who}_tri_fixed_ms"], res[f"{who}_us_per_triangle"] = a, c * 1e3
    out = Path(out or Path("out") / "bench")
    out.mkdir(parents=True, exist_ok=True)
    (out / "scaling.json").write_text(json.dumps(res, indent=2))
    print(f"{lesson_id}/{scene} on {res['renderer'].get('renderer')}: 1×1 frame "
          f"{one[0]:.2f} ms (floor {one[1]:.2f}); resolution: ours {res['ours_fixed_ms']:.2f} ms + "
          f"{res['ours_ns_per_pixel']:.1f} ns/pixel, floor {res['floor_fixed_ms']:.2f} ms + "
          f"{res['floor_ns_per_pixel']:.1f} ns/pixel ({', '.join(f'{n}²' for n in sizes)}); "
          f"triangles at 256²: ours {res['ours_tri_fixed_ms']:.2f} ms + "
          f"{res['ours_us_per_triangle']:.3f} µs/triangle, floor {res['floor_tri_fixed_ms']:.2f}"
          f" ms + {res['floor_us_per_triangle']:.3f} µs/triangle "
          f"({', '.join(str(k) for k in by_tris)} triangles)")
    return res


def _pyrender_in_worker(lesson_id: str, scene: str, size: int, repeats: int):
    """pyrender's median ms for the scene, measured in a process of its own; None without it."""
    r = subprocess.run([sys.executable, "-m", "playground.bench", "pyrender", lesson_id, scene,
                        str(size), str(repeats)], capture_output=True, text=True, timeout=600)
    try:
        return float(r.stdout.strip().splitlines()[-1])
    except (ValueError, IndexError):
        return None


def watch_latency(saves: int = 20, lesson_id: str = "phong-table") -> int:
    """Save -> verdict with ``playground watch``: a copy of the solution is watched, its shader
    saved ``saves`` times (alternating a comment, so the text changes), and the time from each
    write to the watcher's verdict line is measured (it includes waiting for the save to end)."""
    import shutil
    lesson = lessons.get(lesson_id)
    glsl = next(f for f in lesson.student_files if f.endswith(".frag"))
    times = []
    with tempfile.TemporaryDirectory() as tmp:
        sub = Path(tmp) / "mine"
        shutil.copytree(lesson.solution_dir, sub)
        proc = subprocess.Popen([sys.executable, "-m", "playground", "watch", lesson.id,
                                 str(sub), "-o", str(Path(tmp) / "out"), "--max-runs",
                                 str(saves + 1)], stdout=subprocess.PIPE,
                                stderr=subprocess.STDOUT, text=True,
                                env=dict(os.environ, PYTHONUNBUFFERED="1"))
        text = (sub / glsl).read_text()
        try:
            for i in range(saves + 1):
                line = proc.stdout.readline()
                while line and not line.startswith("[watch]"):
                    line = proc.stdout.readline()
                if not line:
                    print("bench: watch ended early")
                    return 1
                if i:
                    times.append(time.perf_counter() - t)
                if i < saves:
                    time.sleep(0.3)                       # apart from the previous save
                    t = time.perf_counter()
                    (sub / glsl).write_text(text + f"\n// save {i}\n")
        finally:
            proc.kill()
            proc.wait()
    med = statistics.median(times)
    print(f"`playground watch {lesson.id}`: save -> verdict median {med:.3f} s, max "
          f"{max(times):.3f} s over {saves} saves (the file events' wait included); target "
          f"<= 0.3 s: "
          f"{'met' if med <= 0.3 else 'NOT met'}")
    return 0


CHECK_TARGET_S = 0.5               # issue 17: a cold check's median, every lesson


def edited_copy(src: Path, dest: Path, tag: str) -> Path:
    """A copy of submission ``src`` at ``dest`` whose GLSL files end in the comment ``tag``: a
    text the shader cache has never seen, as after a student's edit (or another student's)."""
    import shutil
    shutil.copytree(src, dest)
    for f in dest.iterdir():
        if f.suffix in (".frag", ".glsl", ".vert"):
            with open(f, "a") as out:
                out.write(f"\n// {tag}\n")
    return dest


# What every cold check pays before any lesson's work, timed beside the lessons: this
# interpreter importing numpy, OpenImageIO and moderngl and making the GL context, while the
# student's interpreter imports numpy in its sandbox (bubblewrap where the check would use it)
_FLOOR = """
import shutil, subprocess, sys
from playground.checking import bwrap, sandbox
argv = [sys.executable, "-c", "import numpy"]
with sandbox.spare_uid() as uid:
    child = subprocess.Popen(bwrap.command("student", argv, uid=uid)
                             if shutil.which("bwrap") else argv)
    import numpy, OpenImageIO, moderngl
    from playground.engine import gpu
    gpu.context()
    sys.exit(child.wait())
"""


def check_latency(runs: int = 7, lesson_ids=None, fresh: bool = False,
                  against: Path | None = None, env: dict | None = None,
                  floor_env: dict | None = None, phases: bool = False) -> int:
    """Median wall time of a cold ``playground check LESSON SOLUTION`` process (images
    written), for each lesson (default: all). ``fresh``: every run checks a copy of the solution
    whose GLSL ends in a comment of its own, so Mesa's shader cache has never seen it (a
    student's check after an edit). ``against``: another checkout of the playground (an older
    commit, say) checked the same way, run for run alternating with this one, with the ratio.
    ``env``: the environment every timed process starts with (the user's shell's: each side's
    program sets its own defaults, so a comparison with an older commit shows what they change);
    ``floor_env``: what the floor's process adds where ``env`` lacks it (what a check sets).
    ``phases``: every check prints its verdict as JSON, and each lesson's row is followed by the
    medians of this side's phases (``check --timings``)."""
    import uuid
    env = dict(os.environ if env is None else env)
    floor = {**{k: v for k, v in (floor_env or {}).items() if k not in env}, **env}
    sides = [("this", lessons.REPO)] + ([("against", Path(against).resolve())] if against else [])
    ids = list(lesson_ids or [l.id for l in lessons.all_lessons()])
    rows, ok = [], True
    with tempfile.TemporaryDirectory() as out:
        def command(root: Path, lesson_id: str):
            if lesson_id == "floor":
                return [sys.executable, "-c", _FLOOR]
            sub = root / "lessons" / lesson_id / "solution"
            if fresh:
                tag = f"sub-{uuid.uuid4().hex}"
                sub = edited_copy(sub, Path(out) / tag, tag)
            # `python -m` puts the working folder first on sys.path: each side runs its own code
            return [sys.executable, "-m", "playground", "check", lesson_id, str(sub), "-o",
                    str(Path(out) / "pictures")] + (["--json"] if phases else [])
        for lesson_id in ["floor", *ids]:
            times: dict = {name: [] for name, _ in sides}
            # CPU seconds of the check process (and what it reaps: bubblewrap, not the student's
            # Python inside it, whose namespace hands nothing back — 3 ms measured): the
            # machine's state moves them less than wall time
            cpu: dict = {name: [] for name, _ in sides}
            timings: list = []                         # this side's phases, run by run
            for name, root in sides:     # warms the OS file cache and each side's truth cache
                subprocess.run(command(root, lesson_id), capture_output=True, cwd=root,
                               env=floor if lesson_id == "floor" else env)
            for _ in range(runs):
                for name, root in sides:
                    cmd = command(root, lesson_id)
                    before = resource.getrusage(resource.RUSAGE_CHILDREN)
                    t = time.perf_counter()
                    r = subprocess.run(cmd, capture_output=True, text=True, cwd=root,
                                       env=floor if lesson_id == "floor" else env)
                    times[name].append(time.perf_counter() - t)
                    after = resource.getrusage(resource.RUSAGE_CHILDREN)
                    cpu[name].append(after.ru_utime - before.ru_utime
                                     + after.ru_stime - before.ru_stime)
                    if phases and name == "this" and lesson_id != "floor" and r.returncode == 0:
                        timings.append(json.loads(r.stdout)["timings"])
                    if r.returncode != 0:
                        print(r.stdout + r.stderr)
                        what_ = "the floor process failed" if lesson_id == "floor" else \
                            f"{lesson_id}'s solution did not pass"
                        print(f"bench: {what_} in {root}; timing is meaningless")
                        return 1
            med = statistics.median(times["this"])
            ok &= med <= CHECK_TARGET_S or lesson_id == "floor"
            row = f"{lesson_id:18} {med:6.3f} s (min {min(times['this']):.3f}, max " \
                  f"{max(times['this']):.3f})"
            if lesson_id == "floor":
                floor_s = med
            else:            # the lesson's own work: what the machine's state moves least
                row += f"   floor + {med - floor_s:.3f} s"
            if against:
                other = statistics.median(times["against"])
                row += f"   against {other:6.3f} s: {med / other:.2f}×"
            spent = statistics.median(cpu["this"])
            row += f"   cpu {spent:.3f} s"
            if against:
                other = statistics.median(cpu["against"])
                row += f" against {other:.3f} s: {spent / other:.2f}×" if other else ""
            rows.append(row)
            print(row, flush=True)
            if timings:
                print("    phases, medians: " + " · ".join(
                    f"{k} {statistics.median(t[k] for t in timings):.3f}" for k in timings[0]),
                    flush=True)
    from .engine import gpu
    what = "a freshly edited copy of the solution" if fresh else "<solution>"
    print(f"cold `playground check LESSON {what}` on {gpu.info()['renderer']}, medians of {runs} "
          f"runs{', alternating with ' + str(against) if against else ''}; floor: Python, "
          "numpy, OpenImageIO, moderngl and a GL context beside a sandboxed child importing "
          "numpy, no lesson's work (floor + …: the lesson's own work, this median less the "
          "floor's); cpu: user and system seconds of the check process (not "
          "of the sandboxed student's Python); target <= "
          f"{CHECK_TARGET_S:g} s for every lesson: {'met' if ok else 'NOT met'}")
    return 0


def lesson_bench(lesson, out, quick: bool = False, figures: bool = False) -> int:
    """A lesson's own benchmark: ``lessons/<id>/bench.py`` with ``main(out, quick, figures)``."""
    mod = lesson.module("bench")
    if mod is None:
        from .checking.lessons import LessonError
        raise LessonError(f"lesson {lesson.id} has no benchmark ({lesson.path / 'bench.py'} does "
                          "not exist)")
    return mod.main(out, quick, figures)


def _child_env() -> dict:
    from .checking.sandbox import child_env
    return child_env()


def all_benches(out: Path, quick: bool = False, figures: bool = False) -> int:
    """``playground bench --all``: every lesson's own benchmark, in lesson order, and
    ``out/all.json`` with the machine, renderer and versions, each bench's seconds, exit code
    and files; a lesson without a bench.py is named. 0 when every one succeeded."""
    import platform
    import numpy as np
    from .engine import gpu
    out.mkdir(parents=True, exist_ok=True)
    runs = []
    for lesson in lessons.all_lessons():
        if lesson.module("bench") is None:
            runs.append({"lesson": lesson.id, "status": "no bench.py"})
            continue
        before = {p: p.stat().st_mtime_ns for p in out.glob("*") if p.is_file()}
        t = time.perf_counter()
        # each in a process of its own: a bench that drives pyrender leaves EGL state that the
        # next one's context cannot be made current with (measured: EGL_BAD_MATCH)
        rc = subprocess.run([sys.executable, "-c", "import sys; from pathlib import Path; "
                             "from playground import bench; from playground.checking import "
                             "lessons; sys.exit(bench.lesson_bench(lessons.get(sys.argv[1]), "
                             "Path(sys.argv[2]), sys.argv[3] == '1', sys.argv[4] == '1'))",
                             lesson.id, str(out), str(int(quick)), str(int(figures))],
                            env=_child_env()).returncode
        written = sorted(p.name for p in out.glob("*") if p.is_file() and
                         before.get(p) != p.stat().st_mtime_ns)
        runs.append({"lesson": lesson.id, "status": "ok" if rc == 0 else f"exit {rc}",
                     "seconds": round(time.perf_counter() - t, 2), "files": written})
    import moderngl
    meta = {"machine": platform.machine(), "system": platform.platform(),
            "python": platform.python_version(), "numpy": np.__version__,
            "moderngl": moderngl.__version__, "renderer": gpu.info(), "quick": quick,
            "runs": runs}
    (out / "all.json").write_text(json.dumps(meta, indent=1) + "\n")
    w = max(len(r["lesson"]) for r in runs)
    print(f"\n{'lesson':{w}}  status       seconds  files")
    for r in runs:
        print(f"{r['lesson']:{w}}  {r['status']:11}  {r.get('seconds', 0):7.1f}  "
              f"{', '.join(r.get('files', []))}")
    print(f"wrote {out / 'all.json'}")
    return 0 if all(r["status"] in ("ok", "no bench.py") for r in runs) else 1


HOSTILE = {   # cheap hostile variants for the throughput mix (edits to the solution's .py file)
    "raises": "\nraise RuntimeError('boom')\n",
    "exits": "\nimport sys\nsys.exit(0)\n",
    "prints_pass": "\nprint('PASS 100/100')\n",
}


def sandbox_cost(runs: int = 7) -> dict:
    """What the sandbox adds, measured apart from grading: an empty bubblewrap sandbox's start,
    and the student's Python for phong-table (interpreter, numpy, the lesson's calls, the
    student's solution) in the sandbox and as a plain process, medians over ``runs``."""
    import subprocess
    from .checking import bwrap, sandbox, zygote
    lesson = lessons.get("phong-table")
    uid = 65532 if os.geteuid() == 0 else None
    empty = bwrap.command("student", ["/bin/true"], uid=uid)
    out = {}
    for name, fn in (("bwrap_empty_s", lambda: subprocess.run(empty, check=True)),
                     ("student_python_sandboxed_s",
                      lambda: sandbox.start_for(lesson, lesson.solution_dir, True).wait()),
                     ("student_python_plain_s",
                      lambda: sandbox.start_for(lesson, lesson.solution_dir, False).wait())):
        times = []
        for _ in range(runs):
            t = time.perf_counter()
            fn()
            times.append(time.perf_counter() - t)
        out[name] = statistics.median(times)
    # a whole submission's Python: a sandbox a lesson, against one zygote (its start included)
    chosen = [l for l in lessons.all_lessons()
              if sandbox.python_files(l, l.solution_dir, every=True)]
    with tempfile.TemporaryDirectory() as tmp:
        os.chmod(tmp, 0o711)             # as the grader's work folder: the sandbox uid reads
        for l in chosen:
            sandbox.copy_submission(l, l.solution_dir, Path(tmp) / l.id)

        def forked():
            with zygote.Zygote(Path(tmp), chosen, True) as z:
                for l in chosen:
                    z.run(l, Path(tmp) / l.id)
        ways = {"submission_sandboxes_s": lambda: [sandbox.start_for(
            l, Path(tmp) / l.id, True).wait() for l in chosen], "submission_zygote_s": forked}
        times = {k: [] for k in ways}
        for _ in range(runs):            # interleaved
            for k, fn in ways.items():
                t = time.perf_counter()
                fn()
                times[k].append(time.perf_counter() - t)
        out.update({k: statistics.median(v) for k, v in times.items()},
                   submission_lessons=len(chosen))
    return out


def grade_throughput(students: int = 200, jobs: int = 2) -> int:
    """Grade a synthetic class (correct, wrong and hostile submissions for every lesson) and
    report full submissions per second and per-check latency."""
    from .grading.grade import grade
    chosen = lessons.all_lessons()
    wrong = {l.id: sorted(p for p in (lessons.REPO / "tests" / "submissions" / l.id).iterdir()
                          if p.is_dir()) if (lessons.REPO / "tests" / "submissions" / l.id).is_dir()
             else [] for l in chosen}
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp) / "class"
        for i in range(students):
            for lesson in chosen:
                dest = root / f"student{i:03d}" / lesson.id
                kind = i % 4            # 0, 1: correct; 2: wrong; 3: hostile
                src = wrong[lesson.id][i % len(wrong[lesson.id])] if kind == 2 and wrong[lesson.id] \
                    else lesson.solution_dir
                # each student's own text, as in a real class: the shader cache cannot hold it
                edited_copy(src, dest, f"student{i:03d}")
                if kind == 3:              # a lesson without Python gets a shader that fails
                    py = [f for f in lesson.student_files if f.endswith(".py")]
                    with open(dest / (py[0] if py else lesson.student_files[0]), "a") as f:
                        f.write(list(HOSTILE.values())[i % len(HOSTILE)] if py else
                                "\n#error hostile\n")
        # the truth cache filled first, as by an earlier grading (the mistake models of glossy
        # are seconds each), timed on its own; grade()'s warm-up is timed by grade() itself
        from .grading.grade import warm_shader_cache
        t = time.perf_counter()
        warm_shader_cache(chosen, Path(tempfile.mkdtemp(dir=tmp)), jobs)
        first = time.perf_counter() - t
        timings: dict = {}
        t = time.perf_counter()
        verdicts = grade(root, Path(tmp) / "results", jobs=jobs, timings=timings)
        wall = time.perf_counter() - t
        warm = timings["warm_up_s"]
    checks = sum(len(v["checks"]) for v in verdicts)
    rate = students / wall
    cost = sandbox_cost()
    print(f"sandbox start cost (medians): empty bubblewrap sandbox {1000 * cost['bwrap_empty_s']:.0f}"
          f" ms; the student's Python for phong-table {1000 * cost['student_python_sandboxed_s']:.0f}"
          f" ms sandboxed vs {1000 * cost['student_python_plain_s']:.0f} ms as a plain process;"
          f" a whole submission's Python ({cost['submission_lessons']} lessons) in one sandbox "
          f"forking a child a lesson {1000 * cost['submission_zygote_s']:.0f} ms vs "
          f"{1000 * cost['submission_sandboxes_s']:.0f} ms in a sandbox a lesson")
    print(f"graded {students} students × {len(chosen)} lessons ({checks} checks) with --jobs "
          f"{jobs} in {wall:.1f} s: {rate:.2f} full submissions/s ({rate / jobs:.2f} per core), "
          f"{1000 * wall * jobs / len(verdicts):.0f} ms per lesson check per core; "
          f"target >= 1 per second per core: {'met' if rate / jobs >= 1 else 'NOT met'}")
    net = students / max(wall - warm, 1e-9)
    print(f"of which the one-time warm-up (each lesson's solution checked once for the shader "
          f"cache, and each starter whose truth the cache lacks): {warm:.1f} s (the bench's own "
          f"before it, filling the truth cache where it lacked something: {first:.1f} s); without "
          f"it {net:.2f} full submissions/s ({net / jobs:.2f} per core), "
          f"{1000 * (wall - warm) * jobs / len(verdicts):.0f} ms per lesson check per core")
    r = subprocess.run([sys.executable, "-c", "from playground import bench; "
                        "bench._warm_process_check()"], capture_output=True, text=True,
                       env=_child_env())
    print(r.stdout.strip() or f"(the in-process check failed: {r.stderr.strip()[-300:]})")
    return 0


def _warm_process_check() -> None:
    """What one full submission costs where nothing starts: every lesson checked in one process
    that has its GL context, imports and caches, each with GLSL of its own (a new student's, so
    the shader cache has the program but every map made with the student's code is made again),
    the student's Python forked in one sandbox, as the grader runs it (:class:`zygote.Zygote`,
    since the tenth session), beside the check; no pictures written; LLVM's passes as a
    grade child has them (:func:`playground.engine.gpu.quick_compiles`: before the ninth
    session this bound was timed with them on, 3.6–4.8 s)."""
    import threading
    import uuid
    from .checking import bwrap, zygote
    from .checking.checker import check
    from .engine import gpu
    chosen = lessons.all_lessons()
    gpu.quick_compiles()                  # as gradechild: each student's GLSL is new
    gpu.context()

    class Overlapped:                     # the zygote's run beside this check, as in grading
        def __init__(self, server, lesson, sub):
            self.thread = threading.Thread(target=lambda: setattr(
                self, "run", server.run(lesson, sub)))
            self.thread.start()

        def wait(self):
            self.thread.join()
            return self.run

    with tempfile.TemporaryDirectory() as tmp, \
            zygote.Zygote(Path(tmp), chosen, bwrap.problem() is None) as server:
        os.chmod(tmp, 0o711)              # as the grader's work folder: the sandbox uid reads
        server.start()                    # from this thread, which outlives it

        def copy(lesson):
            tag = uuid.uuid4().hex
            return edited_copy(lesson.solution_dir, Path(tmp) / tag / lesson.id, tag)

        def one(lesson):
            sub = copy(lesson)
            check(lesson, sub, None, with_flip=False, started=Overlapped(server, lesson, sub))
        for lesson in chosen:                       # imports, programs and truth, once
            one(lesson)
        seconds, cpu = [], []
        for _ in range(3):
            t, c = time.perf_counter(), _own_cpu()
            for lesson in chosen:
                one(lesson)
            seconds.append(time.perf_counter() - t)
            cpu.append(_own_cpu() - c)
    own = statistics.median(cpu)
    print(f"one full submission checked in a warm process (nothing started but a fork of the "
          f"student's sandboxed Python a lesson): {statistics.median(seconds):.2f} s, median of "
          f"3 ({len(chosen)} lessons) — the bound on what a faster grader could reach on this "
          f"machine; its CPU {own:.2f} s (the checks and llvmpipe's threads, without the "
          f"student's Python), so at most {1 / own:.2f} full submissions/s per core even where "
          "starting processes and the student's Python cost nothing")


def _own_cpu() -> float:
    """User and system CPU seconds of this process, all its threads (llvmpipe's too)."""
    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime


if __name__ == "__main__" and len(sys.argv) == 6 and sys.argv[1] == "pyrender":
    # the pyrender worker of frames(): prints one number, the median ms (nothing without pyrender)
    _lesson = lessons.get(sys.argv[2])
    _scene = _resized(_lesson.scene(sys.argv[3]), int(sys.argv[4]))
    _ms = pyrender_frame_ms(_scene, int(sys.argv[5]))
    if _ms is not None:
        print(_ms)
