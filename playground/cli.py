"""The ``playground`` command. Exit codes: 0 pass, 1 fail, 2 bad usage or unreadable input."""
from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

from .checking import ONE_BLAS_THREAD, lessons

_IMPORTED = time.perf_counter()     # `check --timings`: what came before the check, from here

OUT = Path("out")


class UsageError(Exception):
    pass


def _fmt_figures(f: dict) -> str:
    """The deciding figures of an image check, labelled: the max is the error after the
    neighbourhood (the one compared with ``fail`` and ``hard_fail``), at the pixel the hints
    name; the energy figures are the light of the brightest pixels and of the whole image,
    relative to the reference's."""
    if "rms" not in f:
        return ""
    k = 2 * int(f.get("neighbourhood", 1)) + 1
    label = f"max ({k}×{k}{', rel.' if f.get('relative') else ''})"
    flip = f" FLIP {f['flip_mean']:.4f}" if f.get("flip_mean") is not None else ""
    energy = (f"  light: highlight {f['energy_highlight']:+.2%} image {f['energy_object']:+.2%}"
              if "energy_highlight" in f else "")
    nan = f"  NaN/Inf {f['nonfinite_pixels']} px" if f.get("nonfinite_pixels") else ""
    return (f"rms {f['rms']:.4f}  {label} {f['max']:.4f} @ {tuple(f['max_at'])}  "
            f"over {f['percent_over_fail']:.2f}%{energy}{nan}{flip}")


def print_verdict(v, out_dir, lesson) -> None:
    from .grading.ids import terminal      # what the student's code printed may hold ESC
    print(f"{v.lesson}: {terminal(v.submission)}")
    said: dict = {}                 # messages -> the check that said them first
    for c in v.checks:
        print(f"  {c.status.upper():4}  {c.name:34} {c.score:g}/{c.max_score:g}  "
              f"{_fmt_figures(c.figures)}")
        key = tuple(c.messages)
        if c.messages and key in said:      # e.g. one reason no image could be rendered
            print(f"        - the same as for {said[key]}")
            continue
        said.setdefault(key, c.name)
        for m in c.messages:
            print("        - " + terminal(m, keep_lines=True).replace("\n", "\n          "))
    for m in v.messages:
        print("  " + terminal(m, keep_lines=True))
    if v.log.strip() and not v.passed:
        print("  your Python printed:\n    "
              + terminal(v.log.strip()[-1500:], keep_lines=True).replace("\n", "\n    "))
    not_here = lesson.not_here
    if not_here:
        what = "a scene" if len(not_here) == 1 else "scenes"
        print(f"  the grader also checks {', '.join(not_here)}, {what} held back from this pack "
              "(inputs of its own): code that is right here for the right reasons passes it")
    pics = f"   pictures: {out_dir}/" if out_dir else ""
    print(f"{'PASS' if v.passed else 'FAIL'}  score {v.score:g}/{v.max_score:g}  "
          f"({v.seconds:.2f} s){pics}")


def cmd_check(a) -> int:
    from .checking import sandbox
    lesson = lessons.get(a.lesson)
    if not Path(a.submission).is_dir():
        raise UsageError(f"{a.submission} is not a folder: pass the folder that holds your "
                         f"{', '.join(lesson.student_files)} (start from a copy of "
                         f"lessons/{lesson.id}/starter/).")
    out_dir = None if a.no_images else Path(a.output or OUT / "check" / lesson.id)
    if out_dir is not None:
        _writable(out_dir)
    if a.view:
        _lesson_view(lesson, a.view)        # an unknown name is told before the check, not after
    # the student's child process first (after every usage error, which would leave its folder):
    # it then runs while this one imports and sets up GL
    started = sandbox.start_for(lesson, Path(a.submission))
    from .engine.gpu import quick_compiles
    quick_compiles()
    from .checking.checker import check
    before = time.perf_counter() - _IMPORTED
    v = check(lesson, Path(a.submission), out_dir, with_flip=not a.no_flip, started=started)
    v.timings = {"before the check (the child started; numpy and the checker imported)":
                 round(before, 4), **v.timings}
    if a.json:
        print(json.dumps(v.to_dict(), indent=2, default=str))
    else:
        print_verdict(v, out_dir, lesson)
    if a.timings and not a.json:
        print("timings, from the import of playground.cli (Python's own start is not in them):")
        for what, seconds in v.timings.items():
            print(f"  {seconds:7.3f} s  {what}")
    if a.term and out_dir:
        from .engine.images import read, show_in_terminal
        for c in v.checks:
            if "compare" in c.images:
                print(c.name)
                show_in_terminal(read(c.images["compare"]))
    if a.view:
        write_views(lesson, out_dir or Path(a.output or OUT / "check" / lesson.id), a.view,
                    a.term and not a.json, Path(a.submission))
    return 0 if v.passed else 1


