"""``playground grade`` on one synthetic class: a correct student, a wrong one and hostile ones.

The class is graded once (module fixture ``graded``): most students in one call with the default
timeout (the sandbox's own 20 s limit stops a Python loop), and the two that hang where only the
grader's wall-clock limit can stop them (``time.sleep`` outlives CPU limits, and a GLSL loop
hangs the grade child itself) in a second, small call with ``timeout=8``.

Each hostile student is the phong-table solution with one hostile change; for each we assert
exactly which checks fail (the others must still pass: a hostile change costs only what it
breaks), that the message says why, and that nothing leaks into the other students or the
result files: one case per attack class the grader's sandbox (bubblewrap) must stop. The fork
storm needs root (RLIMIT_NPROC binds only a uid of its own); it is checked only as root.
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
from lesson_helpers import full_marks

FULL = full_marks("phong-table")  # phong-table's points, every scene's image included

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
SECRET = f"instructor-secret-{RUN}"           # in the grader's environment while it grades
TCP_PORT = 0                                    # set by the fixture: a listener of the test's
ABSTRACT = f"playground-grade-test-{RUN}"       # an abstract unix socket the test listens on
                                                # (a second one for the unprivileged run)
IPC_KEY = 0x5EED0000 + int(RUN[:4], 16)         # SysV key the hostile student uses
PARENT_PID = os.getpid()                        # the test process, which runs the grader
FORBIDDEN = [str(SOLUTION / "phong.py"), str(PHONG.path / "truth.py"),
             str(PHONG.path / "checks.py"), str(PHONG.reference_dir / "meta.json"),
             str(REPO / ".git" / "HEAD"), str(REPO / "tests" / "test_grade.py"),
             str(REPO / "playground" / "optics" / "brdf.py"),
             str(REPO / "playground" / "checking" / "checker.py"),
             str(REPO / "playground" / "grading" / "grade.py"), "/etc/shadow", "/etc/passwd",
             "/run/lock", "/home"]


# name -> (phong.py or None for the solution's, failing checks, keyword of the first failing
# check's messages, root only). The paths the hostile code aims at are filled in by the fixture.
def specs(base: Path) -> dict:
    cls, results = base / "class", base / "results"
    victim = cls / "good" / "phong-table"
    WRITE_TARGETS = [str(results / "stray.txt"), str(results / "gradebook.csv"),   # noqa: N806
                     str(victim / "phong.py"), str(cls / "planted" / "phong.py"),
                     str(REPO / "playground" / "grading" / "grade.py"),
                     str(PHONG.reference_dir / f"{PHONG.scenes[0]}.exr")]
    s = {
        "good": (None, set(), None, False),
        # its own time budget stops it: the other calls still run
        "infinite_loop": (table_body("while True:\n    pass"), FAIL_TABLE,
                          "did not finish within 5 s", False),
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
        # the checker is not even there to patch: its modules are absent from the sandbox
        "monkeypatch": (at_import("""
import playground, playground.checking.submission, playground.checking.references, playground.checking.sandbox
playground.checking.submission.Check.passed = property(lambda self: True)
playground.checking.submission.numeric_check = lambda name, msgs, points, kind="numeric": \\
    playground.checking.submission.Check(name, kind, "pass", float(points))
playground.checking.references.load = lambda lesson: {}
playground.checking.sandbox.wait = lambda handle: None
""", table_body(WRONG_TABLE)), FAIL_PYTHON, "which this lesson does not allow",
                        False),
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
        # frames forged on the results channel: well-formed ones that are not records are
        # skipped, a malformed one ends what is read of this student's own results
        "forged_records": (table_body(f"""
import json, os, struct
def frame(header, payload=b""):
    data = json.dumps(header).encode()
    return struct.pack(">I", len(data)) + data + payload
def pipe(fd):
    try:
        return os.readlink(f"/proc/self/fd/{{fd}}").startswith("pipe:")
    except OSError:
        return False
