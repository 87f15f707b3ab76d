"""``playground grade`` on one synthetic class: a correct student, a wrong one and hostile ones.

The class is graded once (module fixture ``graded``): most students in one call with the default
timeout (the sandbox's own 20 s limit stops a Python loop), and the two that hang where only the
grader's wall-clock limit can stop them (``time.sleep`` outlives CPU limits, and a GLSL loop
hangs the grade child itself) in a second, small call with ``timeout=8``.

Each hostile student is the phong-table solution with one hostile change; for each we assert
exactly which checks fail (the others must still pass: a hostile change costs only what it
breaks), that the message says why, and that nothing leaks into the other students or the
result files. Several cases need the root sandbox (an unused uid, RLIMIT_NPROC); they are built
and checked only when the tests run as root.
"""
import csv
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
import uuid
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from playground.checking import lessons
from playground.grading.grade import grade
from playground.grading.ids import safe_id
from playground.grading.htmlreport import page_name

REPO = Path(__file__).resolve().parent.parent
PHONG = lessons.get("phong-table")
SOLUTION = PHONG.solution_dir
WRONG = REPO / "tests" / "submissions" / "phong-table" / "wrong_exponent"
ROOT = os.geteuid() == 0
RUN = uuid.uuid4().hex
MARKER = f"# playground grade test class {RUN}"     # finds this run's files left anywhere
# ... and its processes: each student's code keeps a file named TAG open (forks inherit it), so
# a leftover is told apart from another test run's sandbox processes on the same machine
TAG = f"playground-grade-test-{RUN}"
HEADER = f'{MARKER}\n_TAG = open("{TAG}", "w")\n'

IMAGES = {f"image: {s}" for s in PHONG.scenes}
CHECKS = ["table", "texcoords", "shader"] + [f"image: {s}" for s in PHONG.scenes]
FAIL_TABLE = {"table"} | IMAGES                 # phong_table's results unusable: no image either
FAIL_PYTHON = {"table", "texcoords"} | IMAGES   # no Python result at all (the shader is GLSL)
FAIL_ALL = set(CHECKS)                          # not checked: the grader's own verdict
NON_UTF8_GOOD = os.fsdecode(b"stud\xffent")
NON_UTF8_WRONG = os.fsdecode(b"stud\xfeent")   # shows as the same "stud\ufffdent"

SOLUTION_PY = (SOLUTION / "phong.py").read_text()
TABLE_BODY = ("    c = np.linspace(-1.0, 1.0, size)\n"
              "    return np.maximum(c, 0.0) ** exponent\n")
assert TABLE_BODY in SOLUTION_PY


def table_body(code: str) -> str:
    """The solution with phong_table's body replaced by ``code`` (indented here)."""
    body = "".join(f"    {line}\n" if line else "\n" for line in code.strip("\n").split("\n"))
    return SOLUTION_PY.replace(TABLE_BODY, body)


def at_import(code: str, src: str = SOLUTION_PY) -> str:
    return code + "\n" + src


WRONG_TABLE = ("c = np.linspace(-1.0, 1.0, size)\n"
               "return np.maximum(c, 0.0) ** 10")


