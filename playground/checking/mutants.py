"""How well a lesson's checks discriminate, as measured figures.

* :func:`run` — ``playground mutants LESSON``: the lesson's solution, its starter and every folder of
  ``tests/submissions/<lesson>/`` through the one check path (:func:`checker.check`, no FLIP, no
  pictures); which wrong submissions are caught, which correct ones pass, and which check catches
  how many. Which submissions are correct is read from ``tests/submissions/<lesson>/CORRECT`` (one
  folder name a line, ``#`` starts a comment); every other folder, and the starter, is wrong.
* :func:`measure_energy` — ``playground tolerances LESSON``: the energy figures of the solution
  re-rendered with the camera shifted by ±½ pixel (also with 1-LSB noise added), per scene, and the
  tolerances they call for (:func:`rule`), as the README's "How checks decide" states them.
"""
from __future__ import annotations

import copy
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from . import lessons

SUBMISSIONS = lessons.REPO / "tests" / "submissions"

# ±½ pixel along each axis and both diagonals
OFFSETS = [[0.5, 0.0], [-0.5, 0.0], [0.0, 0.5], [0.0, -0.5],
           [0.5, 0.5], [-0.5, -0.5], [0.5, -0.5], [-0.5, 0.5]]
MULTIPLE = 3.0          # an energy tolerance is this multiple of the shifted re-renders' deviation,
FLOOR = 0.005           # at least this (relative),
STEP = 0.001            # rounded up to this


# --- which submissions are correct ----------------------------------------------------------------

def submissions_dir(lesson) -> Path:
    return SUBMISSIONS / lesson.id


def read_correct(folder: Path) -> list[str]:
    """The correct submissions' folder names, from ``folder/CORRECT`` (empty if there is none)."""
    path = Path(folder) / "CORRECT"
    if not path.is_file():
        return []
    names = [line.split("#", 1)[0].strip() for line in path.read_text().splitlines()]
    return [n for n in names if n]


@dataclass
class Entry:
    name: str
    folder: Path
    correct: bool
    failed: list[str] = field(default_factory=list)     # the checks that failed
    score: float = 0.0
    max_score: float = 0.0

    @property
    def caught(self) -> bool:
        return bool(self.failed)

    @property
    def as_expected(self) -> bool:
        return self.caught != self.correct

    def to_dict(self) -> dict:
        return {"name": self.name, "correct": self.correct,
                "verdict": "caught" if self.caught else "passed", "as_expected": self.as_expected,
                "failed_checks": self.failed, "score": self.score, "max_score": self.max_score}


def entries(lesson, folder: Path | None = None) -> list[Entry]:
    """The solution (correct), the starter (wrong) and each submission folder, sorted by name."""
    folder = Path(folder) if folder else submissions_dir(lesson)
    correct = set(read_correct(folder)) if folder.is_dir() else set()
    found = sorted(p for p in folder.iterdir() if p.is_dir()) if folder.is_dir() else []
    unknown = correct - {p.name for p in found}
    if unknown:
        raise lessons.LessonError(f"{folder / 'CORRECT'} names folders that do not exist: "
                                  f"{', '.join(sorted(unknown))}")
    return ([Entry("(solution)", lesson.solution_dir, True), Entry("(starter)",
                                                                  lesson.path / "starter", False)]
            + [Entry(p.name, p, p.name in correct) for p in found])


def run(lesson, folder: Path | None = None, progress=None) -> dict:
    """Check every entry; the table as a dict (what ``--json`` prints)."""
    from .checker import check
    rows = entries(lesson, folder)
    check_names: list[str] = []
    for e in rows:
        v = check(lesson, e.folder, out_dir=None, with_flip=False)
        for c in v.checks:
            if c.name not in check_names:
                check_names.append(c.name)
        e.failed = [c.name for c in v.checks if not c.passed] + (["(verdict)"] if v.messages
                                                                 else [])
        e.score, e.max_score = v.score, v.max_score
        if progress:
            progress(e)
    wrong = [e for e in rows if not e.correct]
    right = [e for e in rows if e.correct]
    per_check = {n: {"catches": sum(n in e.failed for e in wrong),
                     "fails_correct": sum(n in e.failed for e in right),
                     "only_catcher": sum(e.failed == [n] for e in wrong)} for n in check_names}
    return {"lesson": lesson.id,
            "submissions": [e.to_dict() for e in rows],
            "checks": per_check,
            "wrong_caught": sum(e.caught for e in wrong), "wrong": len(wrong),
            "correct_passed": sum(not e.caught for e in right), "correct": len(right),
            "ok": all(e.as_expected for e in rows)}


