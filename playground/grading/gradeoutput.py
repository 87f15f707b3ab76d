"""The result files of ``playground grade``: per-student JSON verdicts, a gradebook CSV, a
Gradescope ``results.json`` per student, a JUnit XML file and the static HTML report."""
from __future__ import annotations

import csv
import json
import re
import xml.etree.ElementTree as ET
from pathlib import Path

from .ids import safe_id

VISIBILITIES = {"visible", "hidden", "after_due_date", "after_published"}
# Text that comes from student code (exception messages) may hold anything: lone surrogates
# cannot be encoded as UTF-8 (the whole run crashed writing the report), and control characters
# such as an ANSI colour's ESC make an XML file unreadable.
_SURROGATE = re.compile("[\ud800-\udfff]")
_NOT_XML = re.compile("[^\t\n\r\x20-\ud7ff\ue000-\ufffd\U00010000-\U0010ffff]")


def _clean(x):
    """A verdict's strings as valid Unicode: each lone surrogate becomes U+FFFD."""
    if isinstance(x, str):
        return _SURROGATE.sub("\ufffd", x)
    if isinstance(x, dict):
        return {k: _clean(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_clean(v) for v in x]
    return x


def _xml(text) -> str:
    """Text XML 1.0 allows: other characters (ESC, NUL, surrogates) become U+FFFD."""
    return _NOT_XML.sub("\ufffd", str(text))


# A spreadsheet runs a cell that begins like a formula (=HYPERLINK(..), +cmd|..., @SUM(..), and
# after a tab or carriage return too): a student folder named "=cmd|' /C calc'!A0" must stay
# text. OWASP's remedy: such a cell starts with a single quote.
_FORMULA_START = ("=", "+", "-", "@", "\t", "\r")


def csv_cell(value):
    """A value as a CSV cell no spreadsheet evaluates: text that begins with ``= + - @``, a tab
    or a carriage return gets a leading ``'``. Numbers stay numbers."""
    if isinstance(value, str) and value.startswith(_FORMULA_START):
        return "'" + value
    return value


class _SafeWriter:
    """csv.writer whose every row goes through :func:`csv_cell` (every CSV the grader writes)."""

    def __init__(self, f, **kw):
        self._w = csv.writer(f, **kw)

    def writerow(self, row):
        return self._w.writerow([csv_cell(x) for x in row])


def _sid(v: dict) -> str:
    return v.get("id") or safe_id(v["student"])


def _shown(v: dict) -> dict:
    """The verdict as written to a file: a name that is valid UTF-8 (bad bytes as U+FFFD); the
    id tells such students apart."""
    return dict(_clean(v), id=_sid(v))


def gradescope(verdicts: list[dict], lessons: dict) -> dict:
    """One student's results in Gradescope's autograder format (results.json)."""
    verdicts = [_clean(v) for v in verdicts]        # the autograder bundle calls this directly
    tests = []
    for v in verdicts:
        lesson = lessons[v["lesson"]]
        vis = lesson.meta.get("visibility", {})
        for i, c in enumerate(v["checks"], 1):
            key = "image" if c["name"].startswith("image") else c["name"]
            visibility = vis.get(c["name"], vis.get(key, "visible"))
            tests.append({"name": f"{v['lesson']}: {c['name']}", "number": f"{lesson.order}.{i}",
                          "score": c["score"], "max_score": c["max_score"],
                          "status": "passed" if c["passed"] else "failed",
                          "output": "\n".join(c["messages"]) or c["status"].upper(),
                          "visibility": visibility if visibility in VISIBILITIES else "visible"})
    return {"score": sum(v["score"] for v in verdicts),
            "execution_time": round(sum(v.get("seconds", 0.0) for v in verdicts), 3),
            "output": "\n".join(f"{v['lesson']}: {v['score']:g}/{v['max_score']:g}"
                                for v in verdicts),
            "stdout_visibility": "hidden", "tests": tests}


def junit(verdicts: list[dict]) -> ET.ElementTree:
    suites = ET.Element("testsuites", name="playground grade")
    for lesson_id in dict.fromkeys(v["lesson"] for v in verdicts):
        mine = [v for v in verdicts if v["lesson"] == lesson_id]
        cases = [(v, c) for v in mine for c in v["checks"]]
        suite = ET.SubElement(suites, "testsuite", name=lesson_id, tests=str(len(cases)),
                              failures=str(sum(not c["passed"] for _, c in cases)),
                              time=f"{sum(v.get('seconds', 0.0) for v in mine):.3f}")
        for v, c in cases:
            case = ET.SubElement(suite, "testcase", classname=_xml(f"{lesson_id}.{_sid(v)}"),
                                 name=_xml(c["name"]))
            if not c["passed"]:
                fail = ET.SubElement(case, "failure",
                                     message=_xml((c["messages"] or ["failed"])[0][:500]))
                fail.text = _xml("\n".join(c["messages"]))
    return ET.ElementTree(suites)


def write_all(results: Path, verdicts: list[dict], lessons, warning: str | None = None) -> None:
    """Every result file; ``warning`` (results without integrity) heads the HTML report."""
    by_id = {l.id: l for l in lessons}
    # one student = one id (see ids.py: distinct for distinct folder names), not one display name
    students = list(dict.fromkeys(_sid(v) for v in verdicts))
    for sid in students:
        mine = [_shown(v) for v in verdicts if _sid(v) == sid]
        folder = results / "students" / sid
        folder.mkdir(parents=True, exist_ok=True)
        for v in mine:
            (folder / f"{v['lesson']}.json").write_text(json.dumps(v, indent=2, default=str))
        (folder / "results.json").write_text(json.dumps(gradescope(mine, by_id), indent=2))
    with open(results / "gradebook.csv", "w", newline="", encoding="utf-8") as f:
        w = _SafeWriter(f)
        w.writerow(["student", "id"] + [l.id for l in lessons] + ["total", "max"])
        for sid in students:
            mine = {v["lesson"]: v for v in map(_shown, verdicts) if v["id"] == sid}
            row = [mine[l.id]["score"] if l.id in mine else "" for l in lessons]
            w.writerow([next(iter(mine.values()))["student"], sid] + row +
                       [sum(v["score"] for v in mine.values()),
                        sum(v["max_score"] for v in mine.values())])
    with open(results / "checks.csv", "w", newline="", encoding="utf-8") as f:
        # one row per student and check, for instructors who curve or weigh per check
        w = _SafeWriter(f)
        w.writerow(["student", "id", "lesson", "check", "status", "score", "max"])
        for v in map(_shown, verdicts):
            for c in v["checks"]:
                w.writerow([v["student"], v["id"], v["lesson"], c["name"], c["status"],
                            c["score"], c["max_score"]])
    junit(verdicts).write(results / "junit.xml", encoding="utf-8", xml_declaration=True)
    from .htmlreport import write_html
    # the exact folder name (surrogate escapes and all) keeps the report's pages apart
    write_html(results, [dict(_clean(v), student=v["student"]) for v in verdicts], warning)