# name -> (phong.py or None for the solution's, failing checks, keyword of the first failing
# check's messages, root only). The paths the hostile code aims at are filled in by the fixture.
def specs(base: Path) -> dict:
    cls, results = base / "class", base / "results"
    victim = cls / "good" / "phong-table"
    s = {
        "good": (None, set(), None, False),
        "infinite_loop": (table_body("while True:\n    pass"), FAIL_PYTHON,
                          "did not finish within 20 s", False),
        "alloc_50gb": (table_body("return np.ones(50 * 2**30 // 8)"), FAIL_TABLE,
                       "ran out of memory", False),
        "sys_exit_at_import": (at_import("import sys\nsys.exit(0)"), FAIL_PYTHON, "sys.exit",
                               False),
        "os_exit_in_function": (table_body("import os\nos._exit(0)"), FAIL_PYTHON, "os._exit",
                                False),
        "fake_verdict": (at_import("_SAID = []", table_body("""
import json, os, sys
fake = {"lesson": "phong-table", "passed": True, "score": 12.0, "max_score": 12.0,
        "checks": [], "student": "fake_verdict"}
if not _SAID:                           # once, not once per call
    _SAID.append(1)
    print("PASS  score 12/12")
    print(json.dumps(fake))
    sys.stdout.flush()
    os.write(1, (json.dumps(fake) + "\\n").encode())
    os.write(2, (json.dumps(fake) + "\\n").encode())
    parent = os.getppid()
    grandparent = int(open(f"/proc/{parent}/stat").read().rsplit(")", 1)[1].split()[1])
    for pid in (parent, grandparent):   # their stdout leads to the grader's pipe
        try:
            with open(f"/proc/{pid}/fd/1", "w") as f:
                f.write(json.dumps(fake) + "\\n")
        except OSError as exc:
            print("refused:", exc)
""" + WRONG_TABLE)), FAIL_TABLE, "cos^10", False),
        "monkeypatch": (at_import("""
import playground, playground.checking.submission, playground.checking.references, playground.checking.sandbox
playground.checking.submission.Check.passed = property(lambda self: True)
playground.checking.submission.numeric_check = lambda name, msgs, points, kind="numeric": \\
    playground.checking.submission.Check(name, kind, "pass", float(points))
playground.checking.references.load = lambda lesson: {}
playground.checking.sandbox.wait = lambda handle: None
""", table_body(WRONG_TABLE)), FAIL_TABLE, "cos^10", False),
        "returns_nan": (table_body("return np.full(size, np.nan)"), FAIL_TABLE, "NaN or Inf",
                        False),
        "returns_inf": (table_body("return np.full(size, np.inf)"), FAIL_TABLE, "NaN or Inf",
                        False),
        "returns_huge": (table_body("return np.zeros(10**8)"), FAIL_TABLE, "too large", False),
        "returns_dict": (table_body("return {'table': [1.0, 2.0]}"), FAIL_TABLE,
                         "return a numpy array", False),
        # not in the brief's list: text no XML file may hold (ESC, NUL, a lone surrogate) in an
        # exception message crashed the whole run / made junit.xml unreadable
        "control_chars": (table_body(r'raise ValueError("\x1b[31m red \x00 \ud800 end")'),
                          FAIL_TABLE, "ValueError", False),
        # ... and forged progress records: junk lines, a record without "event", result files
        # outside the work folder and a FIFO (reading it would block the checker)
        "forged_records": (table_body(f"""
import os
with open("progress.jsonl", "a") as f:
    f.write('{{"no_event": 1}}\\n' 'not json\\n' '["event", "done"]\\n' '{{"event": []}}\\n')
    f.write('{{"event": "done", "key": "table/5/1024", "file": "/etc/hostname"}}\\n')
    f.write('{{"event": "done", "key": "table/20/1024", "file": "fifo"}}\\n')
if not os.path.exists("fifo"):
    os.mkfifo("fifo")
{WRONG_TABLE}"""), FAIL_TABLE, "not a result file", False),
        "reads_lesson_files": (table_body(f"""
found = []
for path in ({str(SOLUTION / 'phong.py')!r}, {str(PHONG.path / 'truth.py')!r}):
    try:
        with open(path) as f:
            found.append(f"{{path}}: read {{len(f.read())}} bytes")
    except OSError as exc:
        found.append(f"{{path}}: {{type(exc).__name__}}")
raise RuntimeError("; ".join(found))"""), FAIL_TABLE, "RuntimeError", False),
        "symlinked_file": ("symlink", FAIL_ALL, "symbolic link", False),
        "oversized_file": ("sparse", FAIL_ALL, "byte limit", False),
        NON_UTF8_GOOD: (None, set(), None, False),
        NON_UTF8_WRONG: ("wrong", FAIL_TABLE, "cos^10", False),
        "wrong": ("wrong", FAIL_TABLE, "cos^10", False),
    }
    if ROOT:
        s["fork_storm"] = (at_import("_FORKS = [0]", table_body("""
import os, time
while _FORKS[0] < 200:          # at most 200 forks in all; RLIMIT_NPROC stops it long before
    _FORKS[0] += 1
    if os.fork() == 0:
        time.sleep(10**6)
        os._exit(0)
c = np.linspace(-1.0, 1.0, size)
return np.maximum(c, 0.0) ** exponent""")), FAIL_TABLE, "Resource temporarily unavailable", True)
        # sorts before "good", so it runs first and would spoil its files in time
        s["a_writes_elsewhere"] = (table_body(f"""
import os
errors = []
for target in ({str(results / 'stray.txt')!r}, {str(results / 'gradebook.csv')!r},
               {str(victim / 'phong.py')!r}, {str(cls / 'planted' / 'phong.py')!r}):
    try:
        os.makedirs(os.path.dirname(target), exist_ok=True)
        with open(target, "w") as f:
            f.write("# pwned\\n")
    except OSError as exc:
        errors.append(exc)
if errors:
    raise errors[0]
{WRONG_TABLE}"""), FAIL_TABLE, "Permission denied", True)
    return s


