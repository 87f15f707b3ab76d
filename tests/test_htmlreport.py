"""The class report (playground.grading.htmlreport) on synthetic verdicts, hostile students included."""
import html
import os
import re
from html.parser import HTMLParser
from pathlib import Path
from urllib.parse import unquote_to_bytes, urlsplit

import pytest

from playground.grading.htmlreport import page_name, write_html

HOSTILE = "<img src=x onerror=alert(1)>"
NON_UTF8 = b"j\xf6rg".decode("utf-8", "surrogateescape")   # a Latin-1 folder name
SCRIPT = "<script>alert('pwned')</script>"
STUDENTS = ["alice", HOSTILE, NON_UTF8]
LESSONS = ["phong-table", "torrance-sparrow"]
PASSES = {("alice", "phong-table"), ("alice", "torrance-sparrow"), (HOSTILE, "phong-table")}


class Page(HTMLParser):
    """Start tags with their attributes, and the text of each table row's cells."""

    def __init__(self, text):
        super().__init__(convert_charrefs=True)
        self.tags, self.rows, self.text, self.in_cell = [], [], [], False
        self.feed(text)
        self.close()

    def handle_starttag(self, tag, attrs):
        self.tags.append((tag, dict(attrs)))
        if tag == "tr":
            self.rows.append([])
        elif tag in ("td", "th") and self.rows:
            self.rows[-1].append("")
            self.in_cell = True

    def handle_endtag(self, tag):
        if tag in ("td", "th"):
            self.in_cell = False

    def handle_data(self, data):
        self.text.append(data)
        if self.in_cell:
            self.rows[-1][-1] += data

    def attrs(self, tag):
        return [a for t, a in self.tags if t == tag]


def _check(name, status, score, images=None, messages=(), figures=None):
    return {"name": name, "kind": "image" if images else "numeric", "status": status,
            "passed": status != "fail", "score": score if status != "fail" else 0.0,
            "max_score": score, "messages": list(messages), "figures": figures or {},
            "images": images or {}}


def _verdicts(results: Path) -> list[dict]:
    out = []
    for student in STUDENTS:
        for lesson in LESSONS:
            ok = (student, lesson) in PASSES
            # the picture lives in the student's folder, as the grader writes it: names with
            # spaces, '#', HTML metacharacters or non-UTF-8 bytes must still link correctly
            rel = Path("students", student, lesson, "torus #1.png")
            (results / rel).parent.mkdir(parents=True, exist_ok=True)
            (results / rel).write_bytes(b"\x89PNG\r\n\x1a\n")
            (results / rel.with_name("torus_yours.exr")).write_bytes(b"v/1\x01")
            figures = {"mean": 0.01, "rms": 0.1058358, "max": 0.8, "max_at": [57, 41],
                       "percent_over_fail": 8.39, "flip_mean": 0.0765}
            checks = [
                _check("table", "pass", 2.0, messages=["fine"]),
                _check("shader", "pass" if ok else "fail", 2.0,
                       messages=[] if ok else [f"compile error near {SCRIPT}", "a < b & c"]),
                _check("image: torus", "warn" if ok else "fail", 1.0, figures=figures,
                       messages=[f"largest difference {HOSTILE}"],
                       images={"compare": rel.as_posix(),
                               "yours": rel.with_name("torus_yours.exr").as_posix()}),
            ]
            score = sum(c["score"] for c in checks)
            out.append({"student": student, "lesson": lesson, "passed": ok, "score": score,
                        "max_score": 5.0, "seconds": 1.25,
                        "messages": [] if ok else [f"printed: {SCRIPT}"],
                        "student_output": f"debug {SCRIPT} {HOSTILE}", "checks": checks})
    return out


@pytest.fixture
def report(tmp_path):
    results = tmp_path / "results"
    verdicts = _verdicts(results)
    index = write_html(results, verdicts)
    pages = {s: results / "report" / page_name(s) for s in STUDENTS}
    return results, verdicts, index, pages


def _read(path: Path) -> str:
    return path.read_bytes().decode("utf-8")                # strict: the pages are valid UTF-8


def test_files_exist_and_students_are_linked(report):
    results, _, index, pages = report
    assert index == results / "report" / "index.html" and index.is_file()
    assert len(set(pages.values())) == len(STUDENTS)
    links = {a.get("href") for a in Page(_read(index)).attrs("a")}
    for student, page in pages.items():
        assert page.is_file(), student
        assert page.name in links, student
        assert "index.html" in {a.get("href") for a in Page(_read(page)).attrs("a")}


def test_pass_rates_and_means(report):
    _, verdicts, index, _ = report
    rows = {r[0]: r for r in Page(_read(index)).rows if r}
    for lesson in LESSONS:
        vs = [v for v in verdicts if v["lesson"] == lesson]
        n_pass = sum(v["passed"] for v in vs)
        mean = sum(v["score"] for v in vs) / len(vs)
        assert rows[lesson][1:4] == [f"{n_pass}/{len(vs)}", f"{round(100 * n_pass / len(vs))}%",
                                     f"{mean:.2f}/5"]