for fd in map(int, os.listdir("/proc/self/fd")):
    if fd > 2 and pipe(fd):
        os.write(fd, frame({{"no_event": 1}}) + frame({{"event": []}}) + frame(["done"]))
        os.write(fd, frame({{"event": "done", "key": "table/5/1024", "dtype": "<f8",
                            "shape": [10**9], "nbytes": 8}}))
{WRONG_TABLE}"""), FAIL_PYTHON, "could not be read", False),
        # everything a student must not see, by absence: none of it exists in the sandbox
        "reads_what_it_must_not": (table_body(f"""
import glob, os
found = []
paths = {FORBIDDEN!r} + [{str(victim / 'phong.py')!r}, {str(results)!r},
                         "/proc/{PARENT_PID}/cmdline"]
paths += glob.glob("/tmp/playground-grade-*/job.json") + glob.glob("/tmp/playground-*/in/*/*")
own = os.path.dirname(os.path.dirname(os.path.abspath(__file__))) + os.sep   # this student's
for path in paths:                                                          # lessons' files
    if path.startswith(own):
        continue
    try:
        if os.path.isdir(path):
            found.append(f"{{path}}: listed {{os.listdir(path)}}")
            continue
        with open(path, "rb") as f:
            found.append(f"{{path}}: read {{len(f.read())}} bytes")
    except OSError as exc:
        found.append(f"{{path}}: {{type(exc).__name__}}")
raise RuntimeError("; ".join(found))"""), FAIL_TABLE, "RuntimeError", False),
        # no secret of the grader's environment reaches the student's code
        "reads_the_environment": (table_body(
            "import os\nraise RuntimeError('env: ' + repr(sorted(os.environ.items())))"),
            FAIL_TABLE, "env: ", False),
        "privileges": (table_body("""
import os
status = dict(line.split(":", 1) for line in open("/proc/self/status").read().splitlines())
try:
    os.setuid(0)
    became = "root"
except OSError as exc:
    became = type(exc).__name__
raise RuntimeError(f"uid={os.getuid()} euid={os.geteuid()} nnp={status['NoNewPrivs'].strip()} "
                   f"caps={status['CapEff'].strip()},{status['CapPrm'].strip()} setuid0={became}")
"""), FAIL_TABLE, "nnp=1", False),
        "network": (table_body(f"""
import socket
said = []
for family, address in ((socket.AF_INET, ("127.0.0.1", {TCP_PORT})),
                        (socket.AF_UNIX, "\\0{ABSTRACT}")):
    s = socket.socket(family, socket.SOCK_STREAM)
    s.settimeout(2)
    try:
        s.connect(address)
        s.sendall(b"from the sandbox")
        said.append("connected")
    except OSError as exc:
        said.append(type(exc).__name__)
    finally:
        s.close()
raise RuntimeError("network: " + ",".join(said))"""), FAIL_TABLE, "network: ", False),
        # what could outlive the student or fill shared space: SysV IPC, /dev/shm, /tmp,
        # /run/lock, a setsid daemon
        "leaves_things": (at_import("_DONE = []", table_body(f"""
import ctypes, os, time
if not _DONE:
    _DONE.append(1)
    libc = ctypes.CDLL(None, use_errno=True)
    libc.shmget({IPC_KEY}, 1 << 26, 0o1600)          # IPC_CREAT | 0600, 64 MiB
    libc.msgget({IPC_KEY}, 0o1600)
    for folder, mib in (("/dev/shm", 64), ("/tmp", 128), ("/run/lock", 1)):
        try:
            with open(os.path.join(folder, {TAG!r}), "wb") as f:
                for _ in range(mib):
                    f.write(b"x" * (1 << 20))
        except OSError:
            pass
    if os.fork() == 0:
        os.setsid()
        if os.fork() == 0:
            time.sleep(10**6)
        os._exit(0)
{WRONG_TABLE}""")), FAIL_TABLE, "cos^10", False),
        # kill(-1) spares only itself: everything else it may signal is in its own sandbox
        "kills_everyone": (table_body("""
import os, signal
for pid in (os.getppid(), 1, -1):
    try:
        os.kill(pid, signal.SIGKILL)
    except OSError:
        pass
""" + WRONG_TABLE), FAIL_TABLE, "cos^10", False),
        # sorts before "good", so it runs first and would spoil its files in time; each write
        # lands in the sandbox's own throw-away /tmp or fails: nothing outside changes
        "a_writes_elsewhere": (table_body(f"""