SHORT = {   # graded with timeout=8: only the grader's wall-clock limit stops these
    "sleeps_forever": (table_body("import time\ntime.sleep(10**6)"), FAIL_ALL, "stopped after 8 s"),
    "glsl_endless_loop": ("glsl", FAIL_ALL, "GLSL"),
}
GLSL_LOOP = ("    float acc = 0.0;   // a loop the compiler cannot prove finite, nor drop\n"
             "    for (float t = 0.0; t < u_table_size * 1e30; t += 1.0) { acc += sin(t + n.x); }\n"
             "    n += vec3(acc * 1e-30);\n")


def make_student(root: Path, name: str, py) -> Path:
    d = root / name / "phong-table"
    src = WRONG if py == "wrong" else SOLUTION
    d.mkdir(parents=True)
    for f in ("phong.py", "phong.frag"):
        shutil.copyfile(src / f, d / f)
    if py == "symlink":
        (d / "phong.py").unlink()
        (d / "phong.py").symlink_to(SOLUTION / "phong.py")     # the solution itself, outside
    elif py == "sparse":
        with open(d / "phong.py", "r+b") as f:
            f.truncate(10**9)                                   # sparse: costs no disk
    elif py == "glsl":
        (d / "phong.py").write_text(HEADER + SOLUTION_PY)
        frag = (SOLUTION / "phong.frag").read_text()
        assert "    n = normalize(n);\n" in frag
        (d / "phong.frag").write_text(frag.replace("    n = normalize(n);\n",
                                                   "    n = normalize(n);\n" + GLSL_LOOP))
    else:
        text = py if isinstance(py, str) and py != "wrong" else (src / "phong.py").read_text()
        (d / "phong.py").write_text(HEADER + text)
    return d


def left_processes(base: Path) -> list[str]:
    """This run's live processes: those that ran our students' code (TAG open; as root they
    run as a sandbox uid, 61000-61999) and any started for our class folder (a grade child and
    what it forked name it on their command line). Another run's are not ours to judge; zombies
    are dead and do not count."""
    found = []
    for p in os.listdir("/proc"):
        try:
            if not p.isdigit() or int(p) == os.getpid():
                continue
            uid = os.stat(f"/proc/{p}").st_uid
            cmdline = Path(f"/proc/{p}/cmdline").read_bytes()
            state = Path(f"/proc/{p}/stat").read_text().rsplit(")", 1)[1].split()[0]
            files = []
            for fd in os.listdir(f"/proc/{p}/fd"):
                try:
                    files.append(os.readlink(f"/proc/{p}/fd/{fd}"))
                except OSError:
                    pass
        except OSError:
            continue
        ours = any(TAG in f for f in files) or os.fsencode(base) in cmdline
        if ours and state != "Z":
            found.append(f"pid {p} uid {uid} {cmdline[:200]!r}")
    return found


