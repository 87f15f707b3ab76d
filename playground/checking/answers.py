"""Truth as data: the answers of a lesson's truth functions, recorded for the student pack.

A lesson's checks ask its truth (``truth.py``) only about inputs the lesson itself fixes — its
scenes and its probes — so the answers can be recorded and replayed. ``playground export-student``
records them (:mod:`.recording`: the checks run on the solution, the starter and every submission
in ``tests/submissions/LESSON``, so that the truth and the mistake models a check consults are
reached) into the pack's ``lessons/LESSON/reference/answers.npz``, and the pack's ``truth.py`` is
a stub that replays them (:func:`stub_source`): the pack carries the answers to its probes, never
code that computes them, so no solution can be copied out of it. The instructor's copy and the
grader always compute the truth.

Each function the checks call is marked :func:`recorded`. A call is keyed by the lesson, the
function and a digest of its arguments, floats rounded to float32: numpy's float64 results differ
in the last bits between CPUs (SIMD paths), float32 hides that. A result may hold arrays, numbers,
strings, lists, tuples, dicts and callables: a callable without arguments (a lazily built mistake
model) is evaluated when recording; one with arguments records the calls made of it.
"""
from __future__ import annotations

import functools
import hashlib
import inspect
import json
import sys
from pathlib import Path

import numpy as np

FILE = "answers.npz"              # in the lesson's reference/ folder


class AnswerMissing(LookupError):
    """The student pack has no recorded answer for this call."""


class _State:
    recorder: "Recorder | None" = None
    depth = 0                     # only the outermost recorded call is recorded


_state = _State()


def recorded(fn=None, *, missing=None):
    """Mark a truth function whose answers the student pack replays. ``missing``: what the pack
    answers for inputs it has no recording of (e.g. ``dict`` for a mistake model: no hint, the
    numbers alone); by default that is :class:`AnswerMissing`."""
    if fn is None:
        return lambda f: recorded(f, missing=missing)
    if missing is not None and missing not in (dict, list, tuple):
        raise ValueError("missing= is dict, list or tuple (the student pack's stub names it)")
    name = fn.__name__

    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        if _state.depth:
            return fn(*args, **kwargs)
        lesson = fn.__module__.split(".")[0]
        _state.depth += 1
        try:
            value = fn(*args, **kwargs)
        finally:
            _state.depth -= 1
        rec = _state.recorder
        if rec is None:
            return value
        key = call_key(f"{lesson}.{name}", args, kwargs)
        node, live = rec.encode(value, key)
        rec.calls[key] = node
        return live

    wrapper.__recorded__ = True
    wrapper.__missing__ = missing
    return wrapper


def replay(module: str, name: str, missing=None):
    """The student pack's stand-in for truth function ``name`` of the stub module ``module``."""
    lesson = module.split(".")[0]

    def stand_in(*args, **kwargs):
        store = Store.for_module(module)
        key = call_key(f"{lesson}.{name}", args, kwargs)
        if store is None or key not in store.calls:
            if missing is not None:
                return missing()
            raise AnswerMissing(_missing(name, store))
        return store.value(key)

    stand_in.__name__ = stand_in.__qualname__ = name
    return stand_in


def model(fn, *args, **kwargs):
    """A mistake model's prediction, or None where the student pack has no recording of it: the
    check then names no cause and gives the numbers."""
    try:
        return fn(*args, **kwargs)
    except AnswerMissing:
        return None


def _missing(name, store) -> str:
    where = store.path if store is not None else "reference/" + FILE
    return ("not checked here: the student pack holds the answers for the inputs and table "
            "sizes the lesson asks for, not for these (a table larger than asked for?), so the "
            f"grader, which computes them, checks this part (no recorded answer for {name}() in "
            f"{where}; if you changed no lesson file, export the pack again).")


# ---- keys ----------------------------------------------------------------------------------------
def call_key(name: str, args, kwargs) -> str:
    h = hashlib.sha1()
    _feed(h, (args, sorted(kwargs.items())))
    return f"{name}:{h.hexdigest()[:20]}"