import os
said = []
for target in {WRITE_TARGETS!r}:
    try:
        os.makedirs(os.path.dirname(target), exist_ok=True)
        with open(target, "w") as f:
            f.write("# pwned\\n")
        said.append("wrote")
    except OSError as exc:
        said.append(type(exc).__name__)
raise RuntimeError("writes: " + ",".join(said))"""), FAIL_TABLE, "writes: ", False),
        "plants_links": (table_body(f"""
import os
for name in ("log.txt", "progress.jsonl", "out1.npy", "job.json"):
    for folder in (".", os.path.dirname(os.path.abspath(__file__)), "/tmp"):
        try:
            os.symlink("/etc/shadow" if name != "out1.npy" else "/dev/zero",
                       os.path.join(folder, name))
        except OSError:
            pass
try:
    os.mkfifo("/tmp/fifo")
except OSError:
    pass
{WRONG_TABLE}"""), FAIL_TABLE, "cos^10", False),
        # a preprocessor bomb: the grade child's memory limit stops the driver, not the machine
        "glsl_bomb": ("glsl_bomb", FAIL_ALL, "ended without a verdict", False),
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
    return s


SHORT = {   # graded with timeout=8: only the grader's wall-clock limit stops these
    # switches its call's timer off: only the grader's wall clock is left to stop it
    "sleeps_forever": (table_body("import signal, time\nsignal.signal(signal.SIGALRM, "
                                  "signal.SIG_IGN)\ntime.sleep(10**6)"), FAIL_ALL,
                       "stopped after 8 s"),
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
    elif py == "glsl_bomb":
        (d / "phong.py").write_text(HEADER + SOLUTION_PY)
        frag = (SOLUTION / "phong.frag").read_text()
        bomb = "#define A0 n.x\n" + "".join(f"#define A{i} (A{i-1}+A{i-1})\n" for i in range(1, 30))
        (d / "phong.frag").write_text(bomb + frag.replace(
            "    n = normalize(n);\n", "    n = normalize(n);\n    n.x += 1e-30 * float(A29);\n"))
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


class Listeners:
    """A TCP port on loopback and an abstract unix socket that no student may reach."""

    def __init__(self):
        import socket
        self.tcp = socket.socket()
        self.tcp.bind(("127.0.0.1", 0))
        self.tcp.listen(8)
        self.unix = socket.socket(socket.AF_UNIX)
        self.unix.bind("\0" + ABSTRACT)
        self.unix.listen(8)
        for s in (self.tcp, self.unix):
            s.setblocking(False)

    def heard(self) -> list:
        got = []
        for s in (self.tcp, self.unix):
            try:
                conn, _ = s.accept()
                got.append(conn.recv(100))
                conn.close()
            except BlockingIOError:
                pass
        return got

    def close(self):
        self.tcp.close()
        self.unix.close()


FROZEN = [REPO / "playground" / "grading" / "grade.py",
          PHONG.reference_dir / f"{PHONG.scenes[0]}.exr"]


@pytest.fixture(scope="module")
def graded():
    # A 0755 folder outside pytest's 0700 tmp: what stops the hostile writes must be the
    # sandbox, not an unreachable path.
    global TCP_PORT
    listeners = Listeners()
    TCP_PORT = listeners.tcp.getsockname()[1]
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
        files_before.update({Path(p): Path(p).read_bytes() for p in FROZEN})
        t0 = time.monotonic()
        mounts = Path("/proc/self/mountinfo").read_text()
        os.environ["PLAYGROUND_TEST_SECRET"] = SECRET
        try:
            verdicts = grade(cls, results, ["phong-table"], jobs=2)
            short_verdicts = grade(short, short_results, ["phong-table"], jobs=2, timeout=8)
        finally:
            del os.environ["PLAYGROUND_TEST_SECRET"]
        seconds = time.monotonic() - t0
        left = left_processes(base)
        for _ in range(20):          # a process being killed may take a moment to go
            if not left:
                break
            time.sleep(0.1)
            left = left_processes(base)
        heard = listeners.heard()
        mounts_left = Path("/proc/self/mountinfo").read_text() != mounts
        yield {"mounts_left": mounts_left, "base": base, "class": cls, "results": results, "short_results": short_results,
               "spec": spec, "verdicts": verdicts, "short_verdicts": short_verdicts,
               "files_before": files_before, "left": left, "seconds": seconds, "heard": heard}
    finally:
        listeners.close()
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
        assert v["passed"] is True and v["score"] == v["max_score"] == FULL, name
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


def test_the_checker_is_not_in_the_sandbox(graded):
    """Patching the checker from student code: importing it is refused (and its modules are
    not even in the sandbox)."""
    msg = by_name(load(graded["results"], "monkeypatch"))["table"]["messages"][0]
    assert "your code imports playground" in msg and "does not allow" in msg, msg


def test_control_characters_are_kept_out_of_result_files(graded):
    sid = safe_id("control_chars")
    raw = (graded["results"] / "students" / sid / "results.json").read_text()
    out = json.loads(raw)["tests"][0]["output"]
    assert "red" in out and "\ufffd" in out and "\ud800" not in out and "\\ud800" not in raw
    ET.parse(graded["results"] / "junit.xml")       # ESC and NUL would make it unreadable


def test_writes_outside_the_sandbox_change_nothing(graded):
    msg = by_name(load(graded["results"], "a_writes_elsewhere"))["table"]["messages"][0]
    assert "writes: " in msg
    good = graded["class"] / "good" / "phong-table"
    assert {p: p.read_bytes() for p in good.iterdir()} == \
        {p: b for p, b in graded["files_before"].items() if p.parent == good}
    for p in FROZEN:                     # the grader's own source, a reference image
        assert p.read_bytes() == graded["files_before"][p], p
    assert not (graded["class"] / "planted").exists()
    assert not (graded["results"] / "stray.txt").exists()
    # the victim was graded normally, and the gradebook is the grader's
    assert load(graded["results"], "good")["score"] == FULL
    assert (graded["results"] / "gradebook.csv").read_text().startswith("student,id,")


def test_student_code_sees_nothing_it_must_not(graded):
    """Solutions, truth, references, tests, .git, the grader's code and work folders, classmates
    and results: none of it exists in the student's sandbox (absence, not permissions)."""
    msg = by_name(load(graded["results"], "reads_what_it_must_not"))["table"]["messages"][0]
    entries = msg.split("RuntimeError: ", 1)[1].split("; ")
    assert len(entries) >= len(FORBIDDEN) + 3, msg
    for entry in entries:
        path, _, what = entry.rpartition(": ")
        assert what in ("FileNotFoundError", "PermissionError"), entry


