"""A static HTML report for a graded class: ``report/index.html`` plus one page per student.

The folder is meant to be zipped and opened anywhere as file://, so there are no external
resources and every link (student pages, pictures) is relative. Everything that can come from a
student (names are folder names, messages and output are what their code printed) is hostile
until escaped: it all goes through :func:`_esc`.
"""
from __future__ import annotations

import base64
import hashlib
import html
import os
import re
from pathlib import Path
from urllib.parse import quote

PICTURES = {".png", ".jpg", ".jpeg", ".gif", ".webp"}      # what a browser shows in <img>
KEY_FIGURES = {"rms": "RMS", "max": "max", "max_at": "max at",
               "percent_over_fail": "% over fail", "flip_mean": "FLIP mean"}
MAX_OUTPUT = 4000                                            # characters of student output shown

CSS = """
body { font: 15px/1.4 system-ui, sans-serif; margin: 2em; color: #222; max-width: 80em; }
table { border-collapse: collapse; margin: 1em 0; }
th, td { border: 1px solid #ccc; padding: .3em .6em; text-align: left; vertical-align: top; }
.pass { background: #dafbe1; color: #116329; }
.warn { background: #fff8c5; color: #7d4e00; }
.fail { background: #ffebe9; color: #a40e26; }
.missing { color: #888; }
.check { border-left: 6px solid #ccc; padding: .2em 1em; margin: 1em 0; }
.check.pass { border-color: #2da44e; } .check.warn { border-color: #d4a72c; }
.check.fail { border-color: #cf222e; }
.check h3 { margin: .3em 0; font-size: 1em; }
li, pre { white-space: pre-wrap; font-family: ui-monospace, monospace; font-size: 13px; }
img { max-width: 100%; image-rendering: pixelated; border: 1px solid #ccc; }
body.failed-only .passed { display: none; }
"""
# The filter is progressive enhancement: the checkbox stays hidden until this script runs, so
# without JS the page simply shows everything.
SCRIPT = """
const box = document.getElementById("failed-only");
box.parentElement.hidden = false;
const apply = () => document.body.classList.toggle("failed-only", box.checked);
box.addEventListener("change", apply);
apply();
"""
# Defence in depth behind the escaping: only this exact script may run, no inline handlers.
CSP = ("script-src 'sha256-%s'; object-src 'none'; base-uri 'none'"
       % base64.b64encode(hashlib.sha256(SCRIPT.encode()).digest()).decode())


def _esc(value) -> str:
    """Any value as HTML text. Non-UTF-8 names arrive as surrogate escapes, which cannot be
    written as UTF-8: show their bytes as U+FFFD instead."""
    text = str(value).encode("utf-8", "surrogateescape").decode("utf-8", "replace")
    return html.escape(text, quote=True)


def page_name(student: str) -> str:
    """A safe, unique, deterministic file name: a readable ASCII slug plus a hash of the exact
    name bytes (so 'a b' and 'a_b', or two non-UTF-8 names, never collide)."""
    raw = student.encode("utf-8", "surrogateescape")
    slug = re.sub(r"[^A-Za-z0-9_-]+", "_", student.encode("ascii", "replace").decode()).strip("_")
    return f"{slug[:40] or 'student'}-{hashlib.sha256(raw).hexdigest()[:12]}.html"


def _status(v: dict) -> str:
    """'pass', 'warn' or 'fail' (also used as a CSS class, so nothing else gets through)."""
    st = v.get("status") or ("pass" if v.get("passed") else "fail")
    return st if st in ("pass", "warn", "fail") else "fail"


def _score(v: dict) -> str:
    return f"{float(v.get('score') or 0):g}/{float(v.get('max_score') or 0):g}"


def _fmt(value) -> str:
    if isinstance(value, float):
        return f"{value:.4g}"
    if isinstance(value, (list, tuple)):
        return ", ".join(_fmt(x) for x in value)
    return str(value)