def _writable(folder: Path) -> None:
    """Make the pictures' folder now, so that one that cannot be written is said before the
    check runs, not after it."""
    try:
        folder.mkdir(parents=True, exist_ok=True)
        if not os.access(folder, os.W_OK):
            raise PermissionError(13, "Permission denied")
    except OSError as exc:
        raise UsageError(f"{folder}: the pictures cannot be written there "
                         f"({exc.strerror or exc}); pass a folder you can write to with -o "
                         "FOLDER, or --no-images to write none.") from None


def _lesson_view(lesson, name: str) -> bool:
    """Whether ``name`` is one of the lesson's own views (False: one of the engine's, which
    show a scene's inputs); a UsageError naming both lists when it is neither."""
    from .checking.submission import lesson_views
    own = lesson_views(lesson)
    if name in own:
        return True
    if name in _VIEW_NAMES:
        return False
    raise UsageError(f"--view {name}: there is no such view. Views of every lesson (a scene's "
                     f"inputs): {', '.join(_VIEW_NAMES)}; lesson {lesson.id}'s own (what your "
                     "code makes of them): " + (", ".join(f"{k} ({d})" for k, (d, _) in own.items())
                                                or "none"))


def write_views(lesson, out_dir: Path, name: str, term: bool = False,
                submission: Path | None = None) -> list[Path]:
    """Debug view ``name`` of every scene of the lesson, as ``<scene>.view-<name>.png``: an
    engine view of the scene's inputs, or a lesson view made with ``submission``'s code."""
    from .engine import images
    scenes = [lesson.scene(n) for n in lesson.scenes]
    if _lesson_view(lesson, name):
        from .checking.submission import render_lesson_view
        imgs = render_lesson_view(lesson, submission, scenes, name)
    else:
        from .engine.views import view
        imgs = {sc.name: view(sc, name) for sc in scenes}
    written = []
    for n, img in imgs.items():
        written.append(images.write(Path(out_dir) / f"{n}.view-{name}.png", img, encoded=True))
        if term:
            print(f"{n}: view {name}")
            images.show_in_terminal(img)
    return written


def cmd_check_all(a) -> int:
    from .checking.checker import check
    rows, ok = [], True
    for lesson in lessons.all_lessons():
        v = check(lesson, lesson.require_solution("check-all"), OUT / "check-all" / lesson.id)
        images = [c for c in v.checks if c.kind == "image"]
        worst = max((c.figures.get("max_after_neighbourhood", float("inf")) for c in images),
                    default=float("nan"))
        rows.append((lesson.id, f"{sum(c.passed for c in images)}/{len(images)}",
                     "PASS" if v.passed else "FAIL", f"{worst:.4f}", f"{v.seconds * 1000:.0f}"))
        ok &= v.passed
        if not v.passed:
            print_verdict(v, OUT / "check-all" / lesson.id, lesson)
    head = ("lesson", "images", "verdict", "worst error", "ms")
    widths = [max(len(str(r[i])) for r in rows + [head]) for i in range(5)]
    for r in [head] + rows:
        print("  ".join(str(x).ljust(w) for x, w in zip(r, widths)))
    return 0 if ok and rows else 1


def cmd_mutants(a) -> int:
    from .checking import mutants
    lesson = lessons.get(a.lesson)
    lesson.require_solution(f"mutants {lesson.id}")
    folder = Path(a.submissions) if a.submissions else mutants.submissions_dir(lesson)
    if not folder.is_dir():
        raise UsageError(f"no submissions for {lesson.id} at {folder} (the repository's "
                         "tests/submissions/<lesson>/; --submissions DIR for another folder)")
    progress = None if a.json or not sys.stdout.isatty() else (
        lambda e: print(f"  checked {e.name}", file=sys.stderr))
    result = mutants.run(lesson, folder, progress)
    print(json.dumps(result, indent=2) if a.json else mutants.table(result))
    return 0 if result["ok"] else 1


def cmd_tolerances(a) -> int:
    from .checking import mutants
    ok = True
    for lesson in [lessons.get(a.lesson)] if a.lesson else lessons.all_lessons():
        lesson.require_solution("tolerances")
        measured = mutants.measure_energy(lesson)
        if a.write:
            print(f"wrote {mutants.write_energy(lesson, measured)}", file=sys.stderr)
            lesson = lessons.load(lesson.path)                  # the tolerances just written
            for name, m in measured.items():
                tol = lesson.tolerance_for(name)
                m["tolerance_highlight"] = float(tol["energy_highlight"])
                m["tolerance_object"] = float(tol["energy_object"])
        ok &= all(m["tolerance_highlight"] >= m["measured_highlight"]
                  and m["tolerance_object"] >= m["measured_object"] for m in measured.values())
        if a.json:
            print(json.dumps({"lesson": lesson.id, "multiple": mutants.MULTIPLE,
                              "floor": mutants.FLOOR, "scenes": measured}, indent=2))
        else:
            print(mutants.tolerance_table(lesson, measured) + "\n")
    return 0 if ok else 1


