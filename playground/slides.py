"""``playground slides``: the lecture deck from code — ``slides/deck.toml`` lists the slides, each
figure is made by the repository's own code, and the deck comes out as a PDF (16:9) and as an
editable PPTX, with every figure beside them as a PNG (and, for rendered scenes, a linear EXR).

A slide shows one of:

* ``scenes = ["LESSON/SCENE", ...]``: lesson scenes rendered from the lesson's solution at the
  deck's resolution, side by side (``labels`` under them);
* ``figure = "LESSON/NAME"``: a lesson's composite or plot, ``lessons/LESSON/figures/NAME.png``,
  made here from code (a figure scene rendered from the solution, a composite of the lesson's
  ``figures.py`` written into the deck's folder), or, for a measured plot, taken as ``playground
  bench LESSON --figures`` last wrote it (it is a measurement of a machine, not a picture).

A slide whose lesson does not exist yet is listed as missing in the summary and left out of the
deck — never a placeholder picture. Unchanged slides are not re-rendered: each figure is keyed by
a hash of its slide, its lesson's files, the fixed-function GLSL, the engine and the resolution.
"""
from __future__ import annotations

import hashlib
import json
import shutil
import sys
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .checking import lessons

DECK = lessons.REPO / "slides" / "deck.toml"
PAGE_IN = (13.333, 7.5)                 # 16:9


class SlidesError(ValueError):
    pass


@dataclass
class Slide:
    name: str
    title: str
    caption: str = ""
    formula: str = ""
    scenes: list = field(default_factory=list)
    labels: list = field(default_factory=list)
    figure: str = ""
    status: str = ""                    # built, cached, missing: …
    images: list = field(default_factory=list)    # the PNGs shown, in order


def load(path: Path = DECK, lang: str = "en") -> tuple[dict, list[Slide]]:
    """The deck's head (title, subtitle) and its slides, in the language asked for (a key with
    ``_de`` wins under ``lang="de"``; English where there is none)."""
    from .engine.scene import tomllib
    try:
        data = tomllib.loads(Path(path).read_text(encoding="utf-8"))
    except (OSError, tomllib.TOMLDecodeError) as exc:
        raise SlidesError(f"{path}: cannot read the deck ({exc}); it lists [[slide]] tables with "
                          "name, title and scenes or figure (see slides/README.md)") from None

    def pick(d, key):
        return d.get(f"{key}_{lang}", d.get(key, "")) if lang != "en" else d.get(key, "")
    slides, seen = [], set()
    for i, s in enumerate(data.get("slide", [])):
        name = s.get("name")
        if not name or name in seen or not (bool(s.get("scenes")) ^ bool(s.get("figure"))):
            raise SlidesError(f"{path}: slide {i + 1} needs a new name and either scenes or "
                              f"figure (got {sorted(s)})")
        seen.add(name)
        slides.append(Slide(name, pick(s, "title"), pick(s, "caption"), s.get("formula", ""),
                            list(s.get("scenes", [])), list(s.get("labels", [])),
                            s.get("figure", "")))
    return {"title": pick(data, "title"), "subtitle": pick(data, "subtitle")}, slides


# ---- making the figures --------------------------------------------------------------------------
def _lesson_of(ref: str):
    lesson_id = ref.split("/", 1)[0]
    try:
        return lessons.get(lesson_id)
    except lessons.LessonError:
        return None


def _digest(slide: Slide, px: int) -> str:
    h = hashlib.sha256(json.dumps([slide.scenes, slide.figure, px]).encode())
    roots = {(_lesson_of(r).path if _lesson_of(r) else None) for r in slide.scenes + [slide.figure]}
    files = [p for r in roots if r for p in sorted(r.rglob("*"))
             if p.is_file() and p.suffix in (".py", ".toml", ".glsl", ".frag", ".vert")]
    files += sorted(lessons.REPO.glob("glsl_fixed/*")) + sorted(
        (lessons.REPO / "playground" / "engine").rglob("*.*"))
    for p in files:
        if "__pycache__" not in p.parts:
            h.update(str(p.relative_to(lessons.REPO)).encode() + p.read_bytes())
    return h.hexdigest()


def _render_scenes(slide: Slide, px: int, out: Path) -> list[Path]:
    import copy
    from .checking.submission import render_submission
    from .engine import images
    paths = []
    for i, ref in enumerate(slide.scenes):
        lesson_id, _, scene = ref.partition("/")
        lesson = lessons.get(lesson_id)
        sc = copy.deepcopy(lesson.scene(scene))
        sc.width, sc.height = px, max(1, round(px * sc.height / sc.width))
        img = render_submission(lesson, lesson.require_solution("slides"), [sc])[sc.name]
        if not np.isfinite(img).all():
            raise SlidesError(f"slide {slide.name}: {ref} rendered NaN/Inf; not writing it")
        stem = out / f"{slide.name}_{i}"
        images.write(stem.with_suffix(".exr"), img, half=True)
        paths.append(images.write(stem.with_suffix(".png"), img))
    return paths