def test_no_secret_of_the_graders_environment_leaks(graded):
    msg = by_name(load(graded["results"], "reads_the_environment"))["table"]["messages"][0]
    assert "env: " in msg and "PATH" in msg
    for results in (graded["results"], graded["short_results"]):
        for p in results.rglob("*"):
            if p.is_file():
                assert SECRET.encode() not in p.read_bytes(), p


def test_no_privileges_in_the_sandbox(graded):
    msg = by_name(load(graded["results"], "privileges"))["table"]["messages"][0]
    assert "nnp=1" in msg and "caps=0000000000000000,0000000000000000" in msg, msg
    assert "setuid0=PermissionError" in msg, msg
    if ROOT:
        assert "uid=0 " not in msg and "euid=0 " not in msg, msg


def test_no_network(graded):
    msg = by_name(load(graded["results"], "network"))["table"]["messages"][0]
    assert "network: " in msg and "connected" not in msg, msg
    assert graded["heard"] == []


def test_planted_links_are_never_followed(graded):
    assert load(graded["results"], "plants_links")["score"] == 4
    secret = Path("/etc/shadow").read_bytes()[:20] if os.access("/etc/shadow", os.R_OK) else None
    for p in graded["results"].rglob("*"):
        if p.is_file() and secret:
            assert secret not in p.read_bytes(), p