def cmd_validate(a) -> int:
    """Check scene files against the schema without rendering; --schema prints the schema."""
    from .engine import schema
    if a.schema:
        print(schema_markdown())
        return 0
    if not a.scenes:
        raise UsageError("name scene files to validate, or --schema to print the format")
    bad = 0
    for path in a.scenes:
        try:
            sc = lessons.load_scene(path)
        except (schema.SchemaError, lessons.scene_mod.SceneError) as exc:
            from .grading.ids import terminal
            print(f"error: {terminal(exc, keep_lines=True)}", file=sys.stderr)
            bad += 1
            continue
        print(f"ok: {path} (lesson {sc.technique}, {sc.width}×{sc.height})")
    return 2 if bad else 0


def schema_markdown() -> str:
    """The scene format's keys as Markdown: the core tables, then each lesson's own."""
    from .engine import schema
    parts = ["The tables every scene may have:", "", schema.describe()]
    for lesson in lessons.all_lessons():
        own = lesson.scene_tables()
        if own:
            parts += ["", f"What `technique = \"{lesson.id}\"` adds "
                      f"(`lessons/{lesson.id}/scene_format.py`, `SCENE_TABLES`):", "",
                      schema.describe(own, core=False)]
    return "\n".join(parts)


def cmd_list(a) -> int:
    for l in lessons.all_lessons():
        # the instructor's copy names the scenes it holds back; the student pack, the ones it lacks
        held = f", {len(l.held_back)} held back from the student pack" if l.held_back else \
            f", and {len(l.not_here)} more the grader checks" if l.not_here else ""
        print(f"{l.order:3}  {l.id:20} {l.title}  ({len(l.scenes)} scenes{held}; edit: "
              f"{', '.join(l.student_files)})")
    return 0


# the names of engine.views.VIEWS, kept here so that the parser imports no GL
_VIEW_NAMES = ("normals", "view", "n.l", "n.v", "n.h", "h.l", "reflect", "cube-face",
               "paraboloid-half")


def _sweep(text: str) -> tuple[str, list]:
    """``TABLE.KEY=FROM:TO:N`` -> (key, N values evenly from FROM to TO)."""
    key, sep, rng = text.partition("=")
    parts = rng.split(":")
    try:
        lo, hi, n = float(parts[0]), float(parts[1]), int(parts[2])
        ok = sep and "." in key and len(parts) == 3 and 2 <= n <= 64
    except (ValueError, IndexError):
        ok = False
    if not ok:
        raise argparse.ArgumentTypeError(f"{text!r}: write TABLE.KEY=FROM:TO:N with 2 to 64 "
                                         "values, e.g. material.roughness=0.05:0.5:6")
    return key, [lo + (hi - lo) * i / (n - 1) for i in range(n)]


def cmd_render(a) -> int:
    from .engine import images
    from .checking.submission import render_submission
    sc = lessons.load_scene(a.scene, a.set or ())
    lesson = lessons.get(sc.technique)
    if a.env:
        if "map" not in sc.extra:
            raise UsageError(f"--env: {a.scene} has no [map] table, so it looks up no "
                             "environment (scenes of the envmaps lesson do)")
        from .engine.images import load_latlong
        load_latlong(a.env, a.env_convention)   # a clear error here, before any student code
        sc.extra["map"]["environment"] = str(Path(a.env).resolve())
        sc.extra["map"]["environment_convention"] = a.env_convention
    if a.size:
        sc.width, sc.height = a.size
    source = Path(a.submission) if a.submission else \
        lesson.require_solution("render SCENE (without --submission)")
    if a.view:
        if _lesson_view(lesson, a.view):
            from .checking.submission import render_lesson_view
            img = render_lesson_view(lesson, source, [sc], a.view)[sc.name]
        else:
            from .engine.views import view
            img = view(sc, a.view)
        images.write(a.output, img, encoded=True)
        print(f"wrote {a.output} (view {a.view} of {sc.name}, {sc.width}×{sc.height})")
        return 0
    if a.sweep:
        return _render_sweep(a, sc, lesson, source)
    img = render_submission(lesson, source, [sc])[sc.name]
    images.write(a.output, img)
    print(f"wrote {a.output} ({sc.width}×{sc.height}, lesson {lesson.id})")
    if a.term:
        images.show_in_terminal(img)
    return 0


