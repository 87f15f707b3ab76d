"""The example notebook runs headless (nbclient, a real Jupyter kernel) and shows what it says:
a rendered image as a PNG and a verdict as an HTML table; the Python API is those three lines."""
import base64

import nbformat
import numpy as np
from nbclient import NotebookClient

from playground import api
from playground.checking import lessons

NOTEBOOK = lessons.REPO / "lessons" / "example.ipynb"


def test_the_example_notebook_runs_and_displays_images_and_verdicts():
    nb = nbformat.read(NOTEBOOK, as_version=4)
    NotebookClient(nb, timeout=300, kernel_name="python3",
                   resources={"metadata": {"path": str(NOTEBOOK.parent)}}).execute()
    outputs = [o for c in nb.cells if c.cell_type == "code" for o in c.outputs]
    assert not [o for o in outputs if o.output_type == "error"]
    pngs = [base64.b64decode(o.data["image/png"]) for o in outputs if "image/png" in o.get("data", {})]
    assert len(pngs) == 2 and all(p.startswith(b"\x89PNG") for p in pngs)
    html = [o.data["text/html"] for o in outputs if "text/html" in o.get("data", {})]
    assert len(html) == 1 and "FAIL" in html[0] and "<table>" in html[0]


def test_pictures_and_verdicts_display_themselves(tmp_path):
    pic = api.render(lessons.get("phong-table").path / "scenes" / "torus_phong_n5.toml")
    assert pic.array.shape == (128, 128, 4) and pic._repr_png_().startswith(b"\x89PNG")
    assert api.show(np.zeros((4, 4, 3)))._repr_png_().startswith(b"\x89PNG")
    wrong = lessons.REPO / "tests" / "submissions" / "phong-table" / "light_reversed"
    v = api.check("phong-table", wrong)
    html = v._repr_html_()
    assert not v.passed and "FAIL" in html and html.count("<tr>") == len(v.checks) + 1
    # what a student's code prints cannot inject markup
    v.checks[0].messages = ["<script>alert(1)</script>"]
    assert "<script>" not in v._repr_html_()
