"""The references hold on another Mesa than the one that made them: every lesson's solution,
checked on Debian bookworm-backports' Mesa 25 (`tools/other-mesa.sh`), passes against the
committed references. Skipped, saying why, where the packages cannot be had (not Debian
bookworm, no apt, no network)."""
import subprocess
import sys
from pathlib import Path

import pytest

from playground.checking import lessons
from playground.engine import gpu

TOOL = lessons.REPO / "tools" / "other-mesa.sh"
SUITE = "bookworm-backports"
VERSION = "from playground.engine import gpu; gpu.context(); print(gpu.info()['mesa_version'])"


def _on_other_mesa(*argv):
    return subprocess.run(["bash", str(TOOL), *argv], capture_output=True, text=True,
                          cwd=lessons.REPO, timeout=900)


@pytest.fixture(scope="module")
def other_mesa() -> str:
    release = Path("/etc/os-release")
    if not release.is_file() or "VERSION_CODENAME=bookworm" not in release.read_text():
        pytest.skip("tools/other-mesa.sh fetches Mesa built for Debian bookworm; this is not it")
    r = _on_other_mesa(sys.executable, "-c", VERSION)
    if not (lessons.REPO / "out" / "mesa" / SUITE / "unpacked").is_file():
        pytest.skip(f"could not fetch Mesa from {SUITE}: {r.stderr.strip()[-400:]}")
    if r.returncode != 0 or not r.stdout.split():
        # the archive moved on to a Mesa whose libraries need more than the tool unpacks (a
        # newer LLVM, say): the driver, not the playground, failed to load
        pytest.skip(f"{SUITE}'s Mesa did not load here: {r.stderr.strip()[-400:]}")
    version = r.stdout.split()[-1]
    assert version != gpu.info()["mesa_version"], "the tool's Mesa is the system's"
    return version


def test_every_lessons_solution_passes_on_another_mesa(other_mesa):
    r = _on_other_mesa(sys.executable, "-m", "playground", "check-all")
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-2000:]
    rows = [line.split() for line in r.stdout.splitlines()
            if line.split() and line.split()[0] in {l.id for l in lessons.all_lessons()}]
    assert len(rows) == len(lessons.all_lessons()) and all(row[2] == "PASS" for row in rows), \
        r.stdout