def _render_sweep(a, sc, lesson, source) -> int:
    """``render --sweep``: the scene at each value of one key, side by side, labelled."""
    from .checking.compare import display
    from .checking.report import side_by_side
    from .checking.submission import render_submission
    from .engine import images, scene as scene_mod
    key, values = a.sweep
    scenes = []
    for i, v in enumerate(values):
        data = scene_mod.apply_settings(sc.to_dict(), [f"{key}={v!r}"], "--sweep")
        data.pop("name", None)
        scenes.append(scene_mod.from_dict(data, f"{sc.name}_{i}", sc.path, lesson.scene_tables()))
    rendered = render_submission(lesson, source, scenes)
    sheet = side_by_side([(f"{key.split('.')[-1]} = {v:.4g}", display(rendered[s.name]))
                          for s, v in zip(scenes, values)])
    images.write(a.output, sheet, encoded=True)
    print(f"wrote {a.output} ({len(values)} renders of {sc.width}×{sc.height}, {key} from "
          f"{values[0]:.4g} to {values[-1]:.4g}, lesson {lesson.id})")
    return 0


def cmd_watch(a) -> int:
    from .engine.gpu import quick_compiles
    from .watch import watch
    quick_compiles()                      # every save is GLSL the driver has never seen
    lesson = lessons.get(a.lesson)
    if not Path(a.submission).is_dir():
        raise UsageError(f"{a.submission} is not a folder: pass the folder that holds your "
                         f"{', '.join(lesson.student_files)}.")
    out_dir = Path(a.output or OUT / "watch" / lesson.id)
    # --set: every scene with the changed values, validated now (a bad key stops here, before
    # any check), drawn with the new code after every save; the verdict stays the unchanged one
    changed = [lessons.load_scene(lesson.path / "scenes" / f"{n}.toml", a.set)
               for n in lesson.scenes] if a.set else []
    lesson_view = bool(a.view) and _lesson_view(lesson, a.view)
    if a.view and not lesson_view:      # the scene's inputs: no save changes them, so drawn once
        paths = write_views(lesson, out_dir, a.view, a.term)
        print(f"wrote the {a.view} view of {len(paths)} scenes to {out_dir}/")

    def after(v):
        from .checking.submission import StudentError, render_submission
        from .engine import images
        from .engine.passes import ShaderError
        try:
            if lesson_view:
                paths = write_views(lesson, out_dir, a.view, a.term, Path(a.submission))
                print(f"wrote the {a.view} view of {len(paths)} scenes to {out_dir}/")
            if changed:
                for name, img in render_submission(lesson, Path(a.submission), changed).items():
                    images.write(out_dir / f"{name}.set.png", img)
                    if a.term:
                        print(f"{name} with {', '.join(a.set)}")
                        images.show_in_terminal(img)
                print(f"wrote {len(changed)} scenes with {', '.join(a.set)} to "
                      f"{out_dir}/<scene>.set.png")
        except (StudentError, ShaderError) as exc:
            print(f"[watch] nothing drawn with your new code: {exc}")
    return watch(lesson, Path(a.submission), out_dir, print_verdict, a.term, a.max_runs,
                 after=after if (lesson_view or changed) else None)


def cmd_figures(a) -> int:
    from .engine import images
    from .checking.submission import render_submission
    for lesson in [lessons.get(a.lesson)] if a.lesson else lessons.all_lessons():
        scenes = [lessons.load_scene(lesson.path / "figures" / f"{n}.toml")
                  for n in lesson.meta.get("figures", [])]
        solution = lesson.require_solution("figures")
        for name, img in render_submission(lesson, solution, scenes).items():
            print("wrote", images.write(lesson.path / "figures" / f"{name}.png", img,
                                        keep_identical=True))
        composites = lesson.module("figures")          # a lesson's own figures.py, if any
        for path in composites.main(lesson.path / "figures") if composites else []:
            print("wrote", path)
    return 0


def cmd_slides(a) -> int:
    from . import slides
    out = Path(a.output or OUT / "slides")
    built = slides.build(out, px=a.px, only=a.only, lang=a.lang,
                         deck=Path(a.deck) if a.deck else slides.DECK)
    w = max(len(s.name) for s in built)
    for s in built:
        print(f"{s.name:{w}}  {s.status}")
    shown = sum(bool(s.images) for s in built)
    missing = [s.name for s in built if s.status.startswith("missing")]
    print(f"wrote {out / 'deck.pdf'} and {out / 'deck.pptx'}: {shown} slides and the title"
          + (f"; missing (their lessons are not built yet): {', '.join(missing)}" if missing
             else "") + f"; figures in {out / 'figures'}")
    return 0