_COMPOSITES: dict = {}


class FigureMissing(Exception):
    """A lesson's composite whose input this machine lacks: the slide is listed as missing."""


def _lesson_figure(slide: Slide, out: Path, px: int) -> list[Path]:
    """A lesson's figure, made here from code where code makes it: a figure scene
    (``lessons/LESSON/figures/NAME.toml``) rendered from the solution, a composite of the
    lesson's ``figures.py`` written into the deck's own folder (run once per build); a measured
    plot taken as ``playground bench LESSON --figures`` last wrote it."""
    import copy
    from .checking.submission import render_submission
    from .engine import images
    lesson = _lesson_of(slide.figure)
    name = slide.figure.split("/", 1)[1]
    dest = out / f"{slide.name}_0.png"
    scene_file = lesson.path / "figures" / f"{name}.toml"
    if scene_file.is_file():
        sc = copy.deepcopy(lessons.load_scene(scene_file))
        sc.width, sc.height = px, max(1, round(px * sc.height / sc.width))
        img = render_submission(lesson, lesson.require_solution("slides"), [sc])[sc.name]
        if not np.isfinite(img).all():
            raise SlidesError(f"slide {slide.name}: {scene_file} rendered NaN/Inf")
        images.write(dest.with_suffix(".exr"), img, half=True)
        return [images.write(dest, img)]
    path = lesson.path / "figures" / f"{name}.png"
    if name.startswith("fig_") and lesson.module("figures") is not None:
        where = out.parent / "composites" / lesson.id
        if where not in _COMPOSITES or not (where / f"{name}.png").is_file():
            where.mkdir(parents=True, exist_ok=True)         # once per build folder and lesson
            _COMPOSITES[where] = lesson.module("figures").main(where)
        path = where / f"{name}.png"
        if not path.is_file():          # its input is not on this machine (e.g. ../shared/data)
            raise FigureMissing(f"lessons/{lesson.id}/figures.py made no {name} here (it says "
                                "why above)")
    if not path.is_file():
        raise SlidesError(f"slide {slide.name}: {path} does not exist; `playground figures "
                          f"{lesson.id}` or `playground bench {lesson.id} --figures` writes it")
    shutil.copyfile(path, dest)
    return [dest]


def make_figures(slides, out: Path, px: int, only=None, progress=None) -> None:
    """Each slide's figure into ``out/figures`` (status and images set on the slide)."""
    figs = out / "figures"
    figs.mkdir(parents=True, exist_ok=True)
    cache_path = out / "cache.json"
    cache = json.loads(cache_path.read_text()) if cache_path.is_file() else {}
    for slide in slides:
        if progress:
            progress(slide.name)
        missing = [r for r in slide.scenes + ([slide.figure] if slide.figure else [])
                   if _lesson_of(r) is None]
        if missing:
            slide.status = f"missing: lesson {missing[0].split('/')[0]} is not built yet"
            continue
        key = _digest(slide, px)
        expected = [figs / f"{slide.name}_{i}.png" for i in range(max(1, len(slide.scenes)))]
        if cache.get(slide.name) == key and all(p.is_file() for p in expected) and (
                only is None or slide.name != only):
            slide.status, slide.images = "cached", expected
            continue
        if only is not None and slide.name != only and all(p.is_file() for p in expected):
            slide.status, slide.images = "kept", expected
            continue
        try:
            slide.images = (_render_scenes(slide, px, figs) if slide.scenes
                            else _lesson_figure(slide, figs, px))
        except FigureMissing as exc:
            slide.status = f"missing: {exc}"
            continue
        slide.status = "built"
        cache[slide.name] = key
    cache_path.write_text(json.dumps(cache, indent=1) + "\n")


# ---- the deck --------------------------------------------------------------------------------------
def _read_png(path: Path) -> np.ndarray:
    from .engine import images
    a = images.read(path, raw=True)
    return np.clip(a if a.dtype.kind == "f" else a / 255.0, 0, 1)


