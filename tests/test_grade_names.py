"""Student names and how ``playground grade`` is used (issue #10): ids that are bounded, unique
(also on case-insensitive file systems) and safe; relative paths; odd student folders that become
a failed row instead of aborting the class; CSV cells no spreadsheet evaluates; nothing printed
that drives the instructor's terminal."""
import csv
import hashlib
import os
import random
import re
import shutil
import types
from pathlib import Path

import pytest

from playground.checking import lessons
from playground.grading import ids as ids_mod
from playground.grading.gradeoutput import csv_cell, write_all
from playground.grading.ids import class_ids, safe_id, terminal
from lesson_helpers import full_marks

FULL = full_marks("phong-table")  # phong-table's points, every scene's image included

PHONG = lessons.get("phong-table")
ROOT = os.geteuid() == 0
CYRILLIC = "Преподаватель_проверяет_работу_студента_по_компьютерной_"[:55]
assert len(CYRILLIC) == 55
FORMULAS = ["=cmd|' /C calc'!A0", "+1", "-2", "@SUM(1)", "\tx", "\rx"]
ID = re.compile(r"[A-Za-z0-9_][A-Za-z0-9_.-]*")
RESERVED = {"con", "prn", "aux", "nul"} | {f"{p}{n}" for p in ("com", "lpt") for n in range(10)}
CONTROL = re.compile("[\x00-\x1f\x7f-\x9f]")


def assert_safe(i: str) -> None:
    assert ID.fullmatch(i), i
    assert len(i) <= 80 and len(i.encode()) <= 80, i
    assert not i.endswith("."), i
    assert i.split(".")[0].lower() not in RESERVED, i


# ---- ids ------------------------------------------------------------------------------------
def test_kept_names_stay_themselves():
    for name in ("alice", "bob_smith-2", "a.b", "x1"):
        assert safe_id(name) == name


@pytest.mark.parametrize("name", [CYRILLIC, "x" * 300, "é" * 150, os.fsdecode(b"\xff" * 300),
                                  "Пётр Иванов", "José Müller"])
def test_ids_are_bounded_and_safe(name):
    assert len(os.fsencode(name)) > 60 or not name.isascii()
    i = safe_id(name)
    assert_safe(i)
    assert i.endswith("-" + hashlib.sha256(os.fsencode(name)).hexdigest()[:8])


def test_readable_where_possible():
    assert safe_id("José Müller").startswith("Jose_Muller-")
    assert safe_id("x" * 300).startswith("x" * 60)


@pytest.mark.parametrize("pair", [(".alice", "alice"), ("Alice", "alice"), ("ALICE", "Alice"),
                                  ("a b", "a_b"), ("a b", "a!b"), ("ab", "a\u200bb"),
                                  ("alice.", "alice"), ("-alice", "alice"),
                                  (os.fsdecode(b"stud\xffent"), os.fsdecode(b"stud\xfeent")),
                                  (os.fsdecode(b"stud\xffent"), "stud_ent"),
                                  (os.fsdecode(b"stud\xffent"), "stud%ffent"),
                                  ("x" * 300, "x" * 301), ("x" * 300, "x" * 299 + "y")])
def test_different_names_different_ids(pair):
    a, b = (safe_id(n) for n in pair)
    assert a.lower() != b.lower(), pair
    assert_safe(a)
    assert_safe(b)


def test_a_name_cannot_pose_as_a_hashed_id():
    hashed = safe_id(".alice")
    assert safe_id(hashed) != hashed and safe_id(hashed.upper()).lower() != hashed


@pytest.mark.parametrize("name", ["con", "CON", "nul.txt", "Com1", "lpt9.tar.gz", "aux."])
def test_reserved_device_names(name):
    assert_safe(safe_id(name))


def test_hostile_names_give_safe_ids():
    for name in FORMULAS + ["\x1b]0;title\x07", "\x9b31m", "../../etc", "a/b", "%2e", "...",
                            "\u202egnp.exe", "", " ", "\x00"]:
        assert_safe(safe_id(name))