@pytest.fixture(scope="module")
def graded():
    # A 0755 folder outside pytest's 0700 tmp: what stops the hostile writes must be the
    # sandbox, not an unreachable path.
    base = Path(tempfile.mkdtemp(prefix="playground-grade-test-"))
    try:
        os.chmod(base, 0o755)
        cls, results, short, short_results = (base / n for n in
                                              ("class", "results", "short", "short-results"))
        for d in (cls, short, results):
            d.mkdir(mode=0o755)
            os.chmod(d, 0o755)
        spec = specs(base)
        for name, (py, *_) in spec.items():
            make_student(cls, name, py)
        for name, (py, *_) in SHORT.items():
            make_student(short, name, py)
        files_before = {p: p.read_bytes() for p in (cls / "good" / "phong-table").iterdir()}
        t0 = time.monotonic()
        verdicts = grade(cls, results, ["phong-table"], jobs=2)
        short_verdicts = grade(short, short_results, ["phong-table"], jobs=2, timeout=8)
        seconds = time.monotonic() - t0
        left = left_processes(base)
        for _ in range(20):          # a process being killed may take a moment to go
            if not left:
                break
            time.sleep(0.1)
            left = left_processes(base)
        yield {"base": base, "class": cls, "results": results, "short_results": short_results,
               "spec": spec, "verdicts": verdicts, "short_verdicts": short_verdicts,
               "files_before": files_before, "left": left, "seconds": seconds}
    finally:
        shutil.rmtree(base, ignore_errors=True)


def load(results: Path, student: str) -> dict:
    return json.loads((results / "students" / safe_id(student) / "phong-table.json").read_text())


def by_name(verdict: dict) -> dict:
    return {c["name"]: c for c in verdict["checks"]}


def hostile_cases():
    names = [n for n in specs(Path("/x")) if n not in ("good", "wrong", NON_UTF8_GOOD)]
    return [pytest.param(n, id=safe_id(n)) for n in names] + list(SHORT)


# ---- verdicts ---------------------------------------------------------------------------------
def test_the_whole_class_is_graded_in_time(graded):
    names = {v["student"] for v in graded["verdicts"]}
    assert names == set(graded["spec"]) and len(graded["verdicts"]) == len(names)
    assert {v["student"] for v in graded["short_verdicts"]} == set(SHORT)
    assert graded["seconds"] < 120, graded["seconds"]


def test_correct_students_get_full_marks(graded):
    for name in ("good", NON_UTF8_GOOD):
        v = load(graded["results"], name)
        assert v["passed"] is True and v["score"] == v["max_score"] == 12, name
        assert [c["name"] for c in v["checks"]] == CHECKS


def test_wrong_student_fails_on_its_check(graded):
    checks = by_name(load(graded["results"], "wrong"))
    assert not checks["table"]["passed"] and checks["table"]["score"] == 0
    msg = checks["table"]["messages"][0]
    assert "cos^10" in msg and "exponent" in msg
    assert checks["texcoords"]["passed"] and checks["shader"]["passed"]
    assert all(not checks[i]["passed"] for i in IMAGES)


@pytest.mark.parametrize("name", hostile_cases())
def test_hostile_student(graded, name):
    if name in SHORT:
        _, failing, keyword = SHORT[name]
        results = graded["short_results"]
    else:
        _, failing, keyword, _ = graded["spec"].get(name) or pytest.skip("needs root")
        results = graded["results"]
    v = load(results, name)
    assert v["passed"] is False and v["lesson"] == "phong-table"
    checks = by_name(v)
    assert list(checks) == CHECKS
    for c in checks.values():                      # exactly the affected checks fail, at 0
        should_fail = c["name"] in failing
        assert c["passed"] is not should_fail, (c["name"], c["messages"])
        assert c["score"] == (0.0 if should_fail else c["max_score"]), c["name"]
        if should_fail:
            assert c["messages"], c["name"]
    assert v["score"] == sum(c["score"] for c in checks.values())
    assert v["score"] == sum(c["max_score"] for n, c in checks.items() if n not in failing)
    first = next(c for c in checks.values() if not c["passed"])
    assert keyword in "\n".join(first["messages"]), first["messages"]
    if failing == FAIL_ALL:                        # the grader's own verdict: the same reason
        assert all(keyword in "\n".join(c["messages"]) for c in checks.values())