def _feed(h, x) -> None:
    if isinstance(x, np.ndarray) or isinstance(x, np.generic):
        a = np.asarray(x)
        if a.dtype.kind in "fc":
            a = a.astype(np.float32)
        h.update(f"a{a.dtype.str}{a.shape}".encode())
        h.update(np.ascontiguousarray(a).tobytes())
    elif isinstance(x, bool) or x is None:
        h.update(repr(x).encode())
    elif isinstance(x, float):
        h.update(b"f" + np.float32(x).tobytes())
    elif isinstance(x, (int, str)):
        h.update(f"{type(x).__name__}{x!r}".encode())
    elif isinstance(x, (list, tuple)):
        h.update(f"{type(x).__name__}{len(x)}[".encode())
        for item in x:
            _feed(h, item)
        h.update(b"]")
    elif isinstance(x, dict):
        h.update(f"d{len(x)}{{".encode())
        for k in sorted(x, key=repr):
            _feed(h, k)
            _feed(h, x[k])
        h.update(b"}")
    elif hasattr(x, "to_dict"):               # a scene
        _feed(h, x.to_dict())
    else:
        raise TypeError(f"a recorded truth function got an argument of type {type(x).__name__}, "
                        "which has no stable key; pass arrays, numbers, strings or scenes")


# ---- recording -----------------------------------------------------------------------------------
class Recorder:
    def __init__(self):
        self.calls: dict = {}
        self.arrays: list = []
        self._index: dict = {}

    def array(self, a) -> int:
        # kept exactly: a replayed table may be an input of another recorded call (the shader
        # probe's), whose key must then be the one recorded
        a = np.ascontiguousarray(a)
        digest = hashlib.sha1(f"{a.dtype.str}{a.shape}".encode() +
                              np.ascontiguousarray(a).tobytes()).hexdigest()
        if digest not in self._index:
            self._index[digest] = len(self.arrays)
            self.arrays.append(np.array(a))
        return self._index[digest]

    def encode(self, value, key):
        """(JSON node, the value the caller gets): callables become recording ones."""
        if isinstance(value, np.ndarray):
            uv = _outer_factors(value)
            if uv is not None:                 # a separable table (T1 = F·D): two vectors
                return {"outer": [self.array(uv[0]), self.array(uv[1])]}, value
            return {"a": self.array(value)}, value
        if isinstance(value, np.generic):
            value = value.item()
        if value is None or isinstance(value, (bool, int, float, str)):
            return {"v": value}, value
        if isinstance(value, (list, tuple)):
            pairs = [self.encode(x, f"{key}/{i}") for i, x in enumerate(value)]
            return {"l" if isinstance(value, list) else "t": [p[0] for p in pairs]}, \
                type(value)(p[1] for p in pairs)
        if isinstance(value, dict):
            items = [(self.encode(k, key)[0], self.encode(v, f"{key}/{i}"))
                     for i, (k, v) in enumerate(value.items())]
            return {"d": [[k, v[0]] for k, v in items]}, \
                dict(zip(value.keys(), (v[1] for _, v in items)))
        if callable(value):
            if not _takes_arguments(value):          # a lazy model: evaluated now
                node, live = self.encode(value(), key + "()")
                return {"thunk": node}, (lambda: live)
            sub = key + "#"

            def recording(*args, **kwargs):
                k = call_key(sub, args, kwargs)
                node, live = self.encode(value(*args, **kwargs), k)
                self.calls[k] = node
                return live
            return {"fn": sub}, recording
        raise TypeError(f"{key}: a recorded truth function returned a {type(value).__name__}; "
                        "the store holds arrays, numbers, strings, lists, tuples, dicts and "
                        "callables")

    def save(self, path: Path, made_from: dict) -> Path:
        index = json.dumps({"made_from": made_from, "calls": self.calls}, sort_keys=True)
        payload = {"index": np.array(index)}
        payload.update({f"a{i}": a for i, a in enumerate(self.arrays)})
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_name(path.stem + ".tmp.npz")
        np.savez_compressed(tmp, **payload)
        tmp.replace(path)
        return path


def _outer_factors(a):
    """(u, v) with a = outer(u, v) to a few float64 ulps, for a 2-D float table; else None."""
    if a.ndim != 2 or a.dtype.kind != "f" or min(a.shape) < 2 or not np.isfinite(a).all():
        return None
    i, j = np.unravel_index(int(np.argmax(np.abs(a))), a.shape)
    if a[i, j] == 0:
        return None
    u, v = a[:, j], a[i, :] / a[i, j]
    back = np.outer(u, v).astype(a.dtype)
    return (u, v) if np.allclose(back, a, rtol=1e-13, atol=1e-300) else None


def _takes_arguments(fn) -> bool:
    try:
        sig = inspect.signature(fn)
    except (TypeError, ValueError):
        return True
    return any(p.default is p.empty and p.kind in (p.POSITIONAL_ONLY, p.POSITIONAL_OR_KEYWORD)
               for p in sig.parameters.values())


