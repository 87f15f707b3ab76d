"""Slide figures of the fresnel lesson: ``playground figures fresnel`` (main(out) writes PNGs).

Each figure is the solution's renders of the lesson's scenes: the two combinations side by side on
one sphere with their difference, and metal against dielectric; the 1999 passes beside the
per-pixel path with their difference.
"""
from __future__ import annotations

import copy
from pathlib import Path

import numpy as np

from playground.checking import lessons
from playground.checking.submission import render_submission
from playground.engine import images

EXPOSURE = 0.6                 # the sky reaches 2: scale before the sRGB clamp at 1


def _grid(path: Path, panels, titles, diff=None, diff_title=""):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    n = len(panels) + (diff is not None)
    fig, axes = plt.subplots(1, n, figsize=(2.6 * n, 2.9), squeeze=False)
    for ax, img, title in zip(axes[0], panels, titles):
        ax.imshow(images.encode_srgb(img[..., :3] * EXPOSURE), interpolation="nearest")
        ax.set_title(title, fontsize=8)
    if diff is not None:
        im = axes[0][-1].imshow(diff, cmap="magma", interpolation="nearest")
        axes[0][-1].set_title(diff_title, fontsize=8)
        fig.colorbar(im, ax=axes[0][-1], shrink=0.8)
    for ax in axes.ravel():
        ax.axis("off")
    new = path.with_name(f".{path.stem}.new.png")
    fig.savefig(new, dpi=110, bbox_inches="tight")
    images.replace_if_changed(new, path)
    plt.close(fig)
    return path


def main(out: Path) -> list[Path]:
    lesson = lessons.get("fresnel")
    names = ["glass_sphere_add", "glass_sphere_blend", "gold_torus", "eta2_torus_blend",
             "fixed_glass_sphere_blend"]
    pixel = copy.deepcopy(lesson.scene("fixed_glass_sphere_blend"))
    pixel.render["path"], pixel.name = "pixel", "fixed_glass_sphere_blend_pixel"
    img = render_submission(lesson, lesson.solution_dir, [lesson.scene(n) for n in names] + [pixel])
    add, blend = img["glass_sphere_add"], img["glass_sphere_blend"]
    cov = add[..., 3] > 0
    written = [_grid(out / "fig_variants.png", [add, blend],
                     ["add: F·Lm + Ld", "blend: F·Lm + (1 − F)·Ld"],
                     np.where(cov, (add - blend)[..., :3].sum(-1), np.nan),
                     "add − blend: F·Ld (sum of RGB)")]
    written.append(_grid(out / "fig_metal_dielectric.png",
                         [img["gold_torus"], img["eta2_torus_blend"]],
                         ["gold, n + ik per channel", "dielectric η 2.0, blend"]))
    fixed, px = img["fixed_glass_sphere_blend"], img[pixel.name]
    cov = (fixed[..., 3] > 0) & (px[..., 3] > 0)
    rel = np.abs(fixed - px)[..., :3].max(-1) / np.maximum(px[..., :3].max(-1), 1e-3)
    written.append(_grid(out / "fig_1999_vs_pixel.png", [fixed, px],
                         ["1999: diffuse pass + blended mirror pass", "per pixel"],
                         np.where(cov, np.minimum(rel, 0.2), np.nan),
                         "relative difference (clipped at 0.2)"))
    return written
