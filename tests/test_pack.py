"""The student pack: everything a student needs to check their work, and no truth — the lessons'
truth.py are stubs that replay recorded answers, the optics that compute tables, lookups and maps
are left behind — with the very verdicts the instructor's copy gives."""
import json
import os
import shutil
import subprocess
import sys

import numpy as np
import pytest

from playground.checking import answers, lessons, recording
from playground.optics import brdf, envmap, mapbuild, prefilter

SOLUTION = lessons.get("phong-table").solution_dir
ENV = {"PATH": "/usr/bin:/bin"}


def pg(*args, cwd=None, env=None):
    r = subprocess.run([sys.executable, "-m", "playground", *map(str, args)], capture_output=True,
                       text=True, cwd=cwd, timeout=300, env=env)
    assert "Traceback" not in r.stdout + r.stderr, r.stdout + r.stderr
    return r


@pytest.fixture(scope="module")
def pack(tmp_path_factory):
    dest = tmp_path_factory.mktemp("pack") / "pack"
    r = pg("export-student", dest)
    assert r.returncode == 0 and "bash tools/setup.sh" in r.stdout, r.stdout + r.stderr
    return dest


def in_pack(pack):
    return {**ENV, "PYTHONPATH": str(pack)}


def test_export_student_pack_has_no_solutions(pack, tmp_path):
    assert (pack / "lessons" / "phong-table" / "starter" / "phong.py").is_file()
    assert (pack / "lessons" / "phong-table" / "reference" / "torus_phong_n5.exr").is_file()
    assert (pack / "playground" / "checking" / "checker.py").is_file() and (pack / "glsl_fixed").is_dir()
    assert not list(pack.rglob("solution")) and not (pack / "tests").exists()
    # the pack checks a submission on its own
    r = subprocess.run([sys.executable, "-m", "playground", "check", "phong-table",
                        SOLUTION, "--no-images"], capture_output=True, text=True, cwd=pack,
                       env=in_pack(pack))
    assert r.returncode == 0, r.stdout + r.stderr
    # and says that the grader checks one scene more
    held = lessons.get("phong-table").held_back
    assert f"the grader also checks {held[0]}, a scene held back from this pack" in r.stdout
    r = subprocess.run([sys.executable, "-m", "playground", "list"], capture_output=True,
                       text=True, cwd=pack, env=in_pack(pack))
    shown = len(lessons.get("phong-table").for_students().scenes)
    assert f"({shown} scenes, and 1 more the grader checks; edit: phong.py" in r.stdout, r.stdout
    # and a second export into the same folder is refused without touching it
    r = pg("export-student", pack)
    assert r.returncode == 2 and "not empty" in r.stderr


def test_the_pack_holds_no_truth(pack):
    """Absence, not permission: no module that computes a lesson's tables, lookups or maps, no
    lesson truth but a stub of literals and replays, no benchmark or figure code."""
    optics = sorted(p.name for p in (pack / "playground" / "optics").glob("*.py"))
    assert optics == ["__init__.py", "environment.py"], optics
    for lesson in lessons.all_lessons():
        mine = pack / "lessons" / lesson.path.name
        assert not (mine / "bench.py").exists() and not (mine / "figures.py").exists()
        stub = (mine / "truth.py").read_text()
        code = [ln for ln in stub.splitlines() if ln and not ln.startswith(('"""', " ")) and
                "=" not in ln.split("(")[0] and not ln.endswith('"""')]
        assert code == ["from playground.checking.answers import replay"], code
        assert "def " not in stub and "lambda" not in stub and "np." not in stub
        assert (mine / "reference" / answers.FILE).is_file()
    # no function of the truth is defined anywhere in the pack
    names = {n for mod in (brdf, envmap, mapbuild, prefilter) for n, f in vars(mod).items()
             if callable(f) and getattr(f, "__module__", "") == mod.__name__ and n[0] != "_"}
    names |= {n for l in lessons.all_lessons() for n, f in vars(l.module("truth")).items()
              if callable(f) and getattr(f, "__module__", "") == l.module("truth").__name__}
    names -= {"directions", "latlong_coords", "latlong_dir", "_st",     # the environments'
              "build"}                                  # passes.build: a lesson's passes
    for py in pack.rglob("*.py"):
        text = py.read_text(encoding="utf-8")
        defined = {n for n in names if f"def {n}(" in text}
        assert not defined, (py, defined)
    r = subprocess.run([sys.executable, "-c", "import playground\ntry:\n    playground.brdf\n"
                        "except AttributeError as e:\n    print(e)"], capture_output=True,
                       text=True, cwd=pack, env=in_pack(pack))
    assert "a student pack holds no truth" in r.stdout, r.stdout + r.stderr