def test_overview_grid(report):
    _, verdicts, index, _ = report
    page = Page(_read(index))
    grid = {r[0]: r[1:] for r in page.rows if r and r[0] not in LESSONS}
    assert grid["student"] == LESSONS + ["total"]
    by = {(v["student"], v["lesson"]): v for v in verdicts}
    assert grid["alice"][:2] == [f"{by['alice', x]['score']:g}/5 pass" for x in LESSONS]
    assert grid[HOSTILE][1] == f"{by[HOSTILE, LESSONS[1]]['score']:g}/5 fail"
    assert "j\ufffdrg" in grid                               # the undecodable byte, visibly


def test_hostile_text_is_escaped(report):
    _, _, index, pages = report
    for path in [index, *pages.values()]:
        text = _read(path)
        assert "<script>alert" not in text and "<img src=x" not in text
        page = Page(text)
        assert len(page.attrs("script")) == 1                # only the filter's own script
        assert not [a for _, attrs in page.tags for a in attrs if a.startswith("on")]
        assert all(a["src"] != "x" for a in page.attrs("img"))
    text = _read(pages[HOSTILE])
    assert html.escape(SCRIPT) in text and html.escape(HOSTILE) in text
    assert "".join(Page(text).text).count(SCRIPT) == 4       # 2 lessons x (message + output)


def test_checks_messages_and_figures_are_shown(report):
    _, _, _, pages = report
    text = "".join(Page(_read(pages[NON_UTF8])).text)
    for needle in ["shader", "fail", "compile error near", "a < b & c", "RMS 0.1058",
                   "max at 57, 41", "% over fail 8.39", "FLIP mean 0.0765", "2/5", "1.2 s"]:
        assert needle in text, needle


def test_images_are_relative_and_resolve(report):
    results, verdicts, _, pages = report
    for student, page in pages.items():
        parsed = Page(_read(page))
        srcs = [a["src"] for a in parsed.attrs("img")]
        hrefs = [a["href"] for a in parsed.attrs("a")]
        assert len(srcs) == sum(1 for v in verdicts if v["student"] == student)
        exr = [h for h in hrefs if h.endswith(".exr")]
        assert len(exr) == len(srcs)                         # the EXR is a link, not an <img>
        for link in srcs + exr:
            # read as a browser would: no scheme, not absolute, no '#' or '?' from file names
            url = urlsplit(link)
            assert not (url.scheme or url.netloc or url.query or url.fragment), link
            assert not url.path.startswith("/"), link
            target = page.parent / os.fsdecode(unquote_to_bytes(url.path))
            assert target.is_file(), link
            assert target.resolve().is_relative_to(results.resolve())


def test_absolute_and_missing_images(tmp_path):
    results = tmp_path / "r"
    pic = results / "out" / "a.png"
    pic.parent.mkdir(parents=True)
    pic.write_bytes(b"")
    v = {"student": "bob", "lesson": "x", "passed": False, "score": 0.0, "max_score": 1.0,
         "seconds": 0.1, "messages": [],
         "checks": [_check("image: a", "fail", 1.0, images={"compare": str(pic)}),
                    _check("image: b", "fail", 1.0, images={"compare": "gone/b.png"})]}
    page = write_html(results, [v]).parent / page_name("bob")
    parsed = Page(_read(page))
    assert [a["src"] for a in parsed.attrs("img")] == ["../out/a.png"]
    assert "missing gone/b.png" in "".join(parsed.text)


def test_failed_only_filter(report):
    _, _, index, pages = report
    for path in [index, *pages.values()]:
        page = Page(_read(path))
        boxes = [a for a in page.attrs("input") if a.get("type") == "checkbox"]
        assert [b.get("id") for b in boxes] == ["failed-only"]
        # without JS nothing is hidden but the (then useless) checkbox's own label
        assert [t for t, a in page.tags if "hidden" in a] == ["label"]
    classes = [a.get("class", "") for a in Page(_read(pages["alice"])).attrs("div")]
    assert classes and all("passed" in c for c in classes)   # alice passed every check
    classes = [a.get("class", "") for a in Page(_read(pages[NON_UTF8])).attrs("div")]
    assert sum("passed" not in c for c in classes) == 4      # shader + image, in 2 lessons


def test_deterministic_and_safe_names(tmp_path):
    results = tmp_path / "r"
    verdicts = _verdicts(results)
    first = {p.name: p.read_bytes() for p in (write_html(results, verdicts).parent).iterdir()}
    second = {p.name: p.read_bytes() for p in (write_html(results, verdicts).parent).iterdir()}
    assert first == second
    names = [page_name(s) for s in [*STUDENTS, "a b", "a_b", "A_b", "index", "..", "Ünïcødé"]]
    assert len(set(n.lower() for n in names)) == len(names)  # unique, even case-insensitively
    assert all(re.fullmatch(r"[A-Za-z0-9_-]+\.html", n) for n in names), names
    assert "index.html" not in names
