"""Slide figures of the envmaps lesson: ``playground figures envmaps`` (main(out) writes PNGs).

Each figure is computed: the solution's renders (reference maps, the solution's shader) beside
the exact mirror (the environment at the exact per-pixel reflection vector), with error maps.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from playground.engine import images
from playground.checking import lessons

from . import calls, passes, truth

EXPOSURE = 0.6                 # the sky reaches 2: scale before the sRGB clamp at 1


def _show(img):
    return images.encode_srgb(np.asarray(img)[..., :3] * EXPOSURE)


def _rel_error(img, exact):
    cov = exact[..., 3] > 0
    e = np.abs(img[..., :3] - exact[..., :3]).max(-1) / (exact[..., :3].max(-1) + 0.05)
    return np.where(cov, e, np.nan)


def _grid(path: Path, panels, titles, errors=None, cols=None):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    cols = cols or len(panels)
    rows = 1 + (errors is not None)
    fig, axes = plt.subplots(rows, cols, figsize=(2.6 * cols, 2.7 * rows), squeeze=False)
    for ax, img, title in zip(axes[0], panels, titles):
        ax.imshow(_show(img), interpolation="nearest")
        ax.set_title(title, fontsize=8)
    if errors is not None:
        for ax, err in zip(axes[1], errors):
            if err is None:
                ax.set_visible(False)
                continue
            im = ax.imshow(err, vmin=0, vmax=0.5, cmap="magma", interpolation="nearest")
            ax.set_title(f"error, mean {np.nanmean(err):.3f}", fontsize=8)
        fig.colorbar(im, ax=axes[1].tolist(), shrink=0.8, label="|yours − exact| / (exact + 0.05)")
    for ax in axes.ravel():
        ax.axis("off")
    new = path.with_name(f".{path.stem}.new.png")
    fig.savefig(new, dpi=110, bbox_inches="tight")
    images.replace_if_changed(new, path)
    plt.close(fig)
    return path


def main(out: Path) -> list[Path]:
    lesson = lessons.get("envmaps")
    written = []

    # 1. one mirror ball, three maps, the exact mirror, error maps
    names = ["mirror_sphere_map", "mirror_cube", "mirror_paraboloid"]
    imgs = [passes.render_with(lesson.scene(n)) for n in names]
    exact = passes.exact(lesson.scene(names[0]))
    titles = [f"{calls.map_spec(lesson.scene(n))['kind']} map, res {calls.map_spec(lesson.scene(n))['res']}"
              for n in names] + ["exact"]
    written.append(_grid(out / "fig_three_maps.png", imgs + [exact], titles,
                         [_rel_error(i, exact) for i in imgs] + [None]))

    # 2. view independence: the paraboloid map on two spheres under a rotated view, against a
    #    sphere map made for the original view, used the 1999 way (texgen in the current eye space)
    two = lesson.scene("two_spheres_rotated")
    stale = passes.variant("two_spheres_rotated", map={"kind": "sphere", "res": 96,
                                                            "view": lesson.scene("mirror_sphere_map").camera},
                        render={"path": "vertex"})
    fresh = passes.variant("two_spheres_rotated", map={"kind": "sphere", "res": 96},
                        render={"path": "vertex"})
    ex2 = passes.exact(two)
    panels = [passes.render_with(two), passes.render_with(stale), passes.render_with(fresh), ex2]
    written.append(_grid(out / "fig_view_independence.png", panels,
                         ["paraboloid (one map, any view)", "sphere map of the old view",
                          "sphere map rebuilt for this view", "exact"],
                         [_rel_error(p, ex2) for p in panels[:3]] + [None]))

    # 3. seams, magnified: paraboloid rim without / with guard band, cube edge seamless off / on
    seam = lesson.scene("paraboloid_seam")
    edge = lesson.scene("cube_edge")
    panels = [passes.render_with(seam, truth.truth(seam, guard=False)), passes.render_with(seam),
              passes.exact(seam), passes.render_with(passes.variant("cube_edge", map={"seamless": False})),
              passes.render_with(edge), passes.exact(edge)]
    written.append(_grid(out / "fig_seams.png", panels,
                         ["paraboloid rim, no guard band", "… with guard band", "exact",
                          "cube edge, seamless off", "… seamless on", "exact"]))

    # 4. per pixel against the 1999 pipeline (texgen + texture matrix, two blended passes)
    tm = lesson.scene("paraboloid_texmatrix")
    px = passes.variant("paraboloid_texmatrix", render={"path": "pixel"})
    ex4 = passes.exact(tm)
    panels = [passes.render_with(tm), passes.render_with(px), ex4]
    written.append(_grid(out / "fig_texture_matrix.png", panels,
                         ["1999: texgen + texture matrix", "per pixel", "exact"],
                         [_rel_error(p, ex4) for p in panels[:2]] + [None]))
    return written