def cmd_refs(a) -> int:
    from .checking import references
    for lesson in [lessons.get(a.lesson)] if a.lesson else lessons.all_lessons():
        lesson.require_solution("refs")
        for name, what in references.make(lesson, a.only_missing, a.only_failed):
            print(f"{lesson.id}/{name}: {what}")
    return 0


def cmd_export(a) -> int:
    from .grading.export import export_student
    from .grading.export import SETUP
    dest = export_student(Path(a.dir))
    print(f"student pack written to {dest} (no solution/ folders, its own README.md); students "
          f"run `{SETUP}` in it, then `.venv/bin/playground check LESSON MY_DIR`")
    return 0


def cmd_grade(a) -> int:
    from .grading.grade import grade
    from .grading.ids import terminal
    verdicts = grade(Path(a.submissions), Path(a.output), a.lessons, a.jobs, a.timeout,
                     sandboxed=not a.no_sandbox, flip=a.flip)
    students = sorted({v["student"] for v in verdicts})
    print(f"graded {len(students)} students × {len({v['lesson'] for v in verdicts})} lessons: "
          f"{sum(v['passed'] for v in verdicts)}/{len(verdicts)} passed; results in "
          f"{terminal(a.output)}/ "
          f"(gradebook.csv, junit.xml, report/index.html, students/*/results.json)")
    return 0


def cmd_bundle(a) -> int:
    from .grading.autograder import build
    out = build(Path(a.output), a.lessons)
    print(f"wrote {out}: upload it as the Gradescope autograder (setup.sh, run_autograder, the "
          "checker and the reference images; no solutions)")
    return 0


def cmd_doctor(a) -> int:
    from .engine import gpu
    try:
        info = gpu.info()
    except gpu.GPUError as exc:
        print(f"rendering impossible: {exc}")
        return 1
    for k, v in info.items():
        print(f"{k:18} {v}")
    from .engine.passes import Target
    t = Target(4, 4)
    t.fbo.clear(0.25, 0.5, 2.0, 1.0)
    px = t.read()
    t.release()
    ok = abs(float(px[0, 0, 2]) - 2.0) < 1e-6
    print(f"{'float readback':18} {'ok (values above 1 survive)' if ok else 'BROKEN'}")
    return 0 if ok else 1


def cmd_bench(a) -> int:
    if a.check_latency:
        from .bench import check_latency
        chosen = [lessons.get(a.lesson)] if a.lesson else lessons.all_lessons()
        for lesson in chosen:
            lesson.require_solution("bench --check-latency")
        if a.against and not (Path(a.against) / "playground" / "cli.py").is_file():
            raise UsageError(f"--against {a.against}: not a checkout of the playground (no "
                             "playground/cli.py in it); make one with `git worktree add DIR REV`.")
        return check_latency(a.runs, [l.id for l in chosen], fresh=a.fresh, against=a.against,
                             env=shell_env(), floor_env=ONE_BLAS_THREAD, phases=a.phases)
    if a.frames:
        from .bench import frames
        return frames(a.size, a.repeats,
                      lesson_ids=[lessons.get(a.lesson).id] if a.lesson else None)
    if a.shader_cost:
        from .shadercost import shader_cost
        return shader_cost(a.size, a.repeats, lesson_ids=[lessons.get(a.lesson).id] if a.lesson
                           else None)
    if a.watch_latency:
        from .bench import watch_latency
        lessons.get(a.lesson or "phong-table").require_solution("bench --watch-latency")
        return watch_latency(lesson_id=a.lesson or "phong-table")
    if a.scaling:
        from .bench import scaling
        scaling()
        return 0
    if a.grade_throughput:
        from .bench import grade_throughput
        for lesson in lessons.all_lessons():       # its synthetic class is made of solutions
            lesson.require_solution("bench --grade-throughput")
        return grade_throughput(a.students, a.jobs)
    if a.all:
        from .bench import all_benches
        for lesson in lessons.all_lessons():
            lesson.require_solution("bench --all")
        return all_benches(OUT / "bench", a.quick, a.figures)
    if not a.lesson:
        raise UsageError("say what to measure: `playground bench --check-latency` or "
                         "`playground bench LESSON` (lessons with a bench.py)")
    from .bench import lesson_bench
    lesson = lessons.get(a.lesson)
    lesson.require_solution(f"bench {lesson.id}")
    return lesson_bench(lesson, OUT / "bench", a.quick, a.figures)


def _size(text: str) -> tuple[int, int]:
    w, sep, h = text.lower().partition("x")
    if not (sep and w.isdigit() and h.isdigit() and 1 <= int(w) <= 16384 and 1 <= int(h) <= 16384):
        raise argparse.ArgumentTypeError(f"{text!r} is not a size like 1920x1080 (1 to 16384 "
                                         "pixels each way)")
    return int(w), int(h)


