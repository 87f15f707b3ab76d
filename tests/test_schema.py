"""The scene schema: every committed scene follows it, the README shows it, and each mistake a
user makes in a scene file is an error in the user's terms — file, line, key, given, allowed —
never a bug report or a silent default."""
from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

from playground.checking import lessons
from playground.engine.scene import SceneError

REPO = Path(__file__).resolve().parent.parent
SCENES = sorted(REPO.glob("lessons/*/scenes/*.toml")) + sorted(REPO.glob("lessons/*/figures/*.toml"))
BASE = REPO / "lessons" / "phong-table" / "scenes" / "torus_phong_n5.toml"


@pytest.mark.parametrize("path", SCENES, ids=lambda p: f"{p.parent.parent.name}/{p.stem}")
def test_every_committed_scene_follows_the_schema(path):
    sc = lessons.load_scene(path)
    assert sc.technique == path.parent.parent.name


def test_the_readme_shows_the_schema():
    from playground.cli import schema_markdown
    text = (REPO / "README.md").read_text()
    block = text.split("<!-- scene-schema:start -->\n")[1].split("\n<!-- scene-schema:end -->")[0]
    assert block == schema_markdown()


# (edit of the base scene, words the error must hold, the line it names)
MISTAKES = {
    "mesh_kind": (('kind = "torus"', 'kind = "torsu"'), ["[mesh] kind = 'torsu'", "'torus'"], 9),
    "mesh_key": (("major_radius", "major_radus"), ["has no key 'major_radus'", "'major_radius'"], 10),
    "table_typo": (("[camera]", "[camra]"), ["unknown table [camra]", "'camera'"], 15),
    "material_typo": (("[material]", "[materail]"), ["unknown table [materail]", "'material'"], 25),
    "short_vector": (("direction = [0.5, 1.0, 0.8]", "direction = [0.5, 1.0]"),
                     ["[[lights]] #1 direction", "length 3"], 22),
    "zero_light": (("direction = [0.5, 1.0, 0.8]", "direction = [0, 0, 0]"), ["direction is zero"],
                   22),
    "eye_is_target": (("eye = [0.0, 2.2, 4.0]", "eye = [0.0, 0.0, 0.0]"), ["the same point"], 17),
    "precision": (('precision = "float32"', 'precision = "float64"'),
                  ["precision = 'float64' is not allowed", "'float16', 'float32', 'uint8'"], 34),
    "framebuffer": (('framebuffer = "float32"', 'framebuffer = "uint16"'),
                    ["framebuffer = 'uint16' is not allowed", "'float32', 'uint8'"], 38),
    "exponent_text": (("exponent = 5", 'exponent = "five"'), ["exponent = 'five'", "float"], 27),
    "path_typo": (('path = "pixel"', 'path = "pixle"'), ["path = 'pixle'", "'pixel'"], 37),
    "model_typo": (('model = "phong"', 'model = "phongg"'), ["model = 'phongg'", "'phong'"], 26),
    "size_one": (("size = 1024", "size = 1"), ["size = 1", ">= 2"], 33),
    "colour": (("color = [1.0, 1.0, 1.0]", "colour = [1.0, 1.0, 1.0]"),
               ["has no key 'colour'", "'color'"], 23),
    "negative_colour": (("color = [1.0, 1.0, 1.0]", "color = [1.0, -1.0, 1.0]"), ["color", ">= 0"],
                        23),
    "technique": (('technique = "phong-table"', 'technique = "phong"'), ["technique = 'phong'",
                                                                        "known:"], None),
}


