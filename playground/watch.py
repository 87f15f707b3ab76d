"""``playground watch LESSON DIR``: check again whenever a file in DIR is saved.

One warm process: the GL context, the lesson's modules, references and compiled pipelines stay
loaded between saves, and the next save's sandboxed child is started after each check (its
interpreter, numpy and the lesson's calls loaded, the student's files not yet read), so a save
costs copying the files, the student's Python and the checks themselves. File events come from watchfiles (debounced: an
editor's save is often several writes). When a save breaks the shader, the verdict says where
(the student's file and line) and the preview keeps the last render that worked.
"""
from __future__ import annotations

import sys
import time
from pathlib import Path

DEBOUNCE_MS = 150       # the longest a burst of writes (one save) is grouped over
STEP_MS = 20           # quiet this long after a write: the save is complete
GONE_MS = 500          # how often the watcher looks whether the folder is still there


def _preview(v) -> dict:
    """Scene name -> the student's render of every image check that has one (its EXR)."""
    from .engine import images
    out = {}
    for c in v.checks:
        path = c.images.get("yours") if c.kind == "image" else None
        if path and Path(path).is_file():
            out[c.name] = images.read(path)
    return out


def watch(lesson, folder: Path, out_dir: Path, print_verdict, term: bool = False,
          max_runs: int | None = None, show=print, after=None) -> int:
    """Check ``folder`` now and after every change, each verdict printed by ``print_verdict(v,
    out_dir, lesson)`` (the CLI's), then ``after(v)`` if given (a lesson view made with the new
    code); ``max_runs`` stops after that many checks (for tests and scripts). Returns 0 when the last
    check passed, 1 when it failed; Ctrl-C stops it quietly."""
    import watchfiles
    from .checking import sandbox
    from .checking.checker import check
    from .engine import images
    last_good: dict = {}
    runs = 0
    passed = False
    held = None             # the next save's child, started ahead (interpreter, numpy loaded)
    try:
        changes = None
        while True:
            t = time.perf_counter()
            started = held.release() if held is not None else False
            held = None
            v = check(lesson, folder, out_dir, started=started)
            runs += 1
            passed = v.passed
            print_verdict(v, out_dir, lesson)
            if after is not None:
                after(v)
            now = _preview(v)
            broken = [c.name for c in v.checks
                      if c.kind == "image" and any("not rendered" in m for m in c.messages)]
            if term:
                for name in sorted(set(now) | set(last_good)):
                    img, note = (now[name], "") if name in now else (last_good[name],
                                                                      " (the last render that "
                                                                      "worked)")
                    if name in broken or note or not [c for c in v.checks if c.name == name
                                                      and c.status == "pass"]:
                        show(f"{name}{note}")
                        images.show_in_terminal(img)
            last_good.update(now)
            what = f"after {', '.join(sorted(changes))}" if changes else "first check"
            show(f"[watch] {what}: {'PASS' if passed else 'FAIL'} in "
                 f"{time.perf_counter() - t:.2f} s; watching {folder} (Ctrl-C stops)")
            sys.stdout.flush()
            if max_runs is not None and runs >= max_runs:
                return 0 if passed else 1
            try:
                held = sandbox.start_for(lesson, folder, hold=True)
            except OSError:
                held = None                 # the save starts its own, as check does
            changes = None
            try:
                # an empty batch every GONE_MS: a folder removed just as a check started gives
                # the watcher no event at all (it then watched an emptied folder), so look
                for batch in watchfiles.watch(folder, debounce=DEBOUNCE_MS, step=STEP_MS,
                                              raise_interrupt=False, recursive=False,
                                              rust_timeout=GONE_MS, yield_on_timeout=True):
                    if not folder.is_dir():
                        raise FileNotFoundError(folder)
                    names = {Path(p).name for _, p in batch}
                    if names & set(lesson.student_files):
                        changes = names & set(lesson.student_files)
                        break
                else:
                    return 0 if passed else 1      # the watcher stopped (Ctrl-C)
            except OSError:
                if folder.is_dir():
                    raise
                show(f"[watch] {folder} is gone (deleted or moved): stopped")
                return 1
    except KeyboardInterrupt:
        return 0 if passed else 1
    finally:
        if held is not None:
            held.cancel()