COMMANDS = ("check", "check-all", "mutants", "tolerances", "validate", "list", "render",
            "figures", "slides", "refs", "export-student", "grade", "autograder-bundle",
            "doctor", "watch", "bench")


class _Unbuilt:
    """A subcommand's parser that :func:`parser` leaves out: takes its arguments, makes none."""

    def __getattr__(self, name):
        return lambda *a, **k: self


def parser(only: str | None = None) -> argparse.ArgumentParser:
    """The command line. ``only``: build that subcommand's parser alone — the one being run —
    since argparse's parsers and arguments cost 8–14 ms for all sixteen against 1 ms for one
    (its gettext lookups per parser and argument), a cold check's own work; ``playground -h``
    and a misspelt command get them all."""
    from . import __version__
    p = argparse.ArgumentParser(prog="playground", description=__doc__)
    p.add_argument("--version", action="version", version=f"playground {__version__}")
    sub = p.add_subparsers(dest="cmd", required=True)

    def add(name, **kw):
        return sub.add_parser(name, **kw) if only in (None, name) else _Unbuilt()
    s = add("check", help="check a submission folder against a lesson's references")
    s.add_argument("lesson")
    s.add_argument("submission")
    s.add_argument("-o", "--output", help="folder for the pictures (default out/check/LESSON)")
    s.add_argument("--json", action="store_true", help="print the verdict as JSON")
    s.add_argument("--term", action="store_true", help="show the pictures in the terminal")
    s.add_argument("--no-images", action="store_true", help="write no pictures")
    s.add_argument("--no-flip", action="store_true", help="skip the FLIP perceptual metric")
    s.add_argument("--timings", action="store_true", help="say where the check's time went, "
                   "phase by phase (also in --json)")
    s.add_argument("--view", metavar="NAME",
                   help="also write a debug view of every scene (<scene>.view-NAME.png): its "
                        "inputs (" + ", ".join(_VIEW_NAMES) + ") or the lesson's own, made "
                        "with your code (the lesson's README lists them)")
    s.set_defaults(fn=cmd_check)
    s = add("check-all", help="render and check every lesson's reference solution")
    s.set_defaults(fn=cmd_check_all)
    s = add("mutants", help="run a lesson's solution, starter and wrong and correct "
                       "submissions through the checker: caught/passed per submission and check")
    s.add_argument("lesson")
    s.add_argument("--submissions", help="folder of submissions (default "
                   "tests/submissions/LESSON; its CORRECT file names the correct ones)")
    s.add_argument("--json", action="store_true", help="print the result as JSON")
    s.set_defaults(fn=cmd_mutants)
    s = add("tolerances", help="measure the energy figures of the solution shifted by "
                       "half a pixel, and the energy tolerances they call for")
    s.add_argument("lesson", nargs="?")
    s.add_argument("--json", action="store_true")
    s.add_argument("--write", action="store_true", help="write the tolerances the rule gives "
                   "into the lesson's lesson.toml ([tolerance] table)")
    s.set_defaults(fn=cmd_tolerances)
    s = add("validate", help="check scene files against the schema, without rendering")
    s.add_argument("scenes", nargs="*")
    s.add_argument("--schema", action="store_true", help="print the scene format (Markdown)")
    s.set_defaults(fn=cmd_validate)
    s = add("list", help="list the lessons")
    s.set_defaults(fn=cmd_list)
    s = add("render", help="render any scene file to EXR, HDR or PNG")
    s.add_argument("scene")
    s.add_argument("-o", "--output", required=True)
    s.add_argument("--submission", help="render with these files instead of the lesson's solution")
    s.add_argument("--set", action="append", metavar="TABLE.KEY=VALUE",
                   help="change a scene value (a TOML value, e.g. material.roughness=0.2); "
                        "repeatable; checked by the scene schema")
    s.add_argument("--view", metavar="NAME",
                   help="a debug view, per pixel: what the scene feeds a shader ("
                        + ", ".join(_VIEW_NAMES) + ") or the lesson's own, made with the "
                        "submission's code (the lesson's README lists them)")
    s.add_argument("--sweep", type=_sweep, metavar="TABLE.KEY=FROM:TO:N",
                   help="render N values of one key side by side (a contact sheet)")
    s.add_argument("--size", type=_size, metavar="WxH",
                   help="image size in pixels instead of the scene's [output], e.g. 1920x1080")
    s.add_argument("--env", help="a lat-long (2:1) HDR, EXR or PNG environment for scenes with a "
                   "[map] table, instead of the procedural default")
    s.add_argument("--env-convention", default="playground",
                   choices=["playground", "mitsuba", "threejs"],
                   help="the renderer the --env image was made for: its centre direction and "
                        "row layout (default: this project's, -z at the centre)")
    s.add_argument("--term", action="store_true")
    s.set_defaults(fn=cmd_render)
    s = add("figures", help="re-render the lesson text's figures")
    s.add_argument("lesson", nargs="?")
    s.set_defaults(fn=cmd_figures)
    s = add("slides", help="the lecture deck from slides/deck.toml: PDF, PPTX, figures")
    s.add_argument("-o", "--output", help="folder (default out/slides)")
    s.add_argument("--only", metavar="NAME", help="rebuild this slide's figure only")
    s.add_argument("--lang", choices=("en", "de"), default="en",
                   help="slide titles in English or as the talk gave them, in German")
    s.add_argument("--px", type=int, default=384, help="rendered scenes' width in pixels")
    s.add_argument("--deck", help="another deck file (default slides/deck.toml)")
    s.set_defaults(fn=cmd_slides)
    s = add("refs", help="re-render reference images from the solutions")
    s.add_argument("lesson", nargs="?")
    g = s.add_mutually_exclusive_group()
    g.add_argument("--only-missing", action="store_true")
    g.add_argument("--only-failed", action="store_true")
    s.set_defaults(fn=cmd_refs)
    s = add("export-student", help="write a student pack: the project without solutions")
    s.add_argument("dir")
    s.set_defaults(fn=cmd_export)
    s = add("grade", help="grade a class: one folder per student, one per lesson inside")
    s.add_argument("submissions")
    s.add_argument("-o", "--output", required=True, help="results folder")
    s.add_argument("--lessons", nargs="+", help="only these lessons (default: all)")
    s.add_argument("--jobs", type=int, default=os.cpu_count() or 1,
                   help="students checked in parallel (default: one per core)")
    s.add_argument("--timeout", type=float, help="wall-clock seconds per student and lesson "
                   "(default: the lesson's time limit + 30)")
    s.add_argument("--flip", action="store_true",
                   help="add the FLIP perceptual metric to failed images' pictures (informs, "
                        "never decides; the largest cost of a wrong submission)")
    s.add_argument("--no-sandbox", action="store_true",
                   help="grade without bubblewrap (student code then runs with your rights: "
                        "the results have no integrity, and say so)")
    s.set_defaults(fn=cmd_grade)
    s = add("autograder-bundle", help="write a Gradescope autograder zip")
    s.add_argument("-o", "--output", required=True)
    s.add_argument("--lessons", nargs="+", help="only these lessons (default: all)")
    s.set_defaults(fn=cmd_bundle)
    s = add("doctor", help="say whether and how this machine can render")
    s.set_defaults(fn=cmd_doctor)
    s = add("watch", help="check a submission again whenever one of its files is saved")
    s.add_argument("lesson")
    s.add_argument("submission")
    s.add_argument("-o", "--output", help="pictures (default out/watch/LESSON)")
    s.add_argument("--term", action="store_true",
                   help="preview the images that do not pass in the terminal")
    s.add_argument("--max-runs", type=int, help="stop after this many checks (scripts, tests)")
    s.add_argument("--view", metavar="NAME",
                   help="write a debug view of every scene (<scene>.view-NAME.png): the scene's "
                        "inputs once, or a lesson's own view after every save")
    s.add_argument("--set", action="append", metavar="TABLE.KEY=VALUE",
                   help="after every check, also draw every scene with this value changed "
                        "(<scene>.set.png; the verdict is the unchanged scenes'); repeatable; "
                        "checked by the scene schema")
    s.set_defaults(fn=cmd_watch)
    s = add("bench", help="benchmarks (see the README for the figures)")
    s.add_argument("lesson", nargs="?", help="run the lesson's own benchmark (its bench.py)")
    s.add_argument("--check-latency", action="store_true",
                   help="median wall time of a cold `playground check LESSON` process "
                   "(default: every lesson)")
    s.add_argument("--against", metavar="CHECKOUT",
                   help="--check-latency: also time this other checkout (e.g. `git worktree add "
                        "/tmp/base HEAD~1`), run for run alternating, with the ratio")
    s.add_argument("--runs", type=int, default=7)
    s.add_argument("--fresh", action="store_true",
                   help="--check-latency: a copy of the solution with GLSL the shader cache has "
                        "never seen, every run (a check after an edit)")
    s.add_argument("--phases", action="store_true",
                   help="--check-latency: also the medians of each phase of this checkout's "
                        "checks (`check --timings`)")
    s.add_argument("--frames", action="store_true",
                   help="every lesson scene's frame against the floor (rasterising and readback "
                        "alone) and pyrender, side by side (optionally of LESSON only)")
    s.add_argument("--shader-cost", action="store_true",
                   help="every lesson scene's frame split into floor, interpolation, shader "
                        "arithmetic and texture lookups (optionally of LESSON only)")
    s.add_argument("--watch-latency", action="store_true",
                   help="save -> verdict of `playground watch` over 20 saves")
    s.add_argument("--scaling", action="store_true",
                   help="a frame's time against resolution and triangles, ours beside the floor")
    s.add_argument("--size", type=int, default=512, help="--frames: pixels per side")
    s.add_argument("--repeats", type=int, default=40, help="--frames: frames per round")
    s.add_argument("--grade-throughput", action="store_true",
                   help="grade a synthetic class and report submissions per second")
    s.add_argument("--students", type=int, default=200)
    s.add_argument("--jobs", type=int, default=2)
    s.add_argument("--all", action="store_true",
                   help="every lesson's own benchmark in one run, and out/bench/all.json")
    s.add_argument("--quick", action="store_true", help="fewer sizes and repeats (a smoke run)")
    s.add_argument("--figures", action="store_true", help="copy the plots into the lesson")
    s.set_defaults(fn=cmd_bench)
    return p


