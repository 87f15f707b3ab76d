"""Lesson glossy, the checks: the student's lobe, its samples and their mip level on the GPU
against float64 truth; the maps the student's prefilter() makes against the brute-force filter
(every source texel with its exact solid angle) in a probe no scene has; shade() in the probe's
analytic maps; then the renders against the references.

Hints name a mistake only when its model explains the result within 2× the tolerance and better
than every other model (diagnosis.name_mistake); otherwise the numbers, with the inputs.
"""
from __future__ import annotations

import numpy as np

from playground.checking.answers import model as model_of
from playground.checking.diagnosis import probe_message
from playground.checking.submission import Check, messages, numeric_check
from playground.engine.camera import normalize

from .passes import FRESNEL_SIZE, prefiltered, probe
from .truth import (SHADER_MISTAKES, fresnel_table, lobe_mistakes, lobe_truth, lod_mistakes,
                    lod_truth, prefilter_mistakes, prefiltered_truth, sample_mistakes,
                    sample_truth)

TOL = {"lobe": 5e-4, "sample": 3e-4, "lod": 2e-3, "shade": 2e-3}
EXPONENTS = np.array([0.0, 0.5, 1.0, 3.0, 7.0, 13.0, 33.0, 60.0, 150.0, 420.0, 1000.0])
PROBE_SIZE = 256
# the prefilter probe: an environment, source size, map sizes, exponents and a sample count
# that no scene has (the sharp-sunned default environment: the hard case of a tiny bright source).
# The maps are small: the error of filtered importance sampling is per texel, so 2 × 16² texels
# tell it as well as 2 × 32² (solution 0.96 % against 1.08 % at n = 60), in a quarter of the
# student's GPU time (the three maps: 70 ms against 170 ms on llvmpipe); n = 7, whose seam is
# the hardest, keeps 2 × 24² (seam 0.19 %; 0.37 % at 2 × 20²)
MAP_PROBES = (("paraboloid", 24, 7.0), ("paraboloid", 16, 60.0), ("cube", 12, 150.0))
MAP_ENV, MAP_SOURCE_RES, MAP_SAMPLES = "default", 128, 1024
# relative RMS error over the map against the brute-force filter, and the seam's jump beyond
# the reference's; the solution's, measured (tests/test_glossy_lesson.py): 1.0-2.0 % and 0.2 %
MAP_TOL = {"rms": 0.03, "seam": 0.02}


def _rng():
    return np.random.default_rng(1999)


def lobe_inputs():
    """(c, n) rows: every exponent of EXPONENTS with cosines across [-1, 1], c = 1 (the peak)
    and grazing ones (|c| < 0.02); never c = 0 exactly (pow(0, 0) is undefined in GLSL)."""
    rng = _rng()
    n = EXPONENTS[np.arange(PROBE_SIZE) % len(EXPONENTS)]
    c = rng.uniform(-1.0, 1.0, PROBE_SIZE)
    c[:22] = 1.0
    c[22:44] = rng.uniform(0.001, 0.02, 22) * np.where(np.arange(22) % 2, 1, -1)
    steep = (n > 100) & (np.arange(PROBE_SIZE) >= 44)    # cosines where a steep lobe is not tiny
    c[steep] = rng.uniform(0.99, 1.0, steep.sum())
    return c, n


def sample_inputs():
    """(u (K, 2), n) rows: u across [0, 1)², near 0 and near 1 in each coordinate."""
    rng = _rng()
    u = rng.uniform(0.0, 1.0, (PROBE_SIZE, 2))
    u[:8, 0], u[8:16, 0] = rng.uniform(1e-4, 1e-3, 8), rng.uniform(0.999, 0.9999, 8)
    u[16:24, 1] = rng.uniform(0.995, 0.9999, 8)
    return u, EXPONENTS[np.arange(PROBE_SIZE) % len(EXPONENTS)]


