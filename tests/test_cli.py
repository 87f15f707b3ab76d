"""The command line as a user meets it: exit codes, JSON schema, files written, no tracebacks."""
import json
import subprocess
import sys

import numpy as np
import pytest

from playground.engine import images
from playground import cli
from playground.checking import lessons
from lesson_helpers import full_marks

FULL = full_marks("phong-table")  # phong-table's points, every scene's image included

SOLUTION = lessons.get("phong-table").solution_dir
SCENE = lessons.get("phong-table").path / "scenes" / "torus_phong_n5.toml"


def pg(*args, cwd=None):
    r = subprocess.run([sys.executable, "-m", "playground", *map(str, args)], capture_output=True,
                       text=True, cwd=cwd, timeout=120)
    assert "Traceback" not in r.stdout + r.stderr, r.stdout + r.stderr
    return r


def test_list_and_doctor():
    r = pg("list")
    assert r.returncode == 0 and "phong-table" in r.stdout
    assert f"({len(lessons.get('phong-table').scenes)} scenes, 1 held back from the student " \
           "pack; edit: phong.py, phong.frag)" in r.stdout
    r = pg("doctor")
    assert r.returncode == 0
    assert "renderer" in r.stdout and "mesa_version" in r.stdout and "seamless_cube_map" in r.stdout
    assert "float readback     ok" in r.stdout


def test_check_json_schema_and_pictures(tmp_path):
    r = pg("check", "phong-table", SOLUTION, "--json", "-o", tmp_path)
    assert r.returncode == 0, r.stderr
    v = json.loads(r.stdout)
    assert v["lesson"] == "phong-table" and v["passed"] is True
    assert v["score"] == v["max_score"] == FULL
    names = [c["name"] for c in v["checks"]]
    assert names[:3] == ["table", "texcoords", "shader"]
    img = next(c for c in v["checks"] if c["kind"] == "image")
    for key in ("mean", "rms", "max", "max_at", "percent_over_fail"):
        assert key in img["figures"]
    pic = images.read(img["images"]["compare"])
    sc = lessons.get("phong-table").scene(img["name"].split(": ")[1])
    assert 3 * sc.width < pic.shape[1] < 4 * sc.width   # yours | reference | error: it passes
    assert img["figures"].get("flip_mean") is None      # FLIP is for images that do not pass
    wrong = lessons.REPO / "tests" / "submissions" / "phong-table" / "light_reversed"
    v = json.loads(pg("check", "phong-table", wrong, "--json", "-o", tmp_path / "w").stdout)
    img = next(c for c in v["checks"] if c["kind"] == "image" and c["status"] == "fail")
    assert isinstance(img["figures"]["flip_mean"], float)
    sc = lessons.get("phong-table").scene(img["name"].split(": ")[1])
    assert images.read(img["images"]["compare"]).shape[1] > 4 * sc.width   # … | FLIP


def test_timings_say_where_the_check_went_and_add_up(tmp_path):
    """`--timings` prints each phase of the check, in order, and `--json` holds the same: every
    phase of check() present, none negative, and together (less what came before the check)
    the check's own seconds, within the rounding and the verdict's assembly."""
    r = pg("check", "phong-table", SOLUTION, "--timings", "-o", tmp_path)
    assert r.returncode == 0, r.stderr
    lines = r.stdout.split("timings, from the import of playground.cli")[1].splitlines()[1:]
    assert [ln.split(" s  ", 1)[1] for ln in lines][-3:] == [
        "numeric checks", f"{len(lessons.get('phong-table').scenes)} scenes drawn and compared",
        "the pictures' tail"]
    v = json.loads(pg("check", "phong-table", SOLUTION, "--json", "-o", tmp_path).stdout)
    t = v["timings"]
    assert list(t)[0].startswith("before the check") and "waited for the student's Python" in t
    assert all(s >= 0 for s in t.values())
    inside = sum(t.values()) - next(iter(t.values()))
    assert abs(inside - v["seconds"]) < 0.01, (inside, v["seconds"])


