"""A headless teaching playground for Heidrich & Seidel, "Realistic, Hardware-accelerated Shading
and Lighting" (SIGGRAPH 1999). Conventions: see the README, section "Conventions".

The package has four wings, each importing only downwards: ``engine`` (GL), ``optics`` (float64
truth, no GL), ``checking`` (one submission), ``grading`` (a class); ``cli`` and ``bench`` sit on
top. For notebooks, the optics modules are also reachable from here, loaded on first use:
``from playground import brdf, envmap, environment, mapbuild, metals``.
"""
__version__ = "0.1.0"

_OPTICS = ("brdf", "envmap", "environment", "mapbuild", "metals")


def __getattr__(name):
    if name in _OPTICS:                     # lazy: `import playground` stays cheap for the CLI
        import importlib
        import os
        if not os.path.isfile(os.path.join(os.path.dirname(__file__), "optics", name + ".py")):
            raise AttributeError(f"playground.{name} is not in this copy: a student pack holds "
                                 "no truth (the instructor's copy has it)")
        return importlib.import_module(f"{__name__}.optics.{name}")
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__():
    return sorted([*globals(), *_OPTICS])