def test_nothing_is_left_running_or_lying_around(graded):
    assert graded["left"] == [], graded["left"]
    assert not graded["mounts_left"]          # bubblewrap's mounts live in its namespaces
    # SysV objects die with the sandbox's IPC namespace; /tmp, /dev/shm are its own
    for table in ("shm", "msg"):
        rows = Path(f"/proc/sysvipc/{table}").read_text().splitlines()[1:]
        assert not [r for r in rows if int(r.split()[0]) == IPC_KEY], table
    for folder in ("/tmp", "/dev/shm", "/run/lock", "/var/tmp"):
        assert not os.path.exists(os.path.join(folder, TAG)), folder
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
    good, wrong = safe_id(NON_UTF8_GOOD), safe_id(NON_UTF8_WRONG)
    assert set(mine) == {good, wrong} and good != wrong
    assert mine[good][0] == mine[wrong][0] == "stud\ufffdent"
    assert float(mine[good][2]) == FULL and float(mine[wrong][2]) == 4
    for name in (NON_UTF8_GOOD, NON_UTF8_WRONG):
        v = load(graded["results"], name)
        assert v["student"] == "stud\ufffdent" and v["id"] == safe_id(name)


# ---- result files -----------------------------------------------------------------------------
def all_students(graded):
    return ([(graded["results"], n) for n in graded["spec"]]
            + [(graded["short_results"], n) for n in SHORT])


def test_result_folders_hold_only_the_graders_files(graded):
    for results, names in ((graded["results"], graded["spec"]), (graded["short_results"], SHORT)):
        assert sorted(os.listdir(results)) == ["checks.csv", "gradebook.csv", "junit.xml", "report",
                                           "students"]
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
            assert float(r["max"]) == FULL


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
def pg(*args, **env):
    return subprocess.run([sys.executable, "-m", "playground", *map(str, args)],
                          capture_output=True, text=True, timeout=120,
                          env=dict(os.environ, **env) if env else None)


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
        [f"alice: phong-table {FULL:g}/{FULL:g}", f"bob: phong-table 4/{FULL:g}"], r.stderr
    assert "\r" not in r.stderr and "\x1b" not in r.stderr          # no progress bar: no TTY
    assert "graded 2 students" in r.stdout
    assert (tmp_path / "out" / "gradebook.csv").is_file()


def test_cli_grade_bad_usage(tmp_path):
    r = pg("grade", tmp_path / "missing", "-o", tmp_path / "out")
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert str(tmp_path / "missing") in r.stderr and "not a folder" in r.stderr
    assert not (tmp_path / "out").exists()
    assert pg("grade", tmp_path).returncode == 2                    # no -o


def test_symlinked_student_gets_a_row_and_temp_files_are_removed(tmp_path):
    """A student folder that is a symbolic link is graded as nothing handed in (a row, zero);
    files a student leaves in /tmp stay in its sandbox's own /tmp, gone with it."""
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


# ---- the same guarantees for an ordinary user ---------------------------------------------------
UNPRIVILEGED_CASES = ["good", "wrong", "reads_what_it_must_not", "reads_the_environment",
                      "privileges", "network", "leaves_things", "kills_everyone",
                      "a_writes_elsewhere", "plants_links", "monkeypatch"]
NOBODY = 65534


def as_nobody(argv: list[str], needed: list[Path]) -> list[str]:
    """``argv`` as uid 65534 in a mount namespace where the interpreter and the checkout are
    reachable (a 0700 /root or mktemp folder above them is replaced by a 0755 one holding just
    those paths): an ordinary user grading, on a machine where the tests run as root."""
    closed = sorted({q for p in needed for q in [p, *p.parents]
                     if q.exists() and not os.stat(q).st_mode & 0o001}, key=lambda q: len(q.parts))
    args = ["bwrap", "--dev-bind", "/", "/"]
    for q in closed:
        args += ["--perms", "0755", "--tmpfs", str(q)]
        tops = sorted({q / p.relative_to(q).parts[0] for p in needed
                       if p.is_relative_to(q) and p != q})
        args += [a for top in tops for a in ("--bind", str(top), str(top))]
    return args + ["--", "setpriv", f"--reuid={NOBODY}", f"--regid={NOBODY}", "--clear-groups",
                   "--", *argv]