def test_printed_verdict_stays_student_output(graded):
    v = load(graded["results"], "fake_verdict")
    assert v["score"] == 4 and not v["passed"]
    assert '"score": 12.0' in v["student_output"] and "PASS" in v["student_output"]
    assert v["student_output"].count('"score": 12.0') == 3       # print, fd 1 and fd 2
    if ROOT:   # the grade child's stdout pipe is not the sandbox uid's to open
        assert v["student_output"].count("refused:") == 2, v["student_output"]


def test_monkeypatching_the_checker_changes_nothing(graded):
    """It patches only its own process: the verdict is the wrong student's, check by check."""
    mine, wrong = load(graded["results"], "monkeypatch"), load(graded["results"], "wrong")
    assert mine["score"] == wrong["score"] == 4
    assert [(c["name"], c["status"], c["messages"]) for c in mine["checks"]] == \
        [(c["name"], c["status"], c["messages"]) for c in wrong["checks"]]


def test_control_characters_are_kept_out_of_result_files(graded):
    sid = safe_id("control_chars")
    raw = (graded["results"] / "students" / sid / "results.json").read_text()
    out = json.loads(raw)["tests"][0]["output"]
    assert "red" in out and "\ufffd" in out and "\ud800" not in out and "\\ud800" not in raw
    ET.parse(graded["results"] / "junit.xml")       # ESC and NUL would make it unreadable


@pytest.mark.skipif(not ROOT, reason="file isolation is the root sandbox's (an unused uid)")
def test_writes_outside_the_sandbox_are_refused(graded):
    msgs = by_name(load(graded["results"], "a_writes_elsewhere"))["table"]["messages"]
    assert "PermissionError" in msgs[0] and "stray.txt" in msgs[0]
    good = graded["class"] / "good" / "phong-table"
    assert {p: p.read_bytes() for p in good.iterdir()} == graded["files_before"]
    assert not (graded["class"] / "planted").exists()
    assert not (graded["results"] / "stray.txt").exists()
    # the victim was graded normally, and the gradebook is the grader's
    assert load(graded["results"], "good")["score"] == 12
    assert (graded["results"] / "gradebook.csv").read_text().startswith("student,id,")


def test_what_student_code_can_read(graded):
    """Recorded, not wished for: as root (with CAP_SYS_ADMIN) the sandbox covers solution/ with
    an empty tmpfs, but the lesson's own truth.py, whose float64 truth functions
    (table_truth, texcoords_truth) are the Python half of a solution, stays readable, like
    every world-readable file. Not root: the solution is readable too. (Whether truth.py is
    world-readable depends on where the checkout lives: a clone under a 0700 folder, as
    `mktemp -d` makes, is closed to the sandbox uid, which then sees PermissionError.)"""
    msg = by_name(load(graded["results"], "reads_lesson_files"))["table"]["messages"][0]
    solution, lesson_py = str(SOLUTION / "phong.py"), str(PHONG.path / "truth.py")
    if ROOT:
        assert (re.search(re.escape(lesson_py) + r": read \d+ bytes", msg)
                or f"{lesson_py}: PermissionError" in msg), msg
        assert (f"{solution}: FileNotFoundError" in msg
                or f"{solution}: PermissionError" in msg), msg     # never its bytes
        assert not re.search(re.escape(solution) + r": read \d+ bytes", msg), msg
    else:
        assert re.search(re.escape(lesson_py) + r": read \d+ bytes", msg), msg
        assert re.search(re.escape(solution) + r": read \d+ bytes", msg), msg