def test_ids_are_deterministic():
    assert safe_id(".alice") == safe_id(".alice") == \
        "alice-" + hashlib.sha256(b".alice").hexdigest()[:8]
    assert safe_id(b"stud\xffent") == safe_id(os.fsdecode(b"stud\xffent"))


def test_many_names_never_collide():
    rnd = random.Random(10)
    alphabet = "aAbB._- =+%é\x1bП\udcff"
    names = {"".join(rnd.choice(alphabet) for _ in range(rnd.randint(1, 6))) for _ in range(5000)}
    got = class_ids(names)
    assert len({i.lower() for i in got.values()}) == len(names)
    for i in got.values():
        assert_safe(i)


def test_class_ids_settles_a_short_hash_collision(monkeypatch):
    real = hashlib.sha256

    class Clash:             # every hash begins 00000000, as two unlucky names' would
        def __init__(self, data):
            self.h = real(data).hexdigest()

        def hexdigest(self):
            return "0" * 8 + self.h[8:]

    monkeypatch.setattr(ids_mod, "hashlib", types.SimpleNamespace(sha256=Clash))
    names = ["a b", "a!b", "a?b", "alice"]
    assert safe_id("a b") == safe_id("a!b")
    got = class_ids(names)
    assert got["alice"] == "alice" and len(set(got.values())) == 4
    for i in got.values():
        assert_safe(i)


# ---- CSV ------------------------------------------------------------------------------------
def test_csv_cell():
    for s in FORMULAS:
        assert csv_cell(s) == "'" + s
    assert csv_cell("alice") == "alice" and csv_cell(-2.0) == -2.0 and csv_cell(3) == 3


def _verdict(student: str, score: float) -> dict:
    names = ["table", "texcoords", "shader"] + [f"image: {s}" for s in PHONG.scenes]
    checks = [{"name": n, "kind": "numeric", "status": "fail", "passed": False, "score": 0.0,
               "max_score": 1.0, "messages": ["x"], "figures": {}, "images": {}} for n in names]
    return {"student": student, "lesson": "phong-table", "passed": False, "score": score,
            "max_score": 12.0, "seconds": 0.0, "messages": ["=1+1"], "checks": checks,
            "student_output": ""}


def test_gradebook_cells_are_never_formulas(tmp_path):
    students = FORMULAS + ["bob"]
    write_all(tmp_path, [_verdict(s, 1.0) for s in students], [PHONG])
    with open(tmp_path / "gradebook.csv", encoding="utf-8", newline="") as f:
        rows = list(csv.reader(f))
    assert len(rows) == 1 + len(students)
    for row in rows:
        for cell in row:
            assert not cell.startswith(("=", "+", "-", "@", "\t", "\r")), row
    assert sorted(r[0] for r in rows[1:]) == sorted(["'" + s for s in FORMULAS] + ["bob"])


# ---- the terminal ---------------------------------------------------------------------------
def test_terminal_escapes_control_characters():
    hostile = "a\x1b]0;title\x07b\x9b2Jc\x1b[31md\x00\x7f\re\u202ef\u2028" + os.fsdecode(b"\xff")
    out = terminal(hostile)
    assert not CONTROL.search(out) and "\u202e" not in out and "\u2028" not in out
    assert "\\x1b]0;title\\x07" in out and "\\x9b" in out and out.endswith("\\xff")
    assert terminal("two\nlines\ttab\r", keep_lines=True) == "two\nlines\ttab\\x0d"
    assert terminal("two\nlines") == "two\\x0alines"
    assert terminal("Пётр ok") == "Пётр ok"


def test_progress_lines_are_escaped(capsys):
    from playground.grading.grade import _progress
    tick = _progress(1)
    tick("\x1b]0;pwned\x07\x9b2J: phong-table 0/12")
    err = capsys.readouterr().err
    assert not CONTROL.search(err.replace("\n", "")), repr(err)
    assert "\\x1b]0;pwned\\x07" in err