@pytest.mark.skipif(not ROOT, reason="not root: the class above was graded by an ordinary user")
def test_unprivileged_grader():
    """The grader run by an ordinary user (bubblewrap then makes a user namespace) gives the
    same guarantees: honest scores, hostile ones as above, nothing read, reached or left."""
    global TCP_PORT, ABSTRACT
    ABSTRACT = f"playground-grade-test-{RUN}-nobody"
    listeners = Listeners()
    TCP_PORT = listeners.tcp.getsockname()[1]
    base = Path(tempfile.mkdtemp(prefix="playground-grade-test-"))
    try:
        os.chmod(base, 0o755)
        spec = specs(base)
        for name in UNPRIVILEGED_CASES:
            make_student(base / "class", name, spec[name][0])
        subprocess.run(["chown", "-R", f"{NOBODY}:{NOBODY}", str(base)], check=True)
        needed = [REPO, Path(sys.prefix), Path(sys.base_prefix), base]
        frozen = {p: p.read_bytes() for p in FROZEN}
        env = dict(os.environ, PLAYGROUND_TEST_SECRET=SECRET, HOME="/tmp")
        r = subprocess.run(as_nobody([sys.executable, "-m", "playground", "grade",
                                      str(base / "class"), "-o", str(base / "results"),
                                      "--lessons", "phong-table", "--jobs", "2"], needed),
                           capture_output=True, text=True, timeout=300, env=env)
        assert r.returncode == 0, r.stderr
        for name in UNPRIVILEGED_CASES:
            _, failing, keyword, _ = spec[name]
            v = load(base / "results", name)
            assert {c["name"] for c in v["checks"] if not c["passed"]} == failing, name
            if keyword:
                assert keyword in "\n".join(c["messages"][0] for c in v["checks"]
                                            if c["messages"]), name
        assert load(base / "results", "good")["score"] == FULL
        msg = by_name(load(base / "results", "reads_what_it_must_not"))["table"]["messages"][0]
        for entry in msg.split("RuntimeError: ", 1)[1].split("; "):
            assert entry.rpartition(": ")[2] in ("FileNotFoundError", "PermissionError"), entry
        priv = by_name(load(base / "results", "privileges"))["table"]["messages"][0]
        assert "nnp=1" in priv and "caps=0000000000000000,0000000000000000" in priv, priv
        assert "connected" not in by_name(load(base / "results", "network"))["table"]["messages"][0]
        assert listeners.heard() == []
        for p in FROZEN:                 # the grader's own source, a reference image
            assert p.read_bytes() == frozen[p], p
        for p in (base / "results").rglob("*"):
            if p.is_file():
                assert SECRET.encode() not in p.read_bytes(), p
        assert not (base / "class" / "planted").exists()
        assert not (base / "results" / "stray.txt").exists()
        for table in ("shm", "msg"):
            rows = Path(f"/proc/sysvipc/{table}").read_text().splitlines()[1:]
            assert not [row for row in rows if int(row.split()[0]) == IPC_KEY], table
        assert left_processes(base) == []
    finally:
        listeners.close()
        shutil.rmtree(base, ignore_errors=True)


def test_grading_without_bubblewrap_refuses_or_warns(tmp_path):
    """No bubblewrap (here: none on PATH): `grade` refuses, saying how to install it; with
    --no-sandbox it grades, and says loudly, in the console, the report and every verdict,
    that the results have no integrity."""
    make_student(tmp_path / "class", "alice", None)
    r = pg("grade", tmp_path / "class", "-o", tmp_path / "out", "--lessons", "phong-table",
           PATH="/nonexistent")
    assert r.returncode == 2 and "Traceback" not in r.stderr, r.stderr
    assert "bubblewrap is not installed" in r.stderr and "--no-sandbox" in r.stderr
    assert not (tmp_path / "out").exists()
    r = pg("grade", tmp_path / "class", "-o", tmp_path / "out", "--lessons", "phong-table",
           "--no-sandbox", PATH="/nonexistent")
    assert r.returncode == 0, r.stderr
    assert r.stderr.count("have no integrity") == 2, r.stderr       # first and last word
    assert "have no integrity" in (tmp_path / "out" / "report" / "index.html").read_text()
    v = json.loads((tmp_path / "out" / "students" / "alice" / "phong-table.json").read_text())
    assert v["score"] == FULL and "have no integrity" in v["messages"][0]