def lod_inputs():
    """(pdf, count, texel solid angle) rows: counts of 1 to 4096, densities of broad and narrow
    lobes, source texels of 16² to 1024² maps; some rows ask for level 0 (clamped)."""
    rng = _rng()
    count = np.array([1, 7, 32, 64, 100, 256, 1000, 4096])[np.arange(PROBE_SIZE) % 8]
    pdf = 10 ** rng.uniform(-1.5, 2.5, PROBE_SIZE)
    omega = 4.0 * rng.uniform(1.0, 4.0, PROBE_SIZE) / rng.choice([16, 48, 128, 512, 1024], PROBE_SIZE) ** 2
    return pdf, count.astype(float), omega


NAN_CAUSES = {
    "shade": "a lookup along a zero vector? refract() returns vec3(0.0) past the critical angle, "
             "which refract(-v, n, u_eta) reaches for u_eta > 1: it takes 1.0 / u_eta.",
}
NAN_DEFAULT = ("pow() of a negative base, or of 0 with an exponent <= 0, is undefined in GLSL; "
               "log2(0) is -Inf.")


def _nan_message(name, got, where) -> list[str]:
    bad = ~np.isfinite(got).reshape(len(got), -1).all(axis=1)
    if bad.any():
        i = int(np.argmax(bad))
        return [f"glossy.frag: {name} returns NaN/Inf at {where(i)} ({int(bad.sum())} of "
                f"{len(got)} test inputs): {NAN_CAUSES.get(name, NAN_DEFAULT)}"]
    return []


def _judge(name, got, truth, mistakes, where, tol=None) -> list[str]:
    got, truth = got.reshape(len(got), -1), np.asarray(truth, float).reshape(len(got), -1)
    nan = _nan_message(name, got, where)
    if nan:
        return nan
    tol = TOL[name] if tol is None else tol
    msg, _ = probe_message(got, truth, tol, 2 * tol,
                           lambda: {h: [np.reshape(p, (len(got), -1)) for p in
                                        (m if isinstance(m, list) else [m])]
                                    for h, m in (mistakes() or {}).items()}, where, digits=5)
    return [f"glossy.frag: {name}: {msg}"] if msg else []


def _lobe_messages(ctx):
    c, n = lobe_inputs()
    got = probe(ctx, 0, np.stack([c, n], 1), np.zeros((len(c), 3)))[:, 0]
    peak = (n + 1) / (2 * np.pi)                   # errors relative to the lobe's peak
    return _judge("lobe", got / peak, lobe_truth(c, n) / peak,
                  lambda: {h: [np.asarray(x) / peak for x in (m if isinstance(m, list) else [m])]
                           for h, m in (model_of(lobe_mistakes, c, n) or {}).items()},
                  lambda i: f"c = {c[i]:.5g}, n = {n[i]:g} (value / peak)")


def _sample_messages(ctx):
    u, n = sample_inputs()
    got = probe(ctx, 1, np.stack([u[:, 0], u[:, 1], n], 1), np.zeros((len(u), 3)))
    return _judge("sample", got, sample_truth(u, n), lambda: model_of(sample_mistakes, u, n),
                  lambda i: f"u = {np.round(u[i], 5)}, n = {n[i]:g}")


def _lod_messages(ctx):
    pdf, count, omega = lod_inputs()
    got = probe(ctx, 2, np.stack([pdf, count, omega], 1), np.zeros((len(pdf), 3)))[:, 0]
    return _judge("lod", got, lod_truth(pdf, count, omega),
                  lambda: model_of(lod_mistakes, pdf, count, omega),
                  lambda i: f"pdf = {pdf[i]:.5g}, count = {count[i]:g}, "
                            f"texel_omega = {omega[i]:.4g}")


# ---- the maps ------------------------------------------------------------------------------------
def _inside(kind, res):
    if kind == "cube":
        return np.ones((6, res, res), bool)
    x = 2 * (np.arange(res) + 0.5) / res - 1
    disk = np.hypot(x[None, :], x[:, None]) < 1
    return np.stack([disk, disk])