def _verdicts(root, subs, env, students=True):
    """Each submission's verdict, checked by the copy of the playground at ``root``: one process.
    ``students``: the lessons as the pack has them, their held-back scenes left out (in the
    pack itself they are not there anyway); else as the grader has them."""
    code = ("import json, sys\nfrom playground.checking import checker, lessons\n"
            "for lid, sub in json.loads(sys.argv[1]):\n"
            "    lesson = lessons.get(lid)\n"
            f"    lesson = lesson.for_students() if {students} else lesson\n"
            "    v = checker.check(lesson, sub, None, with_flip=False, pictures='none')\n"
            "    print(json.dumps([[c.name, c.status, c.messages] for c in v.checks]))\n")
    r = subprocess.run([sys.executable, "-c", code, json.dumps(subs)], capture_output=True,
                       text=True, cwd=root, env=env, timeout=600)
    assert r.returncode == 0, r.stderr[-3000:]
    return [json.loads(line) for line in r.stdout.splitlines()]


def test_the_pack_gives_the_instructors_verdicts(pack):
    """The same checks, statuses and messages (hints and numbers) from replayed answers as from
    the computed truth: the solution, the starter and wrong submissions of every lesson."""
    subs = []
    for lesson in lessons.all_lessons():
        corpus = recording.corpus(lesson)
        subs += [(lesson.id, str(p)) for p in corpus[:2] + corpus[2::5]]
    live = _verdicts(lessons.REPO, subs, {**os.environ})
    packed = _verdicts(pack, subs, {**os.environ, "PYTHONPATH": str(pack)})
    assert len(live) == len(subs)
    for (lid, sub), a, b in zip(subs, live, packed):
        assert a == b, (lid, sub, [(x, y) for x, y in zip(a, b) if x != y])
    assert any(c[1] == "fail" for v in live for c in v)


def test_the_pack_has_a_readme_for_students_and_says_what_needs_the_instructor(pack, tmp_path):
    readme = (pack / "README.md").read_text()
    assert readme.startswith("# ") and "the student pack" in readme.splitlines()[0]
    assert "bash tools/setup.sh" in readme and "check-all" not in readme.split("##")[0]
    order = [line.split("`")[1] for line in readme.splitlines() if line.startswith("| ") and "`" in line]
    assert order == [l.id for l in lessons.all_lessons()]
    for cmd in (["check-all"], ["figures"], ["refs"], ["bench", "torrance-sparrow"],
                ["bench", "--check-latency"], ["bench", "--grade-throughput"],
                ["mutants", "phong-table"], ["tolerances"], ["export-student", tmp_path / "p2"],
                ["render", str(pack / "lessons" / "phong-table" / "scenes" / "torus_phong_n5.toml"),
                 "-o", str(tmp_path / "x.png")]):
        r = pg(*cmd, cwd=pack, env=in_pack(pack))
        assert r.returncode == 2, (cmd, r.stdout, r.stderr)
        assert r.stderr.count("\n") == 1 and "needs the instructor's copy" in r.stderr, r.stderr