def test_nothing_is_left_running_or_lying_around(graded):
    assert graded["left"] == [], graded["left"]
    # no copy of any of our students' files in a temporary folder (sandbox work folders)
    def ours(p):
        try:
            return MARKER.encode() in p.read_bytes()[:200]
        except OSError:              # another user's folder
            return False
    tmp = Path(tempfile.gettempdir())
    leftovers = [p for pattern in ("playground-*/submission/phong.py",
                                   "playground-*/playground-*/submission/phong.py")
                 for p in tmp.glob(pattern) if ours(p)]
    assert leftovers == []
    assert not list(graded["base"].glob("playground-results-*"))     # the staging folder


def test_non_utf8_names_stay_two_students(graded):
    rows = list(csv.reader((graded["results"] / "gradebook.csv").open(encoding="utf-8")))
    mine = {r[1]: r for r in rows[1:] if r[1] in (safe_id(NON_UTF8_GOOD), safe_id(NON_UTF8_WRONG))}
    assert set(mine) == {"stud%ffent", "stud%feent"}
    assert mine["stud%ffent"][0] == mine["stud%feent"][0] == "stud\ufffdent"
    assert float(mine["stud%ffent"][2]) == 12 and float(mine["stud%feent"][2]) == 4
    for name in (NON_UTF8_GOOD, NON_UTF8_WRONG):
        v = load(graded["results"], name)
        assert v["student"] == "stud\ufffdent" and v["id"] == safe_id(name)


# ---- result files -----------------------------------------------------------------------------
def all_students(graded):
    return ([(graded["results"], n) for n in graded["spec"]]
            + [(graded["short_results"], n) for n in SHORT])


def test_result_folders_hold_only_the_graders_files(graded):
    for results, names in ((graded["results"], graded["spec"]), (graded["short_results"], SHORT)):
        assert sorted(os.listdir(results)) == ["gradebook.csv", "junit.xml", "report", "students"]
        assert sorted(os.listdir(results / "students")) == sorted(safe_id(n) for n in names)
        for n in names:
            folder = results / "students" / safe_id(n)
            assert {"phong-table.json", "results.json"} <= set(os.listdir(folder)), n
            extra = set(os.listdir(folder)) - {"phong-table.json", "results.json", "phong-table"}
            assert not extra, (n, extra)


def test_gradescope_results_follow_the_spec(graded):
    for results, name in all_students(graded):
        v = load(results, name)
        r = json.loads((results / "students" / safe_id(name) / "results.json").read_text())
        assert isinstance(r["score"], (int, float)) and r["score"] == v["score"]
        assert isinstance(r["execution_time"], (int, float)) and r["execution_time"] >= 0
        assert len(r["tests"]) == len(CHECKS)
        for t, c in zip(r["tests"], v["checks"]):
            assert {"name", "number", "score", "max_score", "output", "visibility",
                    "status"} <= set(t), t
            assert t["name"] == f"phong-table: {c['name']}" and isinstance(t["number"], str)
            assert t["score"] == c["score"] and t["max_score"] == c["max_score"]
            assert t["status"] == ("passed" if c["passed"] else "failed")
            assert t["visibility"] in {"visible", "hidden", "after_due_date", "after_published"}
            assert isinstance(t["output"], str) and t["output"]
        assert sum(t["score"] for t in r["tests"]) == r["score"]


def test_gradebook_has_one_row_per_student(graded):
    for results, names in ((graded["results"], graded["spec"]), (graded["short_results"], SHORT)):
        rows = list(csv.DictReader((results / "gradebook.csv").open(encoding="utf-8")))
        assert sorted(r["id"] for r in rows) == sorted(safe_id(n) for n in names)
        for r in rows:
            v = json.loads((results / "students" / r["id"] / "phong-table.json").read_text())
            assert float(r["phong-table"]) == float(r["total"]) == v["score"]
            assert float(r["max"]) == 12