def _page(head_or_slide, plt):
    fig = plt.figure(figsize=PAGE_IN)
    if isinstance(head_or_slide, dict):
        fig.text(0.5, 0.56, head_or_slide["title"], ha="center", fontsize=30, wrap=True)
        fig.text(0.5, 0.42, head_or_slide["subtitle"], ha="center", fontsize=16, color="0.3")
        return fig
    s = head_or_slide
    fig.text(0.04, 0.92, s.title, fontsize=26, va="center")
    n = len(s.images)
    top, bottom = 0.84, 0.24 if (s.caption or s.formula) else 0.06
    for i, p in enumerate(s.images):
        ax = fig.add_axes([0.04 + i * 0.92 / n, bottom, 0.92 / n - 0.01, top - bottom])
        ax.imshow(_read_png(p), interpolation="lanczos")
        ax.axis("off")
        if i < len(s.labels):
            ax.set_title(s.labels[i], fontsize=12)
    if s.formula:
        fig.text(0.5, 0.15, s.formula, ha="center", fontsize=20)
    if s.caption:
        fig.text(0.5, 0.06, s.caption, ha="center", fontsize=13, color="0.25", wrap=True)
    return fig


def write_pdf(head, slides, path: Path) -> int:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.backends.backend_pdf import PdfPages
    shown = [s for s in slides if s.images]
    tmp = path.with_name(f".{path.name}.new")
    with PdfPages(tmp) as pdf:
        for item in [head, *shown]:
            fig = _page(item, plt)
            pdf.savefig(fig)
            plt.close(fig)
    tmp.replace(path)
    return 1 + len(shown)


def _formula_png(formula: str, path: Path) -> Path:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig = plt.figure(figsize=(0.01, 0.01))
    fig.text(0, 0, formula, fontsize=24)
    fig.savefig(path, dpi=150, bbox_inches="tight", pad_inches=0.05, transparent=True)
    plt.close(fig)
    return path


def write_pptx(head, slides, path: Path) -> int:
    from pptx import Presentation
    from pptx.util import Inches, Pt
    prs = Presentation()
    prs.slide_width, prs.slide_height = Inches(PAGE_IN[0]), Inches(PAGE_IN[1])
    blank = prs.slide_layouts[6]

    def text(sl, s, x, y, w, h, size, bold=False):
        frame = sl.shapes.add_textbox(Inches(x), Inches(y), Inches(w), Inches(h)).text_frame
        frame.word_wrap = True
        run = frame.paragraphs[0].add_run()
        run.text, run.font.size, run.font.bold = s, Pt(size), bold
    first = prs.slides.add_slide(blank)
    text(first, head["title"], 0.8, 2.6, 11.7, 1.5, 36, bold=True)
    text(first, head["subtitle"], 0.8, 4.2, 11.7, 1.0, 20)
    shown = [s for s in slides if s.images]
    for s in shown:
        sl = prs.slides.add_slide(blank)
        text(sl, s.title, 0.5, 0.3, 12.3, 0.9, 30, bold=True)
        width = 12.3 / len(s.images)
        for i, p in enumerate(s.images):
            img = _read_png(p)
            h_in = min(4.6, (width - 0.1) * img.shape[0] / img.shape[1])
            sl.shapes.add_picture(str(p), Inches(0.5 + i * width), Inches(1.3), height=Inches(h_in))
        if s.formula:
            sl.shapes.add_picture(str(_formula_png(s.formula, p.with_name(f"{s.name}_formula.png"))),
                                  Inches(4.5), Inches(6.0), height=Inches(0.6))
        if s.caption:
            text(sl, s.caption, 0.5, 6.7, 12.3, 0.7, 14)
    tmp = path.with_name(f".{path.name}.new")
    prs.save(tmp)
    tmp.replace(path)
    return len(prs.slides)


def build(out: Path, px: int = 384, only: str | None = None, lang: str = "en",
          deck: Path = DECK, progress: bool | None = None) -> list[Slide]:
    """Make the figures and write ``out/deck.pdf`` and ``out/deck.pptx``; the slides with their
    status. ``only``: rebuild that slide's figure (the others as they are)."""
    for module, package in (("matplotlib", "matplotlib"), ("pptx", "python-pptx")):
        try:
            __import__(module)
        except ImportError:
            raise SlidesError(f"`playground slides` needs {package}, which is not installed: "
                              "pip install -e '.[slides]' (or `bash tools/setup.sh --test`)") \
                from None
    head, slides = load(deck, lang)
    if only is not None and only not in {s.name for s in slides}:
        raise SlidesError(f"{deck}: no slide named {only!r} (slides: "
                          f"{', '.join(s.name for s in slides)})")
    out.mkdir(parents=True, exist_ok=True)
    bar = None
    if progress or (progress is None and sys.stderr.isatty()):
        from tqdm import tqdm
        bar = tqdm(total=len(slides), unit="slide", leave=False)
    try:
        make_figures(slides, out, px, only,
                     progress=(lambda name: (bar.set_description(name), bar.update()))
                     if bar else None)
    finally:
        if bar:
            bar.close()
    write_pdf(head, slides, out / "deck.pdf")
    write_pptx(head, slides, out / "deck.pptx")
    return slides