# ---- the store itself ----------------------------------------------------------------------------
@pytest.fixture
def toy(tmp_path, monkeypatch):
    """A lesson package of its own whose truth functions are recorded."""
    import types
    pkg = types.ModuleType("playground_lesson_toy")
    pkg.__path__ = [str(tmp_path)]
    monkeypatch.setitem(sys.modules, "playground_lesson_toy", pkg)
    answers.Store._loaded.clear()
    calls = []

    def table(m, size):
        calls.append(("table", m, size))
        c = np.linspace(0, 1, size)
        return np.outer(np.exp(-c / m), c ** 2)                # separable, like T1 = F·D

    def models(m):
        return {"doubled": lambda: 2 * table(m, 5), "sized": lambda size: table(m, size) + 1,
                "note": ("text", 3, None)}
    mods = {}
    for fn, missing in ((table, None), (models, dict)):
        fn.__module__ = "playground_lesson_toy.truth"
        mods[fn.__name__] = answers.recorded(fn, missing=missing)
    yield tmp_path, mods, calls
    answers.Store._loaded.clear()


def test_recorded_answers_replay_exactly(toy):
    folder, mods, calls = toy
    with answers.recording() as rec:
        t = mods["table"](0.3, 64)
        m = mods["models"](0.3)
        sized = m["sized"](7)
    path = rec.save(folder / "reference" / answers.FILE, {"lesson": "toy"})
    assert "outer" in json.dumps(rec.calls)                      # stored as two vectors
    n = len(calls)
    table = answers.replay("playground_lesson_toy.truth", "table")
    models = answers.replay("playground_lesson_toy.truth", "models", missing=dict)
    assert np.array_equal(table(0.3, 64), t) or np.allclose(table(0.3, 64), t, rtol=1e-15)
    # float64 noise in an argument (another CPU's SIMD) finds the same answer
    assert table(0.3 * (1 + 1e-15), 64).shape == (64, 64)
    got = models(0.3)
    assert np.allclose(got["doubled"](), 2 * mods["table"].__wrapped__(0.3, 5))
    assert np.allclose(got["sized"](7), sized) and got["note"] == ("text", 3, None)
    assert len(calls) == n + 1                                  # only the check above computed
    # what was never recorded: a clear miss, or the lesson's default for a mistake model
    with pytest.raises(answers.AnswerMissing, match="no recorded answer for table"):
        table(0.3, 65)
    assert models(0.9) == {}
    with pytest.raises(answers.AnswerMissing):
        got["sized"](8)
    assert answers.model(got["sized"], 8) is None
    assert path.stat().st_size < 5000


def test_a_stub_needs_every_truth_function_recorded(tmp_path, monkeypatch):
    lesson = lessons.get("phong-table")
    mod = lesson.module("truth")
    monkeypatch.setattr(mod, "unrecorded", lambda x: x, raising=False)
    mod.unrecorded.__module__ = mod.__name__
    with pytest.raises(ValueError, match="unrecorded.. is not marked"):
        answers.stub_source(lesson)


def test_a_finer_table_than_recorded_is_not_failed_in_the_pack(pack, tmp_path):
    """A correct table larger than asked for is judged as it is by the grader; the pack, which
    holds answers for the sizes the lesson asks for only, says it cannot check that one (WARN,
    not FAIL) and checks everything else."""
    sub = tmp_path / "fine"
    sub.mkdir()
    (sub / "phong.frag").write_text((SOLUTION / "phong.frag").read_text())
    (sub / "phong.py").write_text((SOLUTION / "phong.py").read_text().replace(
        "def phong_table(exponent, size):", "def phong_table(exponent, size):\n    size = 3001"))
    live, packed = (_verdicts(root, [("phong-table", str(sub))], env)[0]
                    for root, env in ((lessons.REPO, {**os.environ}),
                                      (pack, {**os.environ, "PYTHONPATH": str(pack)})))
    table = {c[0]: c for c in live}["table"], {c[0]: c for c in packed}["table"]
    assert table[0][1] == "pass", table[0]
    assert table[1][1] == "warn" and "not checked here" in table[1][2][0], table[1]
    assert [c[1] for c in live if c[0] != "table"] == [c[1] for c in packed if c[0] != "table"]


