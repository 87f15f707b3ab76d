"""What every lesson's renderer needs from a scene: mesh on the GPU, camera and light uniforms,
and the checker's auxiliary buffer. Lessons build their own passes on top (see lessons/*/passes.py).
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from . import geometry
from .passes import Geometry, Pass, Pipeline, Source, Target, run
# a scene's mesh, camera and lights live where no GL is imported (the student's child needs them)
from .scenesetup import SceneSetup, setup  # noqa: F401

_GPU_MESHES: dict = {}


def gpu_geometry(mesh: geometry.Mesh, **extra) -> Geometry:
    """Upload a mesh, once (cached); ``extra`` adds per-vertex attributes (e.g. a_texcoord0): a
    transient geometry that shares the cached mesh's buffers and uploads only the extras (a
    mesh attribute of the same name is replaced)."""
    # keyed by identity; the cache holds the mesh too, so its id cannot be reused by another
    hit = _GPU_MESHES.get(id(mesh))
    if hit is None or hit[0] is not mesh:
        hit = _GPU_MESHES[id(mesh)] = (mesh, Geometry(mesh.attributes(), mesh.faces))
    if not extra:
        return hit[1]
    return Geometry(extra, None, transient=True, base=hit[1])


SHADERS = Path(__file__).resolve().parent / "shaders"
AUX = Pipeline((Source.fixed("lighting.glsl"), Source.fixed("transform.vert")),
               (Source.fixed("surface.glsl"), Source.file(SHADERS / "aux.frag")))
FULLSCREEN_VERT = Source.file(SHADERS / "fullscreen.vert")


def aux_buffer(scene, s: SceneSetup | None = None) -> np.ndarray:
    """Per pixel (n·l, n·v, coverage, 1) for the checker's diagnosis."""
    s = s or setup(scene)
    target = Target(scene.width, scene.height)
    try:
        run(Pass(AUX, target, gpu_geometry(s.mesh), uniforms=s.uniforms(), cull=s.cull))
        return target.read()
    finally:
        target.release()


def run_passes(built) -> np.ndarray:
    """Run what a lesson's ``build`` returned — (passes, target, resources) — in order, read the
    target back as float and release the resources, whatever happens."""
    passes, target, resources = built
    try:
        for p in passes:
            run(p)
        return target.read_float()
    finally:
        release_built(passes, resources)


def release_built(passes, resources) -> None:
    """Release what a lesson's ``build`` made: its resources and the passes' transient geometry
    (each once)."""
    transient = {id(p.geometry): p.geometry for p in passes if p.geometry.transient}
    for obj in [*resources, *transient.values()]:
        obj.release()


def lesson_pipeline(shaders: Path, student: Source, main: str, vertex=None,
                    probe: bool = False, defines: tuple = ()) -> Pipeline:
    """The pipeline a lesson's pixel path and probes share: its ``shaders/uniforms.glsl`` (what
    it declares for the student), the student's GLSL, ``surface.glsl`` and its entry point
    ``main``; ``probe`` defines PROBE (the checker's analytic stand-ins), ``defines`` any other
    names first (a lesson's variants). ``vertex`` defaults to the fixed transform stage."""
    vertex = vertex or (Source.fixed("lighting.glsl"), Source.fixed("transform.vert"))
    names = tuple(defines) + (("PROBE",) if probe else ())
    head = tuple(Source(d, f"#define {d}\n") for d in names)
    return Pipeline(tuple(vertex), head + (Source.file(Path(shaders) / "uniforms.glsl"), student,
                                           Source.fixed("surface.glsl"),
                                           Source.file(Path(shaders) / main)))


def fullscreen_quad() -> Geometry:
    """Geometry for a pass over the whole target, drawn with FULLSCREEN_VERT."""
    return gpu_geometry(_QUAD)


_QUAD = geometry.quad(2.0, 2.0)


GBUFFER = Pipeline((Source.fixed("lighting.glsl"), Source.fixed("transform.vert")),
                   (Source.fixed("surface.glsl"), Source.file(SHADERS / "gbuffer.frag")))


def gbuffer(scene, s: SceneSetup | None = None) -> dict:
    """Per pixel: unit normal, world position and coverage, for references evaluated in numpy
    (float64) at exactly the points the rasteriser shades."""
    s = s or setup(scene)
    target = Target(scene.width, scene.height)
    out = {}
    try:
        for what, name in ((0, "normal"), (1, "position")):
            run(Pass(GBUFFER, target, gpu_geometry(s.mesh),
                     uniforms={**s.uniforms(), "u_what": what}, cull=s.cull))
            px = target.read()
            out[name] = px[..., :3].astype(np.float64)
        out["coverage"] = px[..., 3] > 0.5
        out["view"] = s.camera.view_dir(out["position"].reshape(-1, 3)).reshape(out["position"].shape)
        return out
    finally:
        target.release()


def per_pixel(scene, radiance, s: SceneSetup | None = None) -> np.ndarray:
    """A float64 reference image: ``radiance(n, l, v, light)`` evaluated at every covered pixel's
    interpolated unit normal, with the scene's first light; (H, W, 4) with alpha = coverage."""
    s = s or setup(scene)
    g = gbuffer(scene, s)
    cov = g["coverage"]
    out = np.zeros((scene.height, scene.width, 4))
    light = s.lights[0]
    l = np.broadcast_to(light.direction, (int(cov.sum()), 3))
    out[cov, :3] = radiance(g["normal"][cov], l, g["view"][cov], light)
    out[cov, 3] = 1.0
    return out
