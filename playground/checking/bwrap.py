"""Bubblewrap (``bwrap``, Flatpak's sandbox) command lines for the processes a check cannot trust.

Two profiles, both built from absence rather than permissions — what is not bound into the
sandbox does not exist there:

* ``student``: the student's Python (a child a lesson, forked by :mod:`.forkserver` in the
  grader). Sees the interpreter and its libraries, the engine part of this package and the
  optics module a lesson's inputs are made with (environments), the lessons' ``calls.py`` and
  scene files, and a copy of the student's own files. Nothing of truth
  (``brdf``, ``mapbuild``, the lessons' ``truth.py``/``checks.py``), references, solutions,
  other students, results or ``.git``.
* ``gl``: the grade child, which compiles and renders the student's GLSL and judges. Sees the
  package, the lessons without their ``solution/`` folders, the GL driver and the copy of the
  student's files the grader made; it gets the student's Python results over a pipe.

Both: new user, PID, IPC, network, UTS (and cgroup) namespaces; ``no_new_privs`` (bwrap always
sets it); a clean environment from an allow-list; private size-capped ``/tmp`` and ``/dev/shm``;
``--die-with-parent`` and a PID namespace, so that nothing the code starts outlives it. As root,
bwrap sets the sandbox up and the sandboxed process then becomes an unused uid of its own
(``uid=`` of :func:`command`): no capabilities, no groups, and RLIMIT_NPROC binds; as an ordinary
user, bwrap makes a user namespace and no further one may be made inside.
"""
from __future__ import annotations

import functools
import os
import shutil
import subprocess
import sys
from pathlib import Path

from . import ONE_BLAS_THREAD

PACKAGE = Path(__file__).resolve().parents[1]          # .../playground
# What the student's sandbox gets of this package: the engine (scene set-up, meshes, cameras),
# the child itself, and the optics module that lessons' inputs are made with (environments) —
# never brdf, envmap, mapbuild or prefilter, the truth of the lessons' tables, lookups and maps.
STUDENT_PACKAGE = ["__init__.py", "engine", "checking/__init__.py", "checking/child.py",
                   "checking/forkserver.py", "checking/frames.py",
                   "optics/__init__.py", "optics/environment.py"]
# Environment variables that cross into a sandbox (values from this process), besides the
# ones the profiles set themselves: the GL driver's and the BLAS's knobs, never anything else.
PASS_ENV = ("EGL", "__EGL", "MESA", "LIBGL", "GALLIUM", "LP_", "__GLX", "VK_", "NVIDIA",
            "OPENBLAS_CORETYPE", "OPENBLAS_L2_SIZE")
TMP_BYTES = 64 << 20
SHM_BYTES = 16 << 20


class SandboxUnavailable(RuntimeError):
    """bwrap is missing or cannot make namespaces here; the message says how to fix it."""


@functools.lru_cache(maxsize=None)
def problem() -> str | None:
    """Why sandboxes cannot run here, or None. Tried once per process with a real sandbox."""
    exe = shutil.which("bwrap")
    if exe is None:
        return ("bubblewrap is not installed: `sudo apt-get install bubblewrap` (Debian/Ubuntu; "
                "`bash tools/setup.sh` does it), or your distribution's `bubblewrap` package.")
    # the real thing: this interpreter, in the student profile, as the sandbox user
    cmd = command("student", [sys.executable, "-S", "-c", "import playground.engine.gpu"],
                  uid=PROBE_UID if os.geteuid() == 0 else None)
    try:
        r = subprocess.run(cmd, capture_output=True, timeout=30)
    except (OSError, subprocess.TimeoutExpired) as exc:
        return f"bubblewrap ({exe}) could not be started: {exc}."
    if r.returncode != 0:
        why = r.stderr.decode("utf-8", "replace").strip().splitlines()[-1:] or ["no message"]
        return (f"bubblewrap ({exe}) cannot run this interpreter in a sandbox here ({why[0]}). "
                "Unprivileged user namespaces must be allowed (`sudo sysctl "
                "kernel.unprivileged_userns_clone=1` on Debian, an AppArmor profile for bwrap on "
                "Ubuntu 24.04+, `--security-opt seccomp=unconfined` in Docker), and the Python "
                f"installation ({sys.base_prefix}) and this checkout must be readable by the user "
                "who grades.")
    return None


PROBE_UID = 65533


