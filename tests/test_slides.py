"""`playground slides`: the deck from slides/deck.toml, built at a low resolution — every slide
whose lesson exists is there and shows a real picture, the others are listed as missing and left
out, the PDF has the pages and the PPTX opens with python-pptx, an unchanged slide is not
re-rendered, and nothing in the repository is written."""
from __future__ import annotations

import re
import subprocess
import sys

import numpy as np
import pytest

from playground import slides
from playground.checking import lessons, sandbox
from playground.engine import images

pptx = pytest.importorskip("pptx")


@pytest.fixture(scope="module")
def deck(tmp_path_factory):
    out = tmp_path_factory.mktemp("slides")
    before = {p: p.stat().st_mtime_ns for p in lessons.REPO.glob("lessons/*/figures/*")}
    built = slides.build(out, px=48, progress=False)
    after = {p: p.stat().st_mtime_ns for p in lessons.REPO.glob("lessons/*/figures/*")}
    assert before == after, "the deck wrote into lessons/"
    return out, built


def test_every_slide_of_a_built_lesson_is_there_and_the_others_are_missing(deck):
    out, built = deck
    known = {l.id for l in lessons.all_lessons()}
    # the two-normal-maps figure needs the photo-scanned map of ../shared/data
    absent = set() if lessons.get("normal-maps").module("figures").MEASURED.is_file() \
        else {"normal_maps"}
    for s in built:
        refs = s.scenes + ([s.figure] if s.figure else [])
        if all(r.split("/")[0] in known for r in refs) and s.name not in absent:
            assert s.status == "built" and s.images, s
        else:
            assert s.status.startswith("missing") and not s.images, s
    assert {s.name for s in built if s.status.startswith("missing")} == absent


def test_no_figure_is_blank_or_non_finite(deck):
    out, built = deck
    for s in built:
        for png in s.images:
            a = images.read(png, raw=True)
            assert a.std() > 0.01, png                       # not one flat colour
        for i in range(len(s.scenes)):
            exr = images.read(out / "figures" / f"{s.name}_{i}.exr")
            assert np.isfinite(exr).all() and exr[..., :3].max() > 0, (s.name, i)


def test_pdf_and_pptx_have_one_page_a_slide_and_the_title(deck):
    out, built = deck
    shown = [s for s in built if s.images]
    pdf = (out / "deck.pdf").read_bytes()
    assert pdf.startswith(b"%PDF") and len(re.findall(rb"/Type\s*/Page\b", pdf)) == 1 + len(shown)
    prs = pptx.Presentation(str(out / "deck.pptx"))
    assert len(prs.slides) == 1 + len(shown)
    assert abs(prs.slide_width / prs.slide_height - 16 / 9) < 0.01
    texts = [" ".join(sh.text_frame.text for sh in sl.shapes if sh.has_text_frame)
             for sl in prs.slides]
    assert "Hardware-accelerated" in texts[0]
    assert all(s.title in t for s, t in zip(shown, texts[1:]))


def test_unchanged_slides_are_not_rendered_again_and_only_rebuilds_one(deck):
    out, _ = deck
    again = slides.build(out, px=48, progress=False)
    assert {s.status for s in again if s.images} == {"cached"}
    one = slides.build(out, px=48, only="refraction", progress=False)
    assert [s.name for s in one if s.status == "built"] == ["refraction"]


def test_a_second_folder_in_the_same_process_gets_its_own_composites(tmp_path):
    deck = tmp_path / "deck.toml"
    deck.write_text('title = "t"\nsubtitle = "s"\n[[slide]]\nname = "v"\ntitle = "variants"\n'
                    'figure = "fresnel/fig_variants"\n')
    for folder in ("a", "b"):
        built = slides.build(tmp_path / folder, px=32, deck=deck, progress=False)
        assert built[0].status == "built" and built[0].images[0].is_file()


def test_german_titles_and_a_bad_deck(deck, tmp_path):
    _, slides_de = slides.load(lang="de")
    assert next(s for s in slides_de if s.name == "refraction").title.startswith("Brechung")
    bad = tmp_path / "deck.toml"
    bad.write_text('title = "x"\n[[slide]]\nname = "a"\n')
    r = subprocess.run([sys.executable, "-m", "playground", "slides", "--deck", str(bad), "-o",
                        str(tmp_path / "o")], capture_output=True, text=True,
                       env=sandbox.child_env())
    assert r.returncode == 2 and "slide 1 needs" in r.stderr and "Traceback" not in r.stderr