def test_every_image_check_names_its_pictures_and_an_unwritable_folder_is_one_paragraph(
        tmp_path):
    """The pictures are written by a thread while the next scene renders: every image check
    still names its own two files, each holding its own scene; a folder that cannot be written
    is one paragraph naming the file, exit code 2, no traceback."""
    v = json.loads(pg("check", "phong-table", SOLUTION, "--json", "-o", tmp_path).stdout)
    shots = [c for c in v["checks"] if c["kind"] == "image"]
    assert len(shots) == len(lessons.get("phong-table").scenes)
    for c in shots:
        scene = c["name"].split(": ")[1]
        assert c["images"]["compare"].endswith(f"{scene}.png")
        assert c["images"]["yours"].endswith(f"{scene}_yours.exr")
        sc = lessons.get("phong-table").scene(scene)
        assert images.read(c["images"]["yours"], raw=True).shape[:2] == (sc.height, sc.width)
    (tmp_path / "file").write_text("")
    r = pg("check", "phong-table", SOLUTION, "-o", tmp_path / "file" / "pictures")
    assert r.returncode == 2 and r.stderr.count("\n") <= 2, r.stderr
    assert "file/pictures: the pictures cannot be written there" in r.stderr
    assert "--no-images" in r.stderr


def test_a_check_writes_every_picture_once_and_imports_no_logging(tmp_path):
    """The pictures' writer thread: every job runs once, a failed one raises in the caller's
    thread at result(), close() waits for all — and writes what is left itself, beside the
    thread (here the thread's job waits for the last one, which only close() can reach in
    time); and a whole check imports neither concurrent.futures nor logging (10–12 ms of
    every check, for one thread)."""
    import threading
    import time
    from playground.checking.checker import _Writer
    writer, done, gate = _Writer(), [], threading.Event()
    first = writer.submit(lambda: done.append("first") if gate.wait(20) else None)
    jobs = [writer.submit(done.append, i) for i in range(5)]
    broken = writer.submit(lambda: 1 / 0)
    writer.submit(gate.set)
    t = time.perf_counter()
    writer.close()
    assert time.perf_counter() - t < 10
    assert sorted(done, key=str) == [0, 1, 2, 3, 4, "first"]
    assert [j.result() for j in [first, *jobs]] == [None] * 6
    with pytest.raises(ZeroDivisionError):
        broken.result()
    code = ("import sys; from playground import cli\n"
            f"cli.main(['check', 'phong-table', {str(SOLUTION)!r}, '-o', {str(tmp_path)!r}])\n"
            "print(sorted(m for m in sys.modules if m.split('.')[0] in "
            "('logging', 'concurrent')))")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0 and r.stdout.strip().splitlines()[-1] == "[]", r.stdout + r.stderr
    assert list(tmp_path.glob("*.png"))


def test_check_failure_exit_code_and_text(tmp_path):
    r = pg("check", "phong-table", lessons.get("phong-table").path / "starter", "-o", tmp_path)
    assert r.returncode == 1
    assert "FAIL" in r.stdout and "T(c = 1.0) should be 1" in r.stdout


def test_bad_usage_exit_2():
    assert pg("check", "no-such-lesson", SOLUTION).returncode == 2
    assert pg("frobnicate").returncode == 2
    r = pg("render", "missing.toml", "-o", "x.png")
    assert r.returncode == 2 and "missing.toml" in r.stderr


@pytest.mark.parametrize("ext", ["exr", "png"])
def test_render_any_scene(tmp_path, ext):
    out = tmp_path / f"torus.{ext}"
    r = pg("render", SCENE, "-o", out)
    assert r.returncode == 0, r.stderr
    img = images.read(out)
    assert img.shape[:2] == (128, 128) and img.max() > 0.5
    if ext == "exr":
        ref = images.read(lessons.get("phong-table").reference_dir / "torus_phong_n5.exr")
        assert np.abs(img[..., :3] - ref[..., :3]).max() < 2e-3


def test_render_own_scene_with_perspective_camera(tmp_path):
    text = SCENE.read_text().replace('projection = "orthographic"', 'projection = "perspective"\n'
                                     'fov_y = 35.0').replace("width = 128", "width = 160")
    (tmp_path / "mine.toml").write_text(text)
    r = pg("render", tmp_path / "mine.toml", "-o", tmp_path / "mine.exr")
    assert r.returncode == 0, r.stderr
    assert images.read(tmp_path / "mine.exr").shape[:2] == (128, 160)