def _namespaces(uid) -> list[str]:
    """Every namespace but, as root, the user namespace: root sets up the mounts and the sandbox
    then becomes ``uid`` (:func:`_as_user`) — a user namespace would map only root. Without
    root, bwrap makes a user namespace, and no further ones may be made inside."""
    if uid is not None and os.geteuid() == 0:
        return ["--unshare-ipc", "--unshare-pid", "--unshare-net", "--unshare-uts",
                "--unshare-cgroup-try"]
    return ["--unshare-all", "--unshare-user", "--disable-userns"]


def _as_user(uid) -> list[str]:
    """The command prefix that drops root for ``uid`` inside the sandbox: no groups, no
    capabilities (bwrap has already set no_new_privs, so no setuid file gives them back)."""
    if uid is None or os.geteuid() != 0:
        return []
    setpriv = shutil.which("setpriv") or "/usr/bin/setpriv"
    return [setpriv, f"--reuid={uid}", f"--regid={uid}", "--clear-groups",
            "--bounding-set=-all", "--inh-caps=-all", "--"]


def _system_binds() -> list[str]:
    """The read-only system the interpreter and the GL driver need: /usr (with merged-/usr
    symlinks), the dynamic loader's cache, the GL vendor files."""
    args = ["--ro-bind", "/usr", "/usr"]
    for top in ("bin", "sbin", "lib", "lib32", "lib64", "libx32"):
        p = Path("/") / top
        if p.is_symlink():
            args += ["--symlink", os.readlink(p), str(p)]
        elif p.is_dir():
            args += ["--ro-bind", str(p), str(p)]
    for p in ("/etc/ld.so.cache", "/etc/ld.so.conf", "/etc/ld.so.conf.d", "/etc/glvnd",
              "/etc/alternatives", "/usr/local/nvidia"):
        if os.path.exists(p):
            args += ["--ro-bind", p, p]
    return args


def _python_binds() -> list[str]:
    """The interpreter, its standard library and the environment's site-packages, at their own
    paths (a virtual environment's python is a link into its base installation)."""
    return list(_python_binds_for(sys.base_prefix, sys.prefix, sys.executable, tuple(sys.path),
                                  os.getcwd()))


@functools.lru_cache(maxsize=8)     # resolving their links was 1 ms of every child's start
def _python_binds_for(base_prefix, prefix, executable, path, cwd) -> tuple:
    """:func:`_python_binds` of this interpreter, ``sys.path`` and working folder."""
    roots = {Path(base_prefix).resolve(), Path(prefix).resolve(),
             Path(executable).resolve().parent.parent}
    for entry in path:
        p = Path(entry or ".").resolve()
        if p.is_dir() and ("site-packages" in p.parts or "dist-packages" in p.parts):
            roots.add(p)
    roots = [r for r in sorted(roots) if not r.is_relative_to("/usr")
             and not any(r != o and r.is_relative_to(o) for o in roots)]
    args = []
    for r in roots:
        args += ["--ro-bind", str(r), str(r)]
    # the virtual environment's python may be a chain of links: each one's folder must exist
    exe = Path(executable)
    if not exe.resolve().is_relative_to(Path(prefix).resolve()) and exe.parent.is_dir():
        args += ["--ro-bind", str(exe.parent), str(exe.parent)]
    return tuple(args)


def _installed_copies() -> list[Path]:
    """Folders named like this package in the interpreter's site-packages (and the package's own
    folder, where it is imported from there)."""
    found = {PACKAGE} if "site-packages" in PACKAGE.parts or "dist-packages" in PACKAGE.parts \
        else set()
    for entry in sys.path:
        p = Path(entry or ".").resolve() / PACKAGE.name
        if ("site-packages" in p.parts or "dist-packages" in p.parts) and p.is_dir():
            found.add(p)
    return sorted(found)


def _gpu_binds() -> list[str]:
    args = []
    if os.path.isdir("/dev/dri"):
        args += ["--dev-bind", "/dev/dri", "/dev/dri"]
    for name in sorted(os.listdir("/dev")):
        if name.startswith("nvidia"):
            args += ["--dev-bind", f"/dev/{name}", f"/dev/{name}"]
    return args


def _env(extra: dict) -> list[str]:
    env = {k: v for k, v in os.environ.items() if k.startswith(PASS_ENV)}
    env.update({"PATH": "/usr/bin:/bin", "LANG": "C.UTF-8", "PYTHONDONTWRITEBYTECODE": "1",
                "PYTHONPATH": str(PACKAGE.parent), "MPLBACKEND": "Agg", **ONE_BLAS_THREAD})
    env.update(extra)
    args = ["--clearenv"]
    for k, v in env.items():
        args += ["--setenv", k, str(v)]
    return args