def test_cli_error_is_escaped(tmp_path, capsys):
    from playground.cli import main
    rc = main(["grade", str(tmp_path / "\x1b]0;pwned\x07"), "-o", str(tmp_path / "out")])
    err = capsys.readouterr().err
    assert rc == 2 and "not a folder" in err
    assert "\x1b" not in err and "\x07" not in err and "\\x1b]0;pwned\\x07" in err


# ---- one class, end to end ------------------------------------------------------------------
ESC_NAME = "\x1b]0;pwned\x07"
FORMULA = "=cmd|' -C calc'!A0"           # a folder name: no "/"
NON_UTF8 = os.fsdecode(b"j\xf6rg")


def test_grade_a_class_of_odd_names_with_relative_paths(tmp_path, monkeypatch, capfd):
    from playground.grading.grade import grade
    cls = tmp_path / "class"
    cls.mkdir()
    starter, solution = PHONG.path / "starter", PHONG.solution_dir
    copies = {"good": solution, ".alice": starter, "alice": starter, CYRILLIC: solution,
              FORMULA: starter}
    for name, src in copies.items():
        shutil.copytree(src, cls / name / "phong-table")
    for name in (ESC_NAME, NON_UTF8, "Alice"):         # nothing handed in: rows, no child
        (cls / name).mkdir()
    (cls / "a_file").write_text("not a folder\n")
    os.mkfifo(cls / "a_fifo")
    (cls / "linked").symlink_to(solution.parent, target_is_directory=True)
    (cls / ".DS_Store").write_bytes(b"\0\0\0\1Bud1")  # a file manager's: no student
    locked = cls / "locked"
    shutil.copytree(starter, locked / "phong-table")
    os.chmod(locked, 0)
    if ROOT:      # root reads a mode-000 folder: make it unreadable for the grader all the same
        real = os.scandir

        def scandir(path="."):
            if not isinstance(path, int) and os.fspath(path) == os.fspath(locked.resolve()):
                raise PermissionError(13, "Permission denied", os.fspath(path))
            return real(path)
        monkeypatch.setattr(os, "scandir", scandir)
    students = set(copies) | {ESC_NAME, NON_UTF8, "Alice", "a_file", "a_fifo", "linked", "locked"}
    monkeypatch.chdir(tmp_path)
    try:
        verdicts = grade(Path("class"), Path("results"), ["phong-table"], jobs=1)
    finally:
        os.chmod(locked, 0o755)

    err = capfd.readouterr().err
    assert "\x1b" not in err and "\x07" not in err and "\\x1b]0;pwned\\x07" in err, err
    assert ".DS_Store" in err                       # said to be skipped
    got = {v["student"]: v for v in verdicts}
    assert set(got) == students and len(verdicts) == len(students)
    assert got["good"]["score"] == got["good"]["max_score"] == FULL, got["good"]["messages"]
    assert got[CYRILLIC]["score"] == FULL, got[CYRILLIC]["messages"]
    assert got[".alice"]["id"] != got["alice"]["id"]
    assert "named pipe" in got["a_fifo"]["messages"][0]
    assert "a file" in got["a_file"]["messages"][0]
    assert "symbolic link" in got["linked"]["messages"][0]
    assert "could not be read" in got["locked"]["messages"][0]

    results = tmp_path / "results"
    rows = list(csv.DictReader((results / "gradebook.csv").open(encoding="utf-8", newline="")))
    assert len(rows) == len(students)
    row_ids = [r["id"] for r in rows]
    assert len({i.lower() for i in row_ids}) == len(students)
    assert sorted(row_ids) == sorted(v["id"] for v in verdicts)
    for r in rows:
        assert_safe(r["id"])
        assert (results / "students" / r["id"] / "phong-table.json").is_file()
        assert all(not c.startswith(("=", "+", "-", "@", "\t", "\r")) for c in r.values()), r
    by_id = {r["id"]: r for r in rows}
    assert float(by_id["good"]["total"]) == FULL
    assert by_id[got[FORMULA]["id"]]["student"] == "'" + FORMULA
    assert (results / "report" / "index.html").is_file()