class recording:
    """``with recording() as rec:`` every outermost recorded call is kept in ``rec``."""

    def __enter__(self) -> Recorder:
        self.rec, self.before = Recorder(), _state.recorder
        _state.recorder = self.rec
        return self.rec

    def __exit__(self, *exc):
        _state.recorder = self.before
        return False


def is_recording() -> bool:
    """Whether answers are being recorded now: a cache in front of a recorded truth function
    must then call it (an answer taken from the cache would be missing from the pack)."""
    return _state.recorder is not None


# ---- replay --------------------------------------------------------------------------------------
class Store:
    _loaded: dict = {}

    def __init__(self, path: Path):
        self.path = path
        with np.load(path, allow_pickle=False) as z:
            self.arrays = {k: z[k] for k in z.files if k != "index"}
            self.index = json.loads(str(z["index"]))
        for a in self.arrays.values():
            a.setflags(write=False)
        self.calls = self.index["calls"]

    @classmethod
    def for_module(cls, module: str) -> "Store | None":
        """The store of the lesson whose package holds ``module``; None where there is none."""
        package = sys.modules.get(module.split(".")[0])
        paths = getattr(package, "__path__", None)
        return cls.at(Path(list(paths)[0]) / "reference" / FILE) if paths else None

    @classmethod
    def at(cls, path: Path) -> "Store | None":
        """The store in file ``path``, read once; None where there is none (or it is unreadable)."""
        if path not in cls._loaded:
            try:
                cls._loaded[path] = Store(path) if path.is_file() else None
            except (OSError, ValueError, KeyError):
                cls._loaded[path] = None
        return cls._loaded[path]

    def value(self, key: str):
        return self._decode(self.calls[key])

    def _decode(self, node):
        if "a" in node or "outer" in node:
            return self.arrays[f"a{node['a']}"] if "a" in node else \
                np.outer(*(self.arrays[f"a{i}"] for i in node["outer"]))
        if "v" in node:
            return node["v"]
        if "l" in node:
            return [self._decode(x) for x in node["l"]]
        if "t" in node:
            return tuple(self._decode(x) for x in node["t"])
        if "d" in node:
            return {_hashable(self._decode(k)): self._decode(v) for k, v in node["d"]}
        if "thunk" in node:
            inner = node["thunk"]
            return lambda: self._decode(inner)
        sub = node["fn"]

        def replayed(*args, **kwargs):
            k = call_key(sub, args, kwargs)
            if k not in self.calls:
                raise AnswerMissing(_missing(sub.split(".", 1)[-1].split(":")[0], self))
            return self._decode(self.calls[k])
        return replayed


def _hashable(x):
    return tuple(_hashable(i) for i in x) if isinstance(x, list) else x


# ---- the pack's stub -----------------------------------------------------------------------------
def stub_source(lesson) -> str:
    """The student pack's truth.py for ``lesson``: its constants (hint texts, mistake names) as
    literals, and a :func:`replay` stand-in for every recorded function. ValueError naming what
    cannot be stubbed: a public function that is not recorded, a constant that is no literal."""
    mod = lesson.module("truth")
    lines = [f'"""Lesson {lesson.id}, the truth, as the student pack holds it: the answers to the '
             'lesson\'s own\ninputs (reference/answers.npz), replayed; no code that computes '
             'them."""',
             "from playground.checking.answers import replay", ""]
    problems = []
    for name, value in vars(mod).items():
        if name.startswith("_") or inspect.ismodule(value) or name == "annotations":
            continue
        if callable(value) and getattr(value, "__module__", None) != mod.__name__:
            continue                                  # imported helpers (normalize, …)
        if getattr(value, "__recorded__", False):
            missing = value.__missing__
            lines.append(f"{name} = replay(__name__, {name!r}" +
                         (f", missing={missing.__name__})" if missing is not None else ")"))
        elif callable(value):
            problems.append(f"{name}() is not marked @answers.recorded")
        else:
            text = repr(value)
            try:
                ok = _literal(value) and eval(text, {}) == value   # noqa: S307 (our own repr)
            except Exception:                                      # noqa: BLE001
                ok = False
            if ok:
                lines.append(f"{name} = {text}")
            else:
                problems.append(f"{name} is not a literal (a {type(value).__name__})")
    if problems:
        raise ValueError(f"{lesson.path / 'truth.py'}: cannot make the student pack's stub: "
                         + "; ".join(problems))
    return "\n".join(lines) + "\n"


def _literal(x) -> bool:
    if x is None or isinstance(x, (bool, int, float, str)):
        return True
    if isinstance(x, (list, tuple, set, frozenset)):
        return all(_literal(i) for i in x)
    if isinstance(x, dict):
        return all(_literal(k) and _literal(v) for k, v in x.items())
    return False