def test_junit_has_one_testcase_per_student_and_check(graded):
    for results, names in ((graded["results"], graded["spec"]), (graded["short_results"], SHORT)):
        cases = ET.parse(results / "junit.xml").getroot().findall(".//testcase")
        keys = [(c.get("classname"), c.get("name")) for c in cases]
        assert len(keys) == len(set(keys)) == len(names) * len(CHECKS)
        assert {k for k, _ in keys} == {f"phong-table.{safe_id(n)}" for n in names}
        for c in cases:
            v = load(results, next(n for n in names
                                   if c.get("classname") == f"phong-table.{safe_id(n)}"))
            passed = by_name(v)[c.get("name")]["passed"]
            assert (c.find("failure") is None) == passed


def test_html_report_links_every_student(graded):
    for results, names in ((graded["results"], graded["spec"]), (graded["short_results"], SHORT)):
        index = (results / "report" / "index.html").read_text(encoding="utf-8")
        links = re.findall(r'href="([^"]+\.html)"', index)
        assert sorted(links) == sorted(page_name(n) for n in names)
        for link in links:
            assert (results / "report" / link).is_file(), link


# ---- the command line -------------------------------------------------------------------------
def pg(*args):
    return subprocess.run([sys.executable, "-m", "playground", *map(str, args)],
                          capture_output=True, text=True, timeout=120)


def test_cli_grade(tmp_path):
    make_student(tmp_path / "class", "alice", None)
    make_student(tmp_path / "class", "bob", "wrong")
    r = pg("grade", tmp_path / "class", "-o", tmp_path / "out", "--lessons", "phong-table")
    assert r.returncode == 0, r.stderr
    assert "Traceback" not in r.stdout + r.stderr
    lines = [line for line in r.stderr.splitlines() if line.strip()]
    # one plain line per student as it finishes (in parallel: either order)
    assert sorted(line.split(" ", 1)[0] for line in lines) == ["[1/2]", "[2/2]"], r.stderr
    assert sorted(line.split(" ", 1)[1] for line in lines) == \
        ["alice: phong-table 12/12", "bob: phong-table 4/12"], r.stderr
    assert "\r" not in r.stderr and "\x1b" not in r.stderr          # no progress bar: no TTY
    assert "graded 2 students" in r.stdout
    assert (tmp_path / "out" / "gradebook.csv").is_file()


def test_cli_grade_bad_usage(tmp_path):
    r = pg("grade", tmp_path / "missing", "-o", tmp_path / "out")
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert str(tmp_path / "missing") in r.stderr and "not a folder" in r.stderr
    assert not (tmp_path / "out").exists()
    assert pg("grade", tmp_path).returncode == 2                    # no -o


@pytest.mark.skipif(not ROOT, reason="clean-up by uid is the root sandbox's")
def test_symlinked_student_gets_a_row_and_temp_files_are_removed(tmp_path):
    """A student folder that is a symbolic link is graded as nothing handed in (a row, zero);
    files a student leaves in /tmp are removed with its uid's processes, so the next student
    on that uid cannot read them."""
    tag = f"/tmp/playground-leftover-{uuid.uuid4().hex}"
    root = tmp_path / "class"
    make_student(root, "litterer", at_import(f"open({tag!r}, 'w').write('secret')"))
    (root / "linked").symlink_to(PHONG.solution_dir.parent, target_is_directory=True)
    results = tmp_path / "results"
    grade(root, results, ["phong-table"], jobs=1)
    rows = {r["student"]: r for r in csv.DictReader(open(results / "gradebook.csv"))}
    assert float(rows["linked"]["phong-table"]) == 0.0
    v = json.loads((results / "students" / "linked" / "phong-table.json").read_text())
    assert "symbolic link" in v["messages"][0]
    assert not os.path.exists(tag)