def main(argv=None) -> int:
    args = sys.argv[1:] if argv is None else list(argv)
    # the subcommand is the first word (the program's own options take no value)
    i = next((i for i, x in enumerate(args) if not x.startswith("-")), len(args))
    only = args[i] if i < len(args) and args[i] in COMMANDS and not \
        {"-h", "--help"} & set(args[:i]) else None
    a = parser(only).parse_args(args)
    try:
        return a.fn(a)
    except BrokenPipeError:
        # `playground … | head`: the reader has gone; say nothing more (Python's own advice:
        # point stdout at /dev/null so the interpreter's last flush cannot fail either)
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 1
    except Exception as exc:  # noqa: BLE001 - sorted by _exit_code, never a traceback
        return _exit_code(exc)


_DEFAULTED: list[str] = []      # the keys of checking.ONE_BLAS_THREAD that run() set itself


def shell_env() -> dict:
    """This process's environment as the user's shell gave it, without :func:`run`'s defaults:
    what a benchmark hands the programs it times, each of which then sets its own."""
    return {k: v for k, v in os.environ.items() if k not in _DEFAULTED}


def run() -> None:
    """The program: :func:`main` (numpy not yet imported: one BLAS thread, see
    :data:`playground.checking.ONE_BLAS_THREAD`), then out without the interpreter's teardown
    (freeing every module, numpy's and the GL driver's state: 25–30 ms of a 0.5 s check) once what
    must happen at exit has: output flushed, every thread joined, the ``atexit`` functions run
    (the sandbox's: no child or temporary folder outlives us). In-process callers (the tests)
    call :func:`main` and keep their interpreter."""
    for key, value in ONE_BLAS_THREAD.items():
        if key not in os.environ:
            os.environ[key] = value
            _DEFAULTED.append(key)
    code = main()
    import atexit
    import threading
    for t in threading.enumerate():
        if t is not threading.current_thread() and not t.daemon:
            t.join()
    atexit._run_exitfuncs()
    try:
        sys.stdout.flush()
        sys.stderr.flush()
    except BrokenPipeError:
        code = code or 1
    os._exit(code)