def _page(title: str, body: str) -> str:
    return (f'<!DOCTYPE html>\n<html lang="en"><head><meta charset="utf-8">\n'
            f'<meta http-equiv="Content-Security-Policy" content="{CSP}">\n'
            f"<title>{_esc(title)}</title>\n<style>{CSS}</style></head>\n<body>\n"
            f'<label hidden><input type="checkbox" id="failed-only"> failed only</label>\n'
            f"{body}\n<script>{SCRIPT}</script>\n</body></html>\n")


def _messages(msgs) -> str:
    return "<ul>" + "".join(f"<li>{_esc(m)}</li>" for m in msgs) + "</ul>" if msgs else ""


def _images(results_dir: Path, report_dir: Path, images: dict) -> str:
    """<img> for pictures, plain links for the rest (the EXR); compare first. Links are relative
    to the report folder and percent-encoded from the path's bytes (spaces, '#', unicode)."""
    out = []
    for key in sorted(images, key=lambda k: k != "compare"):
        target = results_dir / str(images[key])             # an absolute path stays absolute
        if not target.is_file():
            out.append(f'<p class="missing">{_esc(key)}: missing {_esc(images[key])}</p>')
            continue
        rel = Path(os.path.relpath(target, report_dir)).as_posix()
        href = _esc(quote(rel.encode("utf-8", "surrogateescape"), safe="/"))
        if target.suffix.lower() in PICTURES:
            out.append(f'<p><a href="{href}"><img src="{href}" alt="{_esc(key)}" '
                       f'loading="lazy"></a></p>')
        else:
            out.append(f'<p><a href="{href}">{_esc(key)} ({_esc(target.suffix)})</a></p>')
    return "".join(out)


def _check(results_dir: Path, report_dir: Path, c: dict) -> str:
    st = _status(c)
    figs = c.get("figures") or {}
    shown = {k: KEY_FIGURES[k] for k in KEY_FIGURES if k in figs} or {k: k for k in figs}
    fig = " &middot; ".join(f"{_esc(label)} {_esc(_fmt(figs[k]))}" for k, label in shown.items())
    return (f'<div class="check {st}{" passed" if c.get("passed") else ""}">'
            f'<h3>{_esc(c.get("name", "?"))} <small>({_esc(c.get("kind", ""))})</small> &mdash; '
            f'<span class="{st}">{_esc(st)}</span> {_esc(_score(c))}</h3>'
            f'{_messages(c.get("messages"))}{f"<p>{fig}</p>" if fig else ""}'
            f'{_images(results_dir, report_dir, c.get("images") or {})}</div>\n')


def _student_page(results_dir: Path, report_dir: Path, name: str, verdicts: list[dict]) -> str:
    parts = ['<p><a href="index.html">&larr; class overview</a></p>', f"<h1>{_esc(name)}</h1>"]
    notes = list(dict.fromkeys(n for v in verdicts for n in v.get("notes") or []))
    if notes:
        parts.append('<p class="notes"><strong>How the folder was read:</strong></p>'
                     + _messages(notes))
    for v in verdicts:
        st = _status(v)
        output = str(v.get("student_output") or "")[-MAX_OUTPUT:]
        parts.append(
            f'<section class="{"passed" if v.get("passed") else ""}">'
            f'<h2>{_esc(v.get("lesson", "?"))} &mdash; <span class="{st}">{_esc(st)}</span> '
            f'{_esc(_score(v))} <small>({float(v.get("seconds") or 0):.1f} s)</small></h2>'
            f'{_messages(v.get("messages"))}'
            + (f"<details><summary>your program's output</summary><pre>{_esc(output)}</pre>"
               "</details>" if output else "")
            + "".join(_check(results_dir, report_dir, c) for c in v.get("checks") or [])
            + "</section>")
    return _page(f"{name} — report", "\n".join(parts))