@pytest.mark.parametrize("name", sorted(MISTAKES))
def test_a_mistake_in_a_scene_file_is_the_users_error(name, tmp_path):
    (old, new), words, line = MISTAKES[name]
    text = BASE.read_text()
    assert text.count(old) == 1
    path = tmp_path / "scene.toml"
    path.write_text(text.replace(old, new))
    with pytest.raises(SceneError) as exc:
        lessons.load_scene(path)
    msg = str(exc.value)
    assert msg.startswith(f"{path}:{line}: " if line else f"{path}: "), msg
    for w in words:
        assert w in msg, msg
    r = subprocess.run([sys.executable, "-m", "playground", "validate", str(path)],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 and "Traceback" not in r.stderr and "bug" not in r.stderr, r.stderr
    assert r.stderr.count("\n") == 1 and words[0] in r.stderr
    r = subprocess.run([sys.executable, "-m", "playground", "render", str(path), "-o",
                        str(tmp_path / "x.png")], capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 and words[0] in r.stderr and not (tmp_path / "x.png").exists()


def test_validate_passes_good_files_and_names_each_bad_one(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text(BASE.read_text().replace("[camera]", "[camra]"))
    r = subprocess.run([sys.executable, "-m", "playground", "validate", str(BASE), str(bad)],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 2
    assert re.search(r"^ok: .*torus_phong_n5\.toml", r.stdout, re.M) and "camra" in r.stderr


def test_environment_conventions_are_part_of_the_schema(tmp_path):
    base = REPO / "lessons" / "envmaps" / "scenes" / "mirror_paraboloid.toml"
    if not base.is_file():
        base = sorted((REPO / "lessons" / "envmaps" / "scenes").glob("*.toml"))[0]
    text = base.read_text()
    assert "[map]" in text
    good = tmp_path / "good.toml"
    good.write_text(text.replace("[map]", '[map]\nenvironment_convention = "mitsuba"', 1))
    assert lessons.load_scene(good).extra["map"]["environment_convention"] == "mitsuba"
    bad = tmp_path / "bad.toml"
    bad.write_text(text.replace("[map]", '[map]\nenvironment_convention = "blender"', 1))
    with pytest.raises(SceneError, match="'mitsuba', 'playground', 'threejs'"):
        lessons.load_scene(bad)


def test_a_lesson_scene_that_passed_is_not_validated_again_until_it_or_the_format_changes(
        tmp_path, monkeypatch):
    """``Lesson.scene`` remembers a text that passed (keyed by the text, the engine's schema
    and the lesson's scene_format.py): a later load neither imports the lesson's scene format
    nor msgspec, and gives the same scene; an edited file, or an edited format, is validated
    again, so a mistake is still the user's error."""
    import shutil
    from dataclasses import replace
    monkeypatch.setenv("PLAYGROUND_CACHE", str(tmp_path / "cache"))
    lesson = lessons.get("phong-table")
    copy = tmp_path / "phong-table"
    shutil.copytree(lesson.path, copy, ignore=shutil.ignore_patterns(
        "reference", "figures", "solution", "starter", "__pycache__"))
    mine = replace(lesson, path=copy)
    name = BASE.stem
    first = mine.scene(name)
    assert len(list((tmp_path / "cache" / "valid-scenes").glob("*.ok"))) == 1
    code = ("import os, sys\nfrom dataclasses import replace\nfrom pathlib import Path\n"
            "from playground.checking import lessons\n"
            f"l = replace(lessons.get('phong-table'), path=Path({str(copy)!r}))\n"
            f"sc = l.scene({name!r})\n"
            "print(sorted(m for m in sys.modules if 'msgspec' in m or 'scene_format' in m), "
            "sc.material, sc.lights)")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60,
                       env={**os.environ, "PLAYGROUND_CACHE": str(tmp_path / "cache")})
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip() == f"[] {first.material} {first.lights}"
    # the same text again, from memory and without: the same scene
    assert mine.scene(name) == first
    # an edited file is a new text: validated, the mistake named
    path = copy / "scenes" / f"{name}.toml"
    path.write_text(path.read_text().replace("[material]", "[materail]"))
    with pytest.raises(SceneError, match="unknown table"):
        mine.scene(name)
    # an edited format: the old text is validated again (here a key it no longer allows)
    path.write_text(BASE.read_text())
    fmt = copy / "scene_format.py"
    fmt.write_text(fmt.read_text() + "\n\nclass Material(schema.Table, kw_only=True):\n"
                   "    pass\n\n\nSCENE_TABLES = {**SCENE_TABLES, 'material': Material}\n")
    for module in (mine.package, mine.package + ".scene_format"):   # the copy's, loaded anew
        monkeypatch.delitem(sys.modules, module, raising=False)
    with pytest.raises(SceneError, match="has no key"):
        mine.scene(name)