def command(profile: str, argv: list[str], *, ro: list = (), rw: list = (), env: dict | None = None,
            cwd: str = "/tmp", uid=None, init: bool = False, info_fd=None) -> list[str]:
    """The bwrap command line that runs ``argv`` in ``profile`` ("student" or "gl"). ``ro`` and
    ``rw`` are extra paths bound read-only / read-write at their own paths (or ``(src, dest)``
    pairs); ``env`` variables are set on top of the allow-list; ``uid``: as root, the unused
    uid the sandboxed process runs as. ``init``: ``argv`` is the PID namespace's init (bwrap's
    --as-pid-1), which nothing inside can stop or kill, and which reaps every orphan.
    ``info_fd``: where bwrap writes ``{"child-pid": …}``, the sandboxed process's pid here."""
    exe = shutil.which("bwrap") or "bwrap"
    args = [exe, *_namespaces(uid), "--die-with-parent", "--new-session", "--hostname", "sandbox",
            *(["--as-pid-1"] if init else []),
            *(["--info-fd", str(info_fd)] if info_fd is not None else [])]
    # the private /tmp first: binds below it (a checkout or a virtual environment under /tmp,
    # the grader's work folders) go on top of it, not under it
    args += ["--proc", "/proc", "--dev", "/dev",
             "--perms", "1777", "--size", str(TMP_BYTES), "--tmpfs", "/tmp",
             "--perms", "1777", "--size", str(SHM_BYTES), "--tmpfs", "/dev/shm"]
    args += _system_binds() + _python_binds()
    if profile == "student":
        # an installed copy of this package (pip install without -e, as in the Gradescope
        # bundle) would bring all of it, truth included, with its site-packages: covered by an
        # empty folder, on which the parts the student's side needs are bound again below
        for cover in _installed_copies():
            args += ["--tmpfs", str(cover)]
        for part in STUDENT_PACKAGE:
            p = PACKAGE / part
            args += ["--ro-bind", str(p), str(p)]
        fixed = PACKAGE.parent / "glsl_fixed"        # the engine reads it when it is imported
        args += ["--ro-bind", str(fixed), str(fixed)] if fixed.is_dir() else []
    elif profile == "gl":
        args += ["--ro-bind", str(PACKAGE), str(PACKAGE)]
        fixed = PACKAGE.parent / "glsl_fixed"
        args += ["--ro-bind", str(fixed), str(fixed)] if fixed.is_dir() else []
        args += _gpu_binds()
    else:
        raise ValueError(f"unknown sandbox profile {profile!r}")
    for path in ro:
        src, dest = (path, path) if isinstance(path, (str, Path)) else path
        args += ["--ro-bind", str(src), str(dest)]
    for path in rw:
        src, dest = (path, path) if isinstance(path, (str, Path)) else path
        args += ["--bind", str(src), str(dest)]
    args += _open_parents(args) + _env(env or {}) + ["--chdir", cwd, "--"]
    return args + _as_user(uid) + [str(a) for a in argv]


def _open_parents(args: list[str]) -> list[str]:
    """bwrap (as root) makes the folders above a bind 0700, which the sandbox uid cannot pass
    through: make those it made traversable (they hold nothing but the binds). On strings, not
    Paths: a third of the command's making had been Path objects, before the child can start."""
    binds = {args[i + 2] for i, a in enumerate(args) if a in _BINDS and i + 2 < len(args)}
    mounts = binds | {args[i + 1] for i, a in enumerate(args) if a in _MOUNTS and i + 1 < len(args)}

    def above(p: str):                          # the folders above p, nearest first, not "/"
        while (q := os.path.dirname(p)) not in (p, "/", ""):
            yield q
            p = q

    def under_a_bind(q: str) -> bool:           # q itself or a folder above it is bound
        return q in binds or any(a in binds for a in above(q))
    made = {q for b in binds for q in above(b) if q not in mounts and not under_a_bind(q)}
    out = []
    for q in sorted(made, key=lambda q: q.count("/")):
        out += ["--chmod", "0755", q]
    return out


_BINDS = ("--ro-bind", "--bind", "--dev-bind", "--symlink")
_MOUNTS = ("--tmpfs", "--proc", "--dev", "--dir")