def map_errors(got, ref, kind) -> dict:
    """Relative RMS error over the map's own texels (not a paraboloid's guard band), the largest
    error relative to the map's peak, and the seam's jump: how much more the two halves of a
    paraboloid (or the faces of a cube) disagree along their common rim than the reference does."""
    res = got.shape[1]
    m = _inside(kind, res)
    d, r = (got - ref)[m], ref[m]
    out = {"rms": float(np.sqrt(np.mean(d ** 2) / np.mean(r ** 2))),
           "max": float(np.abs(d).max() / np.abs(r).max()), "seam": seam_jump(got, kind)
           - seam_jump(ref, kind)}
    return out


def _bilinear(img, s, t):
    """A top-row-first image (res, res, C) at GL texture coordinates (s, t), bilinear, clamped
    to the edge: what a texture lookup returns."""
    res = img.shape[0]
    x = np.clip(s * res - 0.5, 0, res - 1)
    y = np.clip((1 - t) * res - 0.5, 0, res - 1)
    x0, y0 = np.minimum(x.astype(int), res - 2), np.minimum(y.astype(int), res - 2)
    fx, fy = (x - x0)[:, None], (y - y0)[:, None]
    return ((img[y0, x0] * (1 - fx) + img[y0, x0 + 1] * fx) * (1 - fy)
            + (img[y0 + 1, x0] * (1 - fx) + img[y0 + 1, x0 + 1] * fx) * fy)


def seam_jump(arr, kind) -> float:
    """The mean jump across the seams relative to the mean value there, each side looked up as a
    texture lookup would at the very same directions: a paraboloid's two halves on the rim
    circle (r_z = 0 has the same (s, t) in both), a cube's +X and +Z faces on their shared
    edge (each side's two texels nearest the edge extrapolated to it)."""
    if kind == "cube":
        a = 1.5 * arr[0][:, 0] - 0.5 * arr[0][:, 1]        # +X's s = 0 edge ...
        b = 1.5 * arr[4][:, -1] - 0.5 * arr[4][:, -2]      # ... is +Z's s = 1 edge
    else:
        phi = 2 * np.pi * (np.arange(256) + 0.5) / 256
        s, t = 0.5 + 0.5 * np.cos(phi), 0.5 + 0.5 * np.sin(phi)
        a, b = _bilinear(arr[0], s, t), _bilinear(arr[1], s, t)
    return float(np.mean(np.abs(a - b)) / np.mean(np.abs(a) + np.abs(b)) * 2)


def _map_messages(ctx):
    msgs = []
    for kind, res, n in MAP_PROBES:
        got = prefiltered(ctx, n, kind, res, MAP_SAMPLES, MAP_ENV, MAP_SOURCE_RES).astype(float)
        what = f"prefilter(r, {n:g}) over a {kind} map of {res}² ({MAP_SAMPLES} samples)"
        if not np.isfinite(got).all():
            msgs.append(f"glossy.frag: {what} returns NaN/Inf in {int((~np.isfinite(got)).sum())}"
                        " values: a zero pdf (log2 of Inf), a sample direction of zero length?")
            continue
        if (got < 0).any():
            msgs.append(f"glossy.frag: {what} is negative in {int((got < 0).sum())} values: "
                        "a filter of radiance with a lobe >= 0 cannot be.")
            continue
        ref = prefiltered_truth(MAP_ENV, MAP_SOURCE_RES, n, kind, res)
        err = map_errors(got, ref, kind)
        if err["rms"] <= MAP_TOL["rms"] and err["seam"] <= MAP_TOL["seam"]:
            continue
        models = (lambda n=n, kind=kind, res=res: model_of(
            prefilter_mistakes, MAP_ENV, MAP_SOURCE_RES, n, kind, res))
        msgs.append(f"glossy.frag: {what}: " + _map_hint(got, ref, err, kind, models))
    return msgs


