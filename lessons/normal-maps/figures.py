"""Slide figures of the normal-maps lesson: ``playground figures normal-maps`` (main(out) writes
PNGs). ``fig_two_maps``: two Phong-lit normal maps side by side on one quad, the procedural
wallpaper and the photo-scanned 16-bit map of ``../shared/data`` (CC0), loaded as a user's map
would be; without that file the figure is not made (and the deck lists it as missing), never
drawn with a stand-in."""
from __future__ import annotations

import copy
from pathlib import Path

import numpy as np

from playground.checking import lessons
from playground.checking.submission import render_submission
from playground.engine import images

MEASURED = Path(__file__).resolve().parents[2].parent / "shared" / "data" / \
    "rosewood_veneer1_nor_gl_1k.png"


def two_maps(size: int = 256) -> dict:
    """The quad scene lit by Phong with each map: {"wallpaper": image, "measured": image}."""
    lesson = lessons.get("normal-maps")
    base = copy.deepcopy(lesson.scene("quad_mirrored_phong_8bit"))
    base.width = base.height = size
    base.extra["map"].update(uv_scale=[1.0, 1.0], precision="float32")
    base.table["size"] = 512                     # the 2D table resolves the tighter lobe
    # a tight lobe whose flank lies on the quad: the light 10° from the view's mirror direction,
    # where a normal leaning 2° (the scanned map's mean) changes the highlight most
    v = np.asarray(base.camera["eye"], float) - base.camera["target"]
    v /= np.linalg.norm(v)
    mirror = 2 * v[2] * np.array([0.0, 0.0, 1.0]) - v
    a = np.radians(10.0)
    base.lights[0]["direction"] = list(mirror * np.cos(a) + np.cross([1.0, 0, 0], mirror) * np.sin(a))
    base.material.update(exponent=60.0, diffuse=[0.25, 0.22, 0.2], specular=[0.7, 0.65, 0.6])
    ours = copy.deepcopy(base)
    ours.name = "fig_wallpaper"
    scanned = copy.deepcopy(base)
    scanned.name = "fig_measured"
    # a crop of about 300 texels: magnified, not minified (the lesson has no mip-maps)
    scanned.extra["map"].update(source="file", path=str(MEASURED), convention="opengl",
                                uv_scale=[0.3, 0.3])
    out = render_submission(lesson, lesson.solution_dir, [ours, scanned])
    return {"wallpaper": out[ours.name], "measured": out[scanned.name]}


def main(out: Path) -> list[Path]:
    if not MEASURED.is_file():
        print(f"fig_two_maps: not made, {MEASURED} is not here (../shared/data)")
        return []
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    imgs = two_maps()
    fig, axes = plt.subplots(1, 2, figsize=(5.4, 2.9))
    for ax, (key, title) in zip(axes, (("wallpaper", "procedural wallpaper (height → normals)"),
                                       ("measured", "photo-scanned, 16-bit PNG (CC0)"))):
        ax.imshow(images.encode_srgb(imgs[key][..., :3]), interpolation="nearest")
        ax.set_title(title, fontsize=8)
        ax.axis("off")
    path = out / "fig_two_maps.png"
    new = path.with_name(f".{path.stem}.new.png")
    fig.savefig(new, dpi=110, bbox_inches="tight")
    plt.close(fig)
    return [images.replace_if_changed(new, path)]