def table(result: dict) -> str:
    """The result of :func:`run` as text."""
    subs = result["submissions"]
    w = max(len(s["name"]) for s in subs)
    lines = [f"{result['lesson']}: {len(subs)} submissions", "",
             f"{'submission':{w}}  {'is':7}  {'verdict':7}  failing checks"]
    for s in subs:
        mark = "" if s["as_expected"] else "   <-- " + ("wrong but passed" if not s["correct"]
                                                        else "correct but caught")
        lines.append(f"{s['name']:{w}}  {'correct' if s['correct'] else 'wrong':7}  "
                     f"{s['verdict']:7}  {', '.join(s['failed_checks']) or '-'}{mark}")
    lines += ["", f"{'check':36} {'catches':>9} {'alone':>6} {'fails correct':>14}"]
    for name, c in result["checks"].items():
        lines.append(f"{name:36} {c['catches']:>4}/{result['wrong']:<4} {c['only_catcher']:>6} "
                     f"{c['fails_correct']:>7}/{result['correct']}")
    lines += ["", f"wrong caught {result['wrong_caught']}/{result['wrong']}, "
                  f"correct passed {result['correct_passed']}/{result['correct']}"]
    return "\n".join(lines)


# --- the energy tolerances, from shifted re-renders -----------------------------------------------

def shifted(lesson, name: str, offset):
    """Scene ``name`` with the camera shifted by ``offset`` pixels (``[camera] pixel_offset``)."""
    from ..engine import scene
    sc = lesson.scene(name)
    d = copy.deepcopy(sc.to_dict())
    d["camera"]["pixel_offset"] = list(offset)
    return scene.from_dict(d, name, sc.path)


def rule(measured: float) -> float:
    """The tolerance a measured deviation calls for: ``MULTIPLE`` × it, at least ``FLOOR``, rounded
    up to ``STEP``."""
    return round(math.ceil(max(MULTIPLE * measured, FLOOR) / STEP - 1e-9) * STEP, 6)


def measure_energy(lesson, offsets=OFFSETS, seed: int = 7) -> dict:
    """Per scene: the largest |energy deviation| of the solution re-rendered at each offset, alone
    and with 1-LSB (8-bit) noise added (as tests/test_references.py does), against the committed
    reference; with the tolerances :func:`rule` gives and those the lesson now uses. A lesson
    marked ``sampled = true`` (its renders are sampled estimates) adds the renders of its
    correct-but-different submissions, whose other samples are as right as the solution's."""
    from . import references
    from .compare import energy
    from .submission import render_submission
    refs = references.load(lesson)
    rng = np.random.default_rng(seed)
    worst = {n: {"highlight": 0.0, "object": 0.0} for n in lesson.scenes}
    runs = [(lesson.solution_dir, [shifted(lesson, n, off) for n in lesson.scenes])
            for off in offsets]
    if lesson.meta.get("sampled"):
        # the renders are sampled estimates (a lesson's Monte Carlo filter): an equally correct
        # submission that draws other samples differs by more than a shift does, so its renders
        # count too (its correct-but-different submissions, unshifted)
        folder = submissions_dir(lesson)
        runs += [(folder / name, [lesson.scene(n) for n in lesson.scenes])
                 for name in read_correct(folder)]
    for where, scenes in runs:
        imgs = render_submission(lesson, where, scenes)
        for name, img in imgs.items():
            if name not in refs:
                continue
            share = float(lesson.tolerance_for(name)["energy_highlight_percent"])
            for im in (img, img + rng.choice([-1, 0, 1], size=img.shape) / 255.0):
                e = energy(im, refs[name], share)
                if e:
                    w = worst[name]
                    w["highlight"] = max(w["highlight"], abs(e["energy_highlight"]))
                    w["object"] = max(w["object"], abs(e["energy_object"]))
    out = {}
    for name, w in worst.items():
        tol = lesson.tolerance_for(name)
        out[name] = {"measured_highlight": w["highlight"], "measured_object": w["object"],
                     "rule_highlight": rule(w["highlight"]), "rule_object": rule(w["object"]),
                     "tolerance_highlight": float(tol["energy_highlight"]),
                     "tolerance_object": float(tol["energy_object"])}
    return out


