"""The disk cache of the scenes' environment maps: the same texels as building them, read-only,
found again from disk, and a new key whenever the code that makes them changes."""
import sys
import types

import numpy as np
import pytest

from playground.engine import cache
from playground.optics import environment, mapbuild


@pytest.fixture
def fresh(tmp_path, monkeypatch):
    monkeypatch.setenv("PLAYGROUND_CACHE", str(tmp_path))
    cache._MEMORY.clear()
    yield tmp_path
    cache._MEMORY.clear()


def test_environment_map_is_the_built_map_kept_on_disk(fresh, monkeypatch):
    built = mapbuild.build("cube", environment.soft_sun_environment, 8, 2)
    got = cache.environment_map("cube", environment.soft_sun_environment, 8, 2)
    assert np.array_equal(got, built) and not got.flags.writeable
    assert len(list((fresh / "environment-map").glob("*.npy"))) == 1
    cache._MEMORY.clear()
    monkeypatch.setattr(mapbuild, "build", lambda *a, **k: pytest.fail("built again"))
    assert np.array_equal(cache.environment_map("cube", environment.soft_sun_environment, 8, 2),
                          built)


def test_a_changed_environment_module_is_a_new_key(fresh, tmp_path):
    """An environment function whose module's text changes gets a new entry, not the old map."""
    def module(text, value):
        path = tmp_path / f"env_{value}.py"
        path.write_text(text)
        mod = types.ModuleType("env_under_test")
        mod.__file__ = str(path)
        exec(compile(text, str(path), "exec"), mod.__dict__)
        sys.modules["env_under_test"] = mod
        mod.glow.__module__ = "env_under_test"
        return mod
    try:
        src = "import numpy as np\ndef glow(d):\n    return np.full(d.shape, {v})\n"
        one = module(src.format(v=1.0), 1)
        a = cache.environment_map("paraboloid", one.glow, 4, 1)
        two = module(src.format(v=2.0), 2)
        cache.code_digest.cache_clear()
        b = cache.environment_map("paraboloid", two.glow, 4, 1)
        assert a.max() == 1.0 and b.max() == 2.0
        assert len(list((fresh / "environment-map").glob("*.npy"))) == 2
    finally:
        sys.modules.pop("env_under_test", None)
        cache.code_digest.cache_clear()


def test_a_closure_is_built_not_cached(fresh):
    level = 3.0
    got = cache.environment_map("cube", lambda d: np.full(d.shape, level), 4, 1)
    assert np.allclose(got, 3.0)
    assert not (fresh / "environment-map").exists()


def test_a_rotated_or_unguarded_map_is_a_key_of_its_own(fresh):
    """The frame and the guard band are part of the key: each map is the one built so."""
    env = environment.default_environment
    turn = np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]])
    plain = cache.environment_map("sphere", env, 8, 2)
    turned = cache.environment_map("sphere", env, 8, 2, eye_to_world=turn)
    bare = cache.environment_map("paraboloid", env, 8, 2, guard=False)
    assert np.array_equal(turned, mapbuild.build("sphere", env, 8, 2, True, turn))
    assert np.array_equal(bare, mapbuild.build("paraboloid", env, 8, 2, False))
    assert not np.array_equal(plain, turned)
    assert len(list((fresh / "environment-map").glob("*.npy"))) == 3


def test_files_digest_follows_each_files_bytes_and_name():
    """cache.files_digest: the same files give the same digest; an edit (of the same size
    too), a missing file and another name each give another."""
    import os
    import tempfile
    from pathlib import Path
    d = Path(tempfile.mkdtemp())
    (d / "a.py").write_text("x = 1\n")
    (d / "b.py").write_text("x = 1\n")
    first = cache.files_digest([d / "a.py"])
    assert cache.files_digest([d / "a.py"]) == first
    assert cache.files_digest([d / "b.py"]) != first                 # the name counts
    assert cache.files_digest([d / "a.py", d / "gone.py"]) != first
    (d / "a.py").write_text("x = 2\n")                               # the same size
    os.utime(d / "a.py", ns=(1, 1))                                  # another time
    assert cache.files_digest([d / "a.py"]) != first
