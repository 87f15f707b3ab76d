"""Slide figures of the glossy lesson: ``playground figures glossy`` (main(out) writes PNGs).
``fig_prefiltered``: the source paraboloid map's two halves beside the map the solution's
prefilter() makes of them (n = 10); ``fig_glossy``: the prefiltered maps on the torus and the
frosted plate against the environment, rendered from the solution at 256²."""
from __future__ import annotations

import copy
from pathlib import Path

import numpy as np

from playground.checking import lessons
from playground.checking.sandbox import StudentRun
from playground.checking.submission import Context, render_submission
from playground.engine import images

EXPOSURE = 0.8                 # the sun is 500, the sky about 1: shown clipped, as a camera would


def _show(ax, img, title):
    ax.imshow(images.encode_srgb(np.clip(EXPOSURE * img[..., :3], 0, 1)), interpolation="nearest")
    ax.set_title(title, fontsize=8)
    ax.axis("off")


def _save(fig, out: Path, name: str) -> Path:
    import matplotlib.pyplot as plt
    path = out / f"{name}.png"
    new = path.with_name(f".{path.stem}.new.png")
    fig.savefig(new, dpi=110, bbox_inches="tight")
    plt.close(fig)
    return images.replace_if_changed(new, path)


def main(out: Path) -> list[Path]:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    lesson = lessons.get("glossy")
    passes, truth = lesson.module("passes"), lesson.module("truth")
    ctx = Context(lesson, lesson.solution_dir, StudentRun(), [])
    src = truth.source_map("soft_sun", passes.SOURCE_RES)
    filt = passes.prefiltered(ctx, 10.0, "paraboloid", 128, 1024)
    fig, axes = plt.subplots(1, 4, figsize=(8.4, 2.5))
    for ax, img, title in zip(axes, (src[0], src[1], filt[0], filt[1]),
                              ("source, front (z ≥ 0)", "source, back", "prefiltered n = 10, front",
                               "prefiltered n = 10, back")):
        _show(ax, img, title)
    made = [_save(fig, out, "fig_prefiltered")]
    scenes = []
    for name in ("torus_glossy_n50", "plate_transmission"):
        sc = copy.deepcopy(lesson.scene(name))
        sc.width = sc.height = 256
        sc.name = f"fig_{name}"
        scenes.append(sc)
    imgs = render_submission(lesson, lesson.solution_dir, scenes)
    fig, axes = plt.subplots(1, 2, figsize=(5.4, 2.9))
    for ax, sc, title in zip(axes, scenes, ("torus, glossy coat n = 50", "frosted plate, n = 30")):
        _show(ax, imgs[sc.name], title)
    made.append(_save(fig, out, "fig_glossy"))
    return made