def test_version_size_and_bad_folders(tmp_path):
    r = pg("--version")
    assert r.returncode == 0 and r.stdout.startswith("playground ")
    r = pg("check", "phong-table", tmp_path / "nothing-here")
    assert r.returncode == 2 and r.stdout == "" and r.stderr.count("\n") == 1, r.stdout + r.stderr
    assert "is not a folder" in r.stderr and "starter" in r.stderr
    (tmp_path / "file.txt").write_text("x")
    assert pg("check", "phong-table", tmp_path / "file.txt").returncode == 2
    scene = lessons.get("phong-table").path / "scenes" / "torus_phong_n5.toml"
    r = pg("render", scene, "-o", tmp_path / "wide.exr", "--size", "96x40")
    assert r.returncode == 0, r.stderr
    assert images.read(tmp_path / "wide.exr").shape[:2] == (40, 96)
    r = pg("render", scene, "-o", tmp_path / "bad.exr", "--size", "96")
    assert r.returncode == 2 and "1920x1080" in r.stderr


def test_a_closed_pipe_ends_quietly():
    """`playground … | head`: no 'Broken pipe' error, no traceback."""
    p = subprocess.Popen([sys.executable, "-m", "playground", "check", "phong-table",
                          str(lessons.get("phong-table").path / "starter"), "--no-images"],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    p.stdout.read(10)
    p.stdout.close()                 # the reader goes away while the verdict is still printed
    err = p.stderr.read().decode()
    assert p.wait(timeout=120) == 1 and err == "", err


def test_term_shows_every_picture(tmp_path):
    r = pg("check", "phong-table", lessons.get("phong-table").path / "starter", "--term",
           "-o", tmp_path / "pics")
    assert r.returncode == 1 and "terminal preview unavailable" not in r.stderr, r.stderr
    assert r.stdout.count("\x1b[48;2;") > 1000


def test_repeated_messages_are_said_once(tmp_path):
    from playground.checking.submission import group_messages
    assert group_messages(["t(1): x is 0", "t(2): x is 0", "u(3): y", "t(4): x is 0", "plain",
                           "plain"]) == ["t(1): x is 0 (the same for t(2), t(4))", "u(3): y",
                                         "plain"]
    sub = tmp_path / "sub"
    sub.mkdir()
    for f in lessons.get("phong-table").student_files:
        (sub / f).write_text((SOLUTION / f).read_text())
    (sub / "phong.py").write_text("raise RuntimeError('no tables today')\n")
    r = pg("check", "phong-table", sub, "--no-images")
    images_said = [line for line in r.stdout.splitlines() if "not rendered" in line]
    assert len(images_said) == 1, r.stdout        # once, then "the same as for …"
    assert r.stdout.count("the same as for image: ") == len(lessons.get("phong-table").scenes) - 1


def test_render_set_and_sweep(tmp_path):
    """--set changes a scene value for one render, checked by the schema; --sweep renders one
    key's values side by side."""
    scene = lessons.get("torrance-sparrow").path / "scenes" / "torus_m030.toml"
    assert pg("render", scene, "-o", tmp_path / "a.exr").returncode == 0
    r = pg("render", scene, "-o", tmp_path / "b.exr", "--set", "material.roughness=0.15",
           "--set", "lights.0.color=[2.0, 1.0, 1.0]")
    assert r.returncode == 0, r.stderr
    a, b = images.read(tmp_path / "a.exr"), images.read(tmp_path / "b.exr")
    assert a.shape == b.shape and np.abs(a - b).max() > 0.05
    assert b[..., 0].sum() > 1.5 * b[..., 2].sum()          # the red light shows
    for bad, says in (("material.roughnes=0.2", "did you mean 'roughness'"),
                      ("roughness=0.2", "TABLE.KEY=VALUE"),
                      ("material.roughness=fast", "roughness"),
                      ("lights.3.color=[1, 1, 1]", "has 1 entries")):
        r = pg("render", scene, "-o", tmp_path / "c.exr", "--set", bad)
        assert r.returncode == 2 and says in r.stderr and r.stderr.count("\n") == 1, (bad, r.stderr)
    assert not (tmp_path / "c.exr").exists()
    r = pg("render", scene, "-o", tmp_path / "sheet.png", "--sweep", "material.roughness=0.1:0.4:3")
    assert r.returncode == 0, r.stderr
    sheet = images.read(tmp_path / "sheet.png")
    assert 3 * 128 < sheet.shape[1] < 3 * 128 + 20 and sheet.shape[0] > 128
    r = pg("render", scene, "-o", tmp_path / "s2.png", "--sweep", "material.roughness=0.1:0.4")
    assert r.returncode == 2 and "FROM:TO:N" in r.stderr


def test_render_a_debug_view(tmp_path):
    r = pg("render", SCENE, "-o", tmp_path / "n.png", "--view", "normals")
    assert r.returncode == 0 and "view normals" in r.stdout, r.stderr
    img = images.read(tmp_path / "n.png")
    assert img.shape[:2] == (128, 128) and img.max() > 0.2
    r = pg("render", SCENE, "-o", tmp_path / "x.png", "--view", "tangents")
    assert r.returncode == 2 and "normals" in r.stderr and not (tmp_path / "x.png").exists()


def test_check_and_watch_write_debug_views(tmp_path):
    lesson = lessons.get("phong-table")
    r = pg("check", "phong-table", SOLUTION, "-o", tmp_path / "c", "--view", "n.v")
    assert r.returncode == 0, r.stderr
    assert sorted(p.name for p in (tmp_path / "c").glob("*.view-n.v.png")) == \
        sorted(f"{n}.view-n.v.png" for n in lesson.scenes)
    r = pg("watch", "phong-table", SOLUTION, "-o", tmp_path / "w", "--view", "normals",
           "--max-runs", "1")
    assert r.returncode == 0 and f"normals view of {len(lesson.scenes)} scenes" in r.stdout, \
        r.stdout + r.stderr
    assert len(list((tmp_path / "w").glob("*.view-normals.png"))) == len(lesson.scenes)


def test_a_lessons_own_view_from_check_render_and_watch(tmp_path):
    """`--view` names a lesson's own view too (made with the submission's code): check and watch
    write it for every scene (watch after each check), render for one; an unknown name lists both
    kinds."""
    lesson = lessons.get("normal-maps")
    sol = lesson.solution_dir
    r = pg("check", "normal-maps", sol, "-o", tmp_path / "c", "--view", "map-normal")
    assert r.returncode == 0, r.stderr
    assert len(list((tmp_path / "c").glob("*.view-map-normal.png"))) == len(lesson.scenes)
    r = pg("watch", "normal-maps", sol, "-o", tmp_path / "w", "--view", "tangent",
           "--max-runs", "1")
    assert r.returncode == 0 and f"tangent view of {len(lesson.scenes)} scenes" in r.stdout, \
        r.stdout + r.stderr
    scene = lesson.path / "scenes" / "torus_ts_wallpaper.toml"
    r = pg("render", scene, "-o", tmp_path / "t.png", "--view", "table-coords")
    assert r.returncode == 0 and images.read(tmp_path / "t.png").max() > 0.2, r.stderr
    r = pg("check", "normal-maps", sol, "-o", tmp_path / "x", "--view", "bogus")
    assert r.returncode == 2 and "map-normal" in r.stderr and "n.l" in r.stderr, r.stderr


def test_watch_set_draws_every_scene_with_the_changed_value(tmp_path):
    """`watch --set` validates the key before any check (a bad one: exit 2 with the schema's
    message), and after each check draws every scene with the new value (<scene>.set.png), the
    verdict being the unchanged scenes'."""
    lesson = lessons.get("phong-table")
    r = pg("watch", "phong-table", SOLUTION, "-o", tmp_path / "w", "--set",
           "material.exponent=3", "--max-runs", "1")
    assert r.returncode == 0 and "with material.exponent=3" in r.stdout, r.stdout + r.stderr
    sets = sorted((tmp_path / "w").glob("*.set.png"))
    assert [p.name for p in sets] == sorted(f"{n}.set.png" for n in lesson.scenes)
    from playground.checking.submission import render_submission
    sc = lesson.scene("torus_phong_n5")
    unchanged = render_submission(lesson, SOLUTION, [sc])[sc.name][..., :3]
    changed = images.read(tmp_path / "w" / "torus_phong_n5.set.png")[..., :3]
    assert changed.shape == unchanged.shape and changed.max() > 0.2
    assert np.abs(changed - np.clip(unchanged, 0, 1)).mean() > 0.005     # n = 3, not 5
    r = pg("watch", "phong-table", SOLUTION, "-o", tmp_path / "x", "--set",
           "material.shininess=3", "--max-runs", "1")
    assert r.returncode == 2 and "shininess" in r.stderr and "[watch]" not in r.stdout, r.stderr


def test_the_program_ends_with_everything_done_and_nothing_left(tmp_path):
    """`playground` leaves without the interpreter's teardown (cli.run): yet its output is all
    there, through a pipe, its pictures are written, and its student child's temporary folder is
    gone (the sandbox's exit functions ran)."""
    import os
    tmp = tmp_path / "tmp"
    tmp.mkdir()
    r = subprocess.run([sys.executable, "-m", "playground", "check", "phong-table", SOLUTION,
                        "-o", tmp_path / "pics"], capture_output=True, text=True, timeout=120,
                       env=dict(os.environ, TMPDIR=str(tmp)))
    assert r.returncode == 0, r.stderr
    assert r.stdout.rstrip().splitlines()[-1].startswith(f"PASS  score {FULL:g}/{FULL:g}"), r.stdout
    scenes = lessons.get("phong-table").scenes
    assert all((tmp_path / "pics" / f"{s}.png").is_file() and
               (tmp_path / "pics" / f"{s}_yours.exr").is_file() for s in scenes)
    assert list(tmp.iterdir()) == []


def _blas_env_seen(extra: dict) -> list[str]:
    """What `playground` sees when its main() runs: each BLAS key's value, whether numpy was
    imported yet, and what a benchmark would hand the processes it times (shell_env)."""
    import os
    code = ("import os, sys\n"
            "from playground import cli\n"
            "def main():\n"
            "    print(os.environ.get('OPENBLAS_NUM_THREADS'), os.environ.get('OMP_NUM_THREADS'),\n"
            "          'numpy' in sys.modules, cli.shell_env().get('OPENBLAS_NUM_THREADS'))\n"
            "    return 0\n"
            "cli.main = main\n"
            "cli.run()\n")
    env = {k: v for k, v in os.environ.items() if k not in cli.ONE_BLAS_THREAD}
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60,
                       env={**env, **extra})
    assert r.returncode == 0, r.stderr
    return r.stdout.split()


