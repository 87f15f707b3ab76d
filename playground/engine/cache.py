"""A disk cache for arrays that are slow to compute and fully determined by their inputs (a
brute-force prefiltered map: seconds in float64, the same bytes every time): one ``.npy`` file
per key under ``$PLAYGROUND_CACHE`` or ``out/cache/`` of the checkout, written atomically, plus a
copy in memory. Where the folder cannot be written (a read-only sandbox) it computes, as without
a cache. Keys name everything the array depends on (source, lobe, resolution, method and the
code's version), so a stale entry cannot be found by a changed question."""
from __future__ import annotations

import functools
import hashlib
import json
import os
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2] / "out" / "cache"
_MEMORY: dict = {}
KEPT = 64                          # arrays kept in memory (the oldest go first)
ON_DISK = 256                      # files kept per namespace: a live loop's maps, one set a save,
#                                    must not fill the disk (the least recently written go first)


def folder() -> Path:
    return Path(os.environ.get("PLAYGROUND_CACHE") or ROOT)


def digest(key: dict) -> str:
    return hashlib.sha256(json.dumps(key, sort_keys=True, default=repr).encode()).hexdigest()[:32]


def cached(namespace: str, key: dict, compute, volatile: bool = False) -> np.ndarray:
    """``compute()``'s array for ``key``: from memory, from the disk, or computed and kept.
    ``volatile``: an array made from a student's code (a live loop's maps, one set a save),
    whose namespace lets go of old files all the time; that says nothing of the truth the
    cache holds (:func:`marked`)."""
    name = f"{namespace}/{digest(key)}"
    if name in _MEMORY:
        return _MEMORY[name]
    path = folder() / f"{name}.npy"
    try:
        value = np.load(path, allow_pickle=False)
    except (OSError, ValueError):
        value = np.asarray(compute())
        _store(path, value, volatile)
    if len(_MEMORY) >= KEPT:
        _MEMORY.pop(next(iter(_MEMORY)))
    _MEMORY[name] = value
    return value


def _store(path: Path, value: np.ndarray, volatile: bool = False) -> None:
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=path.parent, suffix=".tmp")
        with os.fdopen(fd, "wb") as f:
            np.save(f, value, allow_pickle=False)
        os.chmod(tmp, 0o644)       # mkstemp's 0600 would hide it from the grader's sandbox uid
        os.replace(tmp, path)
        _prune(path.parent, signal=not volatile)
    except OSError:
        pass                       # a read-only folder: the value is still returned


def marked(namespace: str, key: dict, since_pruned: bool = False) -> bool:
    """Whether :func:`mark` was called for ``key``: a yes/no answer kept on disk (a scene file
    that passed its schema, see :meth:`playground.checking.lessons.Lesson.scene`).
    ``since_pruned``: only a mark made after the cache last let go of an array that was not
    volatile (:func:`cached`), for a mark that vouches for what the cache holds (the grader's
    warm-up)."""
    path = folder() / namespace / f"{digest(key)}.ok"
    try:
        made = path.stat().st_mtime_ns
    except OSError:
        return False
    try:
        return not since_pruned or made > (folder() / PRUNED).stat().st_mtime_ns
    except OSError:
        return True                # nothing was ever let go


def mark(namespace: str, key: dict) -> None:
    """Remember ``key`` as an empty file (nothing where the folder cannot be written)."""
    path = folder() / namespace / f"{digest(key)}.ok"
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        path.touch()
        os.chmod(path, 0o644)
        _prune(path.parent, "*.ok")
    except OSError:
        pass


PRUNED = "pruned"                  # touched whenever the cache lets go of arrays of the truth


def _prune(namespace: Path, pattern: str = "*.npy", signal: bool = False) -> None:
    """Over :data:`ON_DISK` files, let go of the least recently written down to three quarters
    of it: the files are counted at every store but their times read only then (a namespace
    that a live loop keeps full had read 256 times at every store, 4 ms each, 14 a glossy
    check after an edit); counted with os.scandir, which builds no Path a file."""
    suffix = pattern.removeprefix("*")
    with os.scandir(namespace) as entries:
        names = [e.name for e in entries if e.name.endswith(suffix)]
    if len(names) <= ON_DISK:
        return
    files = sorted((namespace / n for n in names), key=_written)
    old = files[:len(files) - ON_DISK * 3 // 4]
    for f in old:
        f.unlink(missing_ok=True)
    if signal:
        (namespace.parent / PRUNED).touch()


def _written(path: Path) -> int:
    try:
        return path.stat().st_mtime_ns
    except OSError:
        return 0                   # gone already (another process let go of it)


def files_digest(paths) -> str:
    """A digest of files, their names and bytes (a missing one counted as missing), read once a
    process for each size and time a file has: an edited file is a new digest, an unchanged
    one costs a stat."""
    return _files_digest(tuple(_stamp(Path(p)) for p in paths))


def _stamp(path: Path) -> tuple:
    try:
        st = path.stat()
        return str(path), st.st_mtime_ns, st.st_size
    except OSError:
        return str(path), None, None


@functools.lru_cache(maxsize=64)
def _files_digest(stamps: tuple) -> str:
    h = hashlib.sha256()
    for path, _, size in stamps:
        try:
            data = Path(path).read_bytes() if size is not None else b"<none>"
        except OSError:
            data = b"<unreadable>"      # whoever needs the file says so, naming it
        h.update(f"{path}\0".encode() + data + b"\0")
    return h.hexdigest()


@functools.lru_cache(maxsize=64)
def code_digest(*modules) -> str:
    """A digest of the source files of ``modules``: part of a key whose array that code makes,
    so an edited function is a new key, never a stale hit (read once a process: the code that
    runs is the code loaded)."""
    return hashlib.sha256(b"".join(Path(m.__file__).read_bytes() for m in modules)).hexdigest()[:16]


def environment_map(kind: str, env, res: int, samples: int = 2, guard: bool = True,
                    eye_to_world=None) -> np.ndarray:
    """:func:`playground.optics.mapbuild.build` of an environment function, kept on disk and in
    memory, read-only: the lessons' scene maps are float64 evaluations of 0.1–0.2 s each that a
    check, and every grade child, would otherwise repeat. Keyed by the function's name and the
    code of its module and of the map builder; a closure (a lat-long file's, whose bytes could
    change under any name) is built each time."""
    from ..optics import envmap, mapbuild
    module = sys.modules.get(env.__module__)

    def build():
        return mapbuild.build(kind, env, int(res), samples, guard, eye_to_world)
    if "<" in env.__qualname__ or module is None:
        out = build()
    else:
        key = {"kind": kind, "environment": f"{env.__module__}.{env.__qualname__}",
               "res": int(res), "samples": int(samples), "guard": bool(guard),
               "eye_to_world": None if eye_to_world is None else
               np.asarray(eye_to_world, dtype=np.float64).ravel().tolist(),
               "code": code_digest(module, envmap, mapbuild)}
        out = cached("environment-map", key, build)
    out.setflags(write=False)
    return out
