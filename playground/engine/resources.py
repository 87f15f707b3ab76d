"""Who owns the GL objects: every texture, target and geometry counts itself made and released
(:func:`live_objects`, which tests/test_gpu_memory.py holds flat over hundreds of renders), and
:func:`kept` keeps what a lesson's passes need on every render (tables, maps) as long as the
arrays they were made from live."""
from __future__ import annotations

_LIVE: dict = {}                  # GL-owning object kind -> how many are made and not released


def _made(obj) -> None:
    _LIVE[type(obj).__name__] = _LIVE.get(type(obj).__name__, 0) + 1


def _released(obj) -> bool:
    """Count a release once; False if ``obj`` was released already (release is idempotent)."""
    if getattr(obj, "_released", False):
        return False
    obj._released = True
    _LIVE[type(obj).__name__] -= 1
    return True


def live_objects() -> dict:
    """How many textures, targets and geometries are made and not yet released, by kind: a
    render that leaves this as it found it leaks no GL object (tests/test_gpu_memory.py)."""
    return {k: v for k, v in _LIVE.items() if v}


_KEPT: dict = {}           # key -> (weak references to the pins, value); order = recency
KEPT_GPU = 32


def kept(key, make, pins=()):
    """What ``make()`` returns — GL objects (a texture, a tuple of textures and plain values) —
    made once for the hashable ``key`` and kept: what a lesson's passes need again on every
    render and is fixed by its key (tables, maps), so that a re-render draws instead of
    uploading. ``pins`` are objects (a student's returned arrays) whose identity belongs to the
    key: the entry lives only as long as they do (weak references; an entry whose pins are gone
    is released at the next call, so no id is mistaken for a later object's). At most
    :data:`KEPT_GPU` entries: the least recently used is released. Kept objects are not a
    caller's to release."""
    import weakref
    for k in [k for k, (refs, _) in _KEPT.items() if any(r() is None for r in refs)]:
        _release_all(_KEPT.pop(k)[1])
    full = (key, tuple(id(p) for p in pins))
    hit = _KEPT.pop(full, None)
    if hit is None:
        hit = (tuple(weakref.ref(p) for p in pins), make())
        while len(_KEPT) >= KEPT_GPU:
            _release_all(_KEPT.pop(next(iter(_KEPT)))[1])
    _KEPT[full] = hit
    return hit[1]


def _release_all(value) -> None:
    for obj in value if isinstance(value, tuple) else (value,):
        if hasattr(obj, "release"):
            obj.release()