def _map_hint(got, ref, err, kind, mistakes) -> str:
    numbers = (f"relative RMS error {100 * err['rms']:.1f} % against the brute-force filter "
               f"(tolerance {100 * MAP_TOL['rms']:g} %), largest {100 * err['max']:.1f} % of the "
               f"peak, seam jump {100 * err['seam']:+.1f} % beyond the reference's")
    # a seam is the cause when it is a large part of the error, not a symptom of a map that is
    # wrong everywhere (whose steep rim a bilinear lookup cannot follow either)
    if err["seam"] > MAP_TOL["seam"] and err["seam"] >= 0.25 * err["rms"]:
        return (f"the map jumps across its seams ({numbers}): filter on the sphere of directions "
                "(a lobe about r, sampled by direction), not each half or face as a 2D image.")
    scale = float(np.sum(got * ref) / np.sum(ref * ref))
    if abs(scale - 1) > MAP_TOL["rms"] and map_errors(got / scale, ref, kind)["rms"] < MAP_TOL["rms"]:
        return (f"your map is {scale:.3g}× the reference everywhere ({numbers}): the estimate is "
                "the mean of the samples' radiance, sum / u_samples, when they are drawn with "
                "the lobe's own density.")
    # a model fits when the map is as close to it as the solution is to the truth, clearly closer
    # than to the truth and to any other model (relative RMS: maps of a sun are judged whole)
    fits = sorted((min(map_errors(got, np.asarray(p), kind)["rms"]
                       for p in (v if isinstance(v, list) else [v])), h)
                  for h, v in (mistakes() or {}).items())
    if fits and fits[0][0] <= MAP_TOL["rms"] and fits[0][0] < 0.5 * err["rms"] and \
            (len(fits) == 1 or fits[1][0] > 2 * fits[0][0]):
        return f"{fits[0][1]} ({numbers})"
    # noise: an error that a 3 × 3 blur of both maps mostly removes (no mip level: every sample
    # a point of the sharp source), not a systematic one
    smooth = map_errors(_blur(got), _blur(ref), kind)["rms"]
    if smooth < 0.5 * err["rms"]:
        return (f"your map is noisy ({numbers}; {100 * smooth:.1f} % once both are blurred over "
                "3 × 3 texels): look each sample up at its mip level, sample_lod(pdf, "
                "u_samples, source_texel_solid_angle(d)), not at level 0.")
    return numbers + "."


def _blur(arr):
    """A 3 × 3 box blur of each image of a map (edges repeated)."""
    p = np.pad(arr, ((0, 0), (1, 1), (1, 1), (0, 0)), mode="edge")
    h, w = arr.shape[1:3]
    return sum(p[:, i:i + h, j:j + w] for i in range(3) for j in range(3)) / 9.0


# ---- shade() -------------------------------------------------------------------------------------
SHADE_SETTINGS = (  # (eta, transmissive, thin, albedo): none a scene's
    (1.62, 1, 0, (0.0, 0.0, 0.0)), (1.38, 1, 1, (0.0, 0.0, 0.0)), (1.71, 0, 0, (0.7, 0.45, 0.2)))


def shade_inputs():
    """(n, v) rows: unit n and v with n·v >= 0, 16 grazing (n·v < 0.02), 4 head-on."""
    rng = _rng()
    n = normalize(rng.normal(size=(PROBE_SIZE, 3)))
    t = normalize(np.cross(n, rng.normal(size=(PROBE_SIZE, 3))))
    c = rng.uniform(0.0, 1.0, PROBE_SIZE)
    c[:16], c[16:20] = rng.uniform(0.001, 0.02, 16), 1.0
    v = c[:, None] * n + np.sqrt(1 - c * c)[:, None] * t
    return n, v


def probe_maps(d):
    """The probe's analytic maps (uniforms.glsl under PROBE): reflection, transmission, diffuse."""
    x, y, z = np.moveaxis(np.asarray(d, float), -1, 0)
    return (np.stack([1.2 + 0.8 * x + 0.3 * y * z, 0.9 + 0.6 * y - 0.2 * x * x,
                      0.7 + 0.5 * z + 0.25 * x * y], -1),
            np.stack([0.8 - 0.5 * z + 0.2 * x, 1.1 + 0.4 * x * z - 0.3 * y,
                      0.9 + 0.6 * y + 0.1 * z], -1),
            np.stack([0.5 + 0.3 * y, 0.6 - 0.2 * x, 0.4 + 0.25 * z - 0.1 * y], -1))