# ---- held-back scenes ------------------------------------------------------------------------------
def test_the_pack_leaves_the_held_back_scenes_out(pack):
    """No scene file, no reference, no metadata entry: in the pack the lesson has only the
    scenes it shows (and the pack's own check of the solution passes without them)."""
    code = ("import json\nfrom playground.checking import lessons\n"
            "print(json.dumps({l.id: [l.scenes, l.held_back] for l in lessons.all_lessons()}))")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=pack,
                       env=in_pack(pack))
    seen = json.loads(r.stdout)
    for lesson in lessons.all_lessons():
        mine = pack / "lessons" / lesson.path.name
        assert seen[lesson.id] == [lesson.for_students().scenes, []]
        meta = json.loads((mine / "reference" / "meta.json").read_text())
        for name in lesson.held_back:
            assert not (mine / "scenes" / f"{name}.toml").exists()
            assert not (mine / "reference" / f"{name}.exr").exists()
            assert name not in meta["scenes"] and name in lesson.scenes


def test_the_pack_holds_no_answer_for_what_only_a_held_back_scene_asks(pack):
    """The truth a check of the solution asks for its held-back scenes and for nothing else
    (recorded with the scenes and without them): not one of those answers is in the pack."""
    from playground.checking import checker
    only_there = {}
    for lesson in lessons.all_lessons():
        keys = []
        for shown in (lesson.for_students(), lesson):
            with answers.recording() as rec:
                checker.check(shown, lesson.solution_dir, None, with_flip=False, pictures="none")
            keys.append(set(rec.calls))
        only_there[lesson.id] = keys[1] - keys[0]
        store = answers.Store.at(pack / "lessons" / lesson.path.name / "reference" / answers.FILE)
        assert not only_there[lesson.id] & set(store.calls), lesson.id
    # the held-back scenes ask the truth what nothing else asks (envmaps and the GLSL-only
    # lessons record no truth for a scene's own inputs: their images alone decide there)
    assert {lid for lid, k in only_there.items() if k} >= {"phong-table", "torrance-sparrow",
                                                           "fresnel"}, only_there


def test_a_copy_of_the_recorded_answers_passes_the_pack_and_fails_the_grader(pack, tmp_path):
    """The attack the held-back scenes close: phong_table() replaced by a lookup of the tables
    the pack can answer for (every visible scene's and probe's, as exact as the truth), zeros
    for anything else. The pack passes it; the grader fails its table and the held-back image."""
    lesson = lessons.get("phong-table")
    calls, truth = lesson.module("calls"), lesson.module("truth")
    visible = [lesson.scene(n) for n in lesson.for_students().scenes]
    known = {(float(e), int(s)): truth.table_truth(e, s).tolist()
             for _, e, s in calls.table_requests(visible)}
    sub = tmp_path / "copier"
    sub.mkdir()
    (sub / "phong.frag").write_text((SOLUTION / "phong.frag").read_text())
    (sub / "phong.py").write_text((SOLUTION / "phong.py").read_text() + f"""

KNOWN = {known!r}


def phong_table(exponent, size):
    import numpy as np
    return np.array(KNOWN.get((float(exponent), int(size)), [0.0] * int(size)))
""")
    packed = _verdicts(pack, [(lesson.id, str(sub))], in_pack(pack) | {**os.environ,
                                                                      "PYTHONPATH": str(pack)})[0]
    assert all(c[1] == "pass" for c in packed), packed
    graded = _verdicts(lessons.REPO, [(lesson.id, str(sub))], {**os.environ}, students=False)[0]
    failed = {c[0] for c in graded if c[1] == "fail"}
    assert failed == {"table"} | {f"image: {n}" for n in lesson.held_back}, graded