def _exit_code(exc: Exception) -> int:
    """One paragraph for what went wrong, and the exit code: 1 for the student's code, 2 for
    bad usage or unreadable input, 2 for a bug of ours. The exception classes are imported
    only here, when something went wrong: importing them up front would delay the student's
    child process, which `check` starts first."""
    from .checking.submission import StudentError
    from .engine.gpu import GPUError
    from .engine.images import ImageError
    from .engine.passes import ShaderError
    from .engine.scene import SceneError
    from .grading.export import ExportError
    from .grading.grade import GradeError
    from .grading.ids import terminal
    from .optics.environment import EnvironmentMapError
    from .slides import SlidesError
    if isinstance(exc, (StudentError, ShaderError)):
        print(f"error: {terminal(exc, keep_lines=True)}", file=sys.stderr)
        return 1
    if isinstance(exc, (lessons.LessonError, SceneError, ImageError, EnvironmentMapError,
                        GPUError, UsageError, ExportError, GradeError, SlidesError, OSError)):
        print(f"error: {terminal(exc, keep_lines=True)}", file=sys.stderr)
        return 2
    if os.environ.get("PLAYGROUND_DEBUG"):
        raise exc
    print(f"internal error in playground ({type(exc).__name__}: "
          f"{terminal(exc, keep_lines=True)}). This is a bug in the "
          "playground, not in your submission; rerun with PLAYGROUND_DEBUG=1 for the "
          "traceback and report it.", file=sys.stderr)
    return 2

if __name__ == "__main__":
    sys.exit(main())