def shade_given(n, v, setting, mistake=None):
    """What shade(n, v) returns in the probe's maps with ``setting``, or with ``mistake``
    (SHADER_MISTAKES); F from the same table the GPU reads (linear between its entries)."""
    eta, transmissive, thin, albedo = setting
    c = np.clip(np.sum(n * v, -1), 0, 1)
    table = fresnel_table(eta, FRESNEL_SIZE).astype(float)
    F = np.interp(c * (FRESNEL_SIZE - 1), np.arange(FRESNEL_SIZE), table)[:, None]
    r = 2 * c[:, None] * n - v
    e = 1 / eta if mistake != "eta_not_inverted" else eta
    k = 1 - e * e * (1 - c * c)
    with np.errstate(invalid="ignore"):
        t = np.where((k >= 0)[:, None], -e * v + (e * c - np.sqrt(np.maximum(k, 0)))[:, None] * n, 0.0)
    if thin and mistake != "thin_ignored":
        t = -v
    if mistake == "transmit_along_r":
        t = r
    rr = {"reflect_along_n": n, "reflect_sign": -r}.get(mistake, r)
    below = (probe_maps(t)[1] if transmissive else
             np.asarray(albedo if mistake != "albedo_ignored" else (1, 1, 1)) *
             probe_maps(r if mistake == "diffuse_along_r" else n)[2])
    if transmissive and not np.any(t, axis=-1).all():
        below = np.where(np.any(t, -1, keepdims=True), below, np.nan)
    g = probe_maps(rr)[0]
    return {"weights_swapped": (1 - F) * g + F * below, "additive": F * g + below,
            "no_fresnel": g + below}.get(mistake, F * g + (1 - F) * below)


# the mistakes that only glass, or only an opaque object, can show
GLASS_ONLY = ("transmit_along_r", "eta_not_inverted", "thin_ignored")
OPAQUE_ONLY = ("albedo_ignored", "diffuse_along_r")


def _shade_messages(ctx):
    n, v = shade_inputs()
    msgs = []
    for setting in SHADE_SETTINGS:
        eta, transmissive, thin, albedo = setting
        got = probe(ctx, 3, n, v, {"u_eta": eta, "u_transmissive": transmissive, "u_thin": thin,
                                   "u_albedo": albedo})
        skip = OPAQUE_ONLY if transmissive else GLASS_ONLY
        relevant = [m for m in SHADER_MISTAKES if m not in skip and
                    not (m == "eta_not_inverted" and thin)]      # a thin plate does not refract
        kind = "thin plate" if thin else "glass" if transmissive else f"opaque, albedo {albedo}"

        def mistakes(setting=setting, relevant=relevant):
            return {SHADER_MISTAKES[m]: shade_given(n, v, setting, m) for m in relevant}
        msgs += [f"{m} (η = {eta:g}, {kind})"
                 for m in _judge("shade", got, shade_given(n, v, setting), mistakes,
                                 lambda i: f"n = {np.round(n[i], 3)}, v = {np.round(v[i], 3)}")]
    return msgs


def early_checks(ctx) -> list[Check]:
    """All of this lesson's checks but the images: GLSL probes, no student Python."""
    pts = ctx.lesson.points
    return [numeric_check(name, messages(fn, ctx, shader="glossy.frag"), pts.get(name, 2),
                          kind="shader")
            for name, fn in (("lobe", _lobe_messages), ("sample", _sample_messages),
                             ("lod", _lod_messages), ("prefilter", _map_messages),
                             ("shade", _shade_messages))]


def numeric_checks(ctx) -> list[Check]:
    return []                       # no Python part: every check is a GLSL probe (early_checks)