def tolerance_table(lesson, measured: dict) -> str:
    """:func:`measure_energy`'s result as text, and the ``[tolerance]`` lines it calls for."""
    w = max(len(n) for n in measured)
    lines = [f"{lesson.id}: energy deviation of the solution shifted by ±½ pixel "
             f"({len(OFFSETS)} offsets, with and without 1-LSB noise); rule: {MULTIPLE:g}× the "
             f"deviation, at least {FLOOR:.1%}", "",
             f"{'scene':{w}}  {'highlight':>9} {'rule':>7} {'now':>7}   {'object':>9} {'rule':>7} "
             f"{'now':>7}"]
    for n, m in measured.items():
        lines.append(f"{n:{w}}  {m['measured_highlight']:>9.3%} {m['rule_highlight']:>7.1%} "
                     f"{m['tolerance_highlight']:>7.1%}   {m['measured_object']:>9.3%} "
                     f"{m['rule_object']:>7.1%} {m['tolerance_object']:>7.1%}")
    lines += ["", "[tolerance] lines for the rule (`--write` puts them into lesson.toml):"]
    lines += energy_lines(lesson, measured)
    tight = [n for n, m in measured.items() if m["tolerance_highlight"] < m["measured_highlight"]
             or m["tolerance_object"] < m["measured_object"]]
    if tight:
        lines += ["", "TOO TIGHT (a shifted solution fails): " + ", ".join(tight)]
    return "\n".join(lines)


BEGIN = "# energy tolerances, from `playground tolerances {id} --write`"
END = "# end of the energy tolerances"


def energy_lines(lesson, measured: dict) -> list[str]:
    """The ``[tolerance]`` lines :func:`rule` calls for: lesson-wide the largest scene's (for a
    scene that has no line of its own), and one inline table per scene."""
    hl = max(m["rule_highlight"] for m in measured.values())
    ob = max(m["rule_object"] for m in measured.values())
    w = max(len(n) for n in measured)
    lines = [BEGIN.format(id=lesson.id),
             f"# (relative; {MULTIPLE:g}x the largest deviation of the solution re-rendered half a "
             f"pixel away{' and of the correct submissions' if lesson.meta.get('sampled') else ''}"
             f", at least {FLOOR:.1%};",
             "# the README, \"How checks decide\"; measured highlight and image deviation after "
             "each scene)",
             f"energy_highlight = {hl:g}", f"energy_object = {ob:g}"]
    for n, m in measured.items():
        lines.append(f"{n:{w}} = {{ energy_highlight = {m['rule_highlight']:g}, "
                     f"energy_object = {m['rule_object']:g} }}  # {m['measured_highlight']:.2%} "
                     f"{m['measured_object']:.2%}")
    lines.append(END)
    return lines


def write_energy(lesson, measured: dict) -> Path:
    """Put :func:`energy_lines` into the lesson's ``lesson.toml``: in place of the block an earlier
    write left, else at the end of its ``[tolerance]`` table (which must then be the file's last
    table)."""
    path = lesson.path / "lesson.toml"
    text = path.read_text(encoding="utf-8").splitlines()
    block = energy_lines(lesson, measured)
    begin = [i for i, l in enumerate(text) if l.startswith(BEGIN.split("{")[0])]
    if begin:
        end = next((i for i in range(begin[0], len(text)) if text[i].startswith(END)), None)
        if end is None:
            raise lessons.LessonError(f"{path}: {BEGIN.split('{')[0]!r} without {END!r}")
        text[begin[0]:end + 1] = block
    else:
        tables = [i for i, l in enumerate(text) if l.lstrip().startswith("[")
                  and not l.lstrip().startswith("[[")]
        if not tables or not text[tables[-1]].strip().startswith("[tolerance]"):
            raise lessons.LessonError(f"{path}: its last table is not [tolerance]; add the lines "
                                      "`playground tolerances` prints there by hand")
        while text and not text[-1].strip():
            text.pop()
        text += [""] + block
    path.write_text("\n".join(text) + "\n", encoding="utf-8")
    return path
