"""The one headless OpenGL context of a process (moderngl on EGL).

Created lazily on first use so that commands that never render (``list``, table checks) do not pay
for it, and created once because context creation dominates a cold ``check`` on llvmpipe.
"""
from __future__ import annotations

import ctypes
import ctypes.util
import functools
import os
import re

_CTX = None
# the GL libraries by soname (the loader finds them as the driver's own dependencies do):
# ctypes.util.find_library runs ldconfig in a subprocess, 4–5 ms a call
LIBGL, LIBEGL = "libGL.so.1", "libEGL.so.1"


class GPUError(RuntimeError):
    """Rendering is impossible on this machine; the message says why and what to install."""


def _egl_diagnosis(exc: BaseException) -> str:
    lib = ctypes.util.find_library("EGL")
    dri = [d for d in ("/usr/lib/x86_64-linux-gnu/dri", "/usr/lib/aarch64-linux-gnu/dri",
                       "/usr/lib64/dri", "/usr/lib/dri") if os.path.isdir(d)]
    devices = sorted(os.listdir("/dev/dri")) if os.path.isdir("/dev/dri") else []
    raw = str(exc).strip() or type(exc).__name__
    env = {k: os.environ[k] for k in ("__EGL_VENDOR_LIBRARY_FILENAMES", "EGL_PLATFORM",
                                      "LIBGL_ALWAYS_SOFTWARE", "MESA_LOADER_DRIVER_OVERRIDE")
           if k in os.environ}
    if env:
        raw += f"; EGL-related environment: {env}"
    if "0x3001" in raw:
        raw += " (EGL_NOT_INITIALIZED: no EGL driver could open a display)"
    return (
        "Could not create a headless OpenGL 3.3 context (tried moderngl backend 'egl'). "
        f"libEGL: {'found (' + lib + ')' if lib else 'NOT found'}; "
        f"Mesa DRI driver folder: {dri[0] if dri else 'NOT found'}; "
        f"/dev/dri devices: {', '.join(devices) if devices else 'none (software rendering only)'}. "
        f"Driver said: {raw}. Fix: install the EGL loader and Mesa's software rasteriser "
        "(Debian/Ubuntu: `apt-get install libegl1 libgl1-mesa-dri`), or run `bash tools/setup.sh`; "
        "`playground doctor` re-runs this diagnosis."
    )


def quick_compiles() -> None:
    """For a process that draws a few small images with GLSL it has never seen (a check after
    an edit, the grader's next student): ask llvmpipe to skip LLVM's optimisation passes
    (Mesa's ``GALLIVM_PERF=nopt``), before the context exists. Compiling, not drawing, is most
    of such a check: a freshly edited check 0.75–0.95× the time, a whole submission graded
    0.88× (``playground bench --check-latency --fresh``, ``--grade-throughput``), where an
    unchanged re-check, its programs cached, draws up to 1.2× slower. A value the user set,
    empty included, is kept; other drivers ignore it."""
    if _CTX is None:
        os.environ.setdefault("GALLIVM_PERF", "nopt")


def context():
    """Return the process-wide moderngl context, creating it on first call.

    The context is made current on every call: another GL user in the same process (pyrender in
    the cross-checks) switches the current EGL context behind moderngl's back.
    """
    global _CTX
    if _CTX is not None:
        _CTX.mglo.__enter__()
    else:
        import moderngl
        try:
            # left to itself, glcontext finds each library with find_library (LIBGL above)
            _CTX = moderngl.create_standalone_context(backend="egl", require=330,
                                                      libgl=LIBGL, libegl=LIBEGL)
        except Exception:
            try:                  # a system that names them otherwise: glcontext's own search
                _CTX = moderngl.create_standalone_context(backend="egl", require=330)
            except Exception as exc:  # moderngl raises plain Exception with EGL codes
                raise GPUError(_egl_diagnosis(exc)) from None
    return _CTX


def info() -> dict:
    """Renderer facts for reference metadata and ``playground doctor``."""
    ctx = context()
    version = ctx.info.get("GL_VERSION", "")
    mesa = re.search(r"Mesa ([0-9][0-9.]*)", version)
    return {
        "renderer": ctx.info.get("GL_RENDERER", "unknown"),
        "vendor": ctx.info.get("GL_VENDOR", "unknown"),
        "gl_version": version,
        "mesa_version": mesa.group(1) if mesa else None,
        "float_targets": "GL_ARB_color_buffer_float" in ctx.extensions or ctx.version_code >= 300,
        "seamless_cube_map": "GL_ARB_seamless_cube_map" in ctx.extensions or ctx.version_code >= 320,
        "max_texture_size": ctx.info.get("GL_MAX_TEXTURE_SIZE"),
    }


_GL_FUNCTIONS: dict = {}


def gl_function(name: str, *argtypes):
    """A core GL entry point that moderngl does not wrap (glTexSubImage3D at a mip level), as a
    ctypes function of ``argtypes`` returning nothing, looked up through EGL's
    eglGetProcAddress in the current context's driver."""
    fn = _GL_FUNCTIONS.get(name)
    if fn is None:
        context()
        address = _egl().eglGetProcAddress(name.encode())
        if not address:
            raise GPUError(f"the GL driver has no {name} (OpenGL 3.3 requires it)")
        fn = _GL_FUNCTIONS[name] = ctypes.CFUNCTYPE(None, *argtypes)(address)
    return fn


@functools.lru_cache(maxsize=1)
def _egl():
    """libEGL as ctypes sees it, loaded once: by its soname, which the context has loaded
    already; ``find_library`` only where that fails (three calls a check before this was
    kept)."""
    try:
        egl = ctypes.CDLL(LIBEGL)
    except OSError:
        egl = ctypes.CDLL(ctypes.util.find_library("EGL") or "libEGL.so")
    egl.eglGetProcAddress.restype = ctypes.c_void_p
    egl.eglGetProcAddress.argtypes = [ctypes.c_char_p]
    return egl
