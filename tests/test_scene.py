"""Scene files: every documented key, and clear errors for malformed files."""
import pytest

from playground.checking import lessons
from playground.engine import scene


def test_lesson_scenes_load():
    for lesson in lessons.all_lessons():
        for name in lesson.scenes:
            sc = lesson.scene(name)
            assert sc.technique == lesson.id and sc.width > 0 and sc.mesh["kind"]


@pytest.mark.parametrize("text, match", [
    ("technique = 'x'\n[mesh\nkind='sphere'", "not valid TOML"),
    ("[mesh]\nkind = 'sphere'", "technique"),
    ("technique = 'x'", r"\[mesh\]"),
    ("technique = 'x'\n[output]\nwidth = 0\n[mesh]\nkind='sphere'", "width/height"),
    ("technique = 'x'\n[output]\nwidth = 'big'\n[mesh]\nkind='sphere'", "malformed"),
])
def test_malformed_scenes_are_explained(tmp_path, text, match):
    p = tmp_path / "bad.toml"
    p.write_text(text)
    with pytest.raises(scene.SceneError, match=match) as e:
        scene.load(p)
    assert "bad.toml" in str(e.value)


def test_missing_scene_file(tmp_path):
    with pytest.raises(scene.SceneError, match="no such scene file"):
        scene.load(tmp_path / "nope.toml")