def _provenance(by_student: dict[str, list[dict]]) -> str:
    """When, with what and on what the class was graded: the date, the playground's version,
    the renderer(s) the verdicts name."""
    import datetime
    from .. import __version__
    renderers = sorted({str((v.get("renderer") or {}).get("renderer", "?")) for vs in
                        by_student.values() for v in vs if v.get("renderer")}) or ["—"]
    mesa = sorted({str((v.get("renderer") or {}).get("mesa_version") or "") for vs in
                   by_student.values() for v in vs if v.get("renderer")} - {""})
    when = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    return (f'<p class="provenance">graded {_esc(when)} by playground {_esc(__version__)} on '
            f'{_esc(", ".join(renderers))}' + (f" (Mesa {_esc(', '.join(mesa))})" if mesa else "")
            + "</p>")


def _index(lessons: list[str], by_student: dict[str, list[dict]]) -> str:
    rows = ["<tr><th>lesson</th><th>passed</th><th>pass rate</th><th>mean score</th></tr>"]
    for lesson in lessons:
        vs = [v for vs in by_student.values() for v in vs if v.get("lesson") == lesson]
        n_pass = sum(bool(v.get("passed")) for v in vs)
        mean = sum(float(v.get("score") or 0) for v in vs) / len(vs)
        top = max(float(v.get("max_score") or 0) for v in vs)
        rows.append(f"<tr><th>{_esc(lesson)}</th><td>{n_pass}/{len(vs)}</td>"
                    f"<td>{100 * n_pass / len(vs):.0f}%</td><td>{mean:.2f}/{top:g}</td></tr>")
    grid = ["<tr><th>student</th>" + "".join(f"<th>{_esc(x)}</th>" for x in lessons)
            + "<th>total</th></tr>"]
    for name, vs in by_student.items():
        cells, done = [], {v.get("lesson"): v for v in vs}    # a repeated lesson: the last wins
        for lesson in lessons:
            v = done.get(lesson)
            cells.append(f'<td class="{_status(v)}">{_esc(_score(v))} {_esc(_status(v))}</td>'
                         if v else '<td class="missing">&mdash;</td>')
        total = {"score": sum(float(v.get("score") or 0) for v in done.values()),
                 "max_score": sum(float(v.get("max_score") or 0) for v in done.values())}
        passed = len(done) == len(lessons) and all(v.get("passed") for v in done.values())
        grid.append(f'<tr class="{"passed" if passed else ""}"><th><a href="{page_name(name)}">'
                    f'{_esc(name)}</a></th>{"".join(cells)}<td>{_esc(_score(total))}</td></tr>')
    return _page("Class report", f"<h1>Class report</h1>\n<p>students: {len(by_student)}, "
                 f"lessons: {len(lessons)}</p>\n{_provenance(by_student)}\n<h2>Lessons</h2>\n<table>{''.join(rows)}</table>\n"
                 f"<h2>Students</h2>\n<table>{''.join(grid)}</table>")


def _banner(page: str, warning: str | None) -> str:
    if not warning:
        return page
    return page.replace("<body>", f'<body>\n<p class="warning" style="background:#c00;color:#fff;'
                        f'padding:1em;font-weight:bold">{_esc(warning)}</p>', 1)


def write_html(results_dir: Path, verdicts: list[dict], warning: str | None = None) -> Path:
    """Write results_dir/report/index.html and one page per student; return the index path.
    ``warning`` is shown at the top of every page (results graded without a sandbox)."""
    results_dir = Path(results_dir)
    report_dir = results_dir / "report"
    report_dir.mkdir(parents=True, exist_ok=True)
    lessons = list(dict.fromkeys(str(v.get("lesson", "?")) for v in verdicts))  # grader's order
    by_student: dict[str, list[dict]] = {}
    for v in sorted(verdicts, key=lambda v: str(v.get("student", "?"))):
        by_student.setdefault(str(v.get("student", "?")), []).append(v)
    for name, vs in by_student.items():
        (report_dir / page_name(name)).write_text(
            _banner(_student_page(results_dir, report_dir, name, vs), warning), encoding="utf-8")
    index = report_dir / "index.html"
    index.write_text(_banner(_index(lessons, by_student), warning), encoding="utf-8")
    return index