def test_the_program_runs_one_blas_thread_unless_told_otherwise():
    """`playground` sets one BLAS thread before numpy is imported (OpenBLAS's idle threads spin
    a core's worth of CPU for 0.1 s after the import); a value the user set stays, and what a
    benchmark hands its timed processes is the user's environment, not these defaults."""
    assert _blas_env_seen({}) == ["1", "1", "False", "None"]
    assert _blas_env_seen({"OPENBLAS_NUM_THREADS": "4"}) == ["4", "1", "False", "4"]


def test_a_command_builds_its_own_parser_and_help_lists_every_command(capsys):
    """`main` builds only the parser of the subcommand it runs (the rest cost a cold check
    8–14 ms); COMMANDS must name every subcommand, or that one would not parse."""
    full = cli.parser()
    choices = next(a for a in full._actions if isinstance(a, cli.argparse._SubParsersAction))
    assert tuple(choices.choices) == cli.COMMANDS
    for name in cli.COMMANDS:
        one = next(a for a in cli.parser(name)._actions
                   if isinstance(a, cli.argparse._SubParsersAction))
        assert list(one.choices) == [name]
        # the one built is the full one: the same arguments, with the same defaults
        assert [x.option_strings + [x.dest, x.default] for x in one.choices[name]._actions] == \
            [x.option_strings + [x.dest, x.default] for x in choices.choices[name]._actions]
    for argv in (["-h"], ["-h", "check"], ["--help", "grade"]):
        with pytest.raises(SystemExit):
            cli.main(argv)
        out = capsys.readouterr().out
        assert all(name in out for name in cli.COMMANDS), argv
    with pytest.raises(SystemExit):
        cli.main(["check", "-h"])
    assert "--timings" in capsys.readouterr().out
    with pytest.raises(SystemExit):                  # a misspelt command: every choice named
        cli.main(["chek", "phong-table", "x"])
    assert "check-all" in capsys.readouterr().err
