"""Metals as complex indices of refraction n + ik per RGB channel, and their Fresnel reflectance.

A spectrum becomes RGB by point sampling: n and k linearly interpolated in wavelength at
:data:`RGB_WAVELENGTHS_NM` = 630, 532, 467 nm, the ITU-R BT.2020 primaries — the one standard
RGB whose primaries are single wavelengths. It is not the colour integral of the spectrum: for
gold and copper, F0 from these samples lies within 0.1 of F0 integrated against the CIE 1931
observer under D65 into linear sRGB (worst: gold's red, 0.94 against 1.04), which is closer
overall than sampling sRGB's dominant wavelengths (611, 549, 464 nm).

Tables come from refractiveindex.info YAML files of type ``tabulated nk`` (wavelength in µm, n, k
per row), read by :func:`load_nk` without a YAML library: only that block is needed.
"""
from __future__ import annotations

import re
from pathlib import Path
from typing import NamedTuple

import numpy as np

from .brdf import fresnel_conductor

RGB_WAVELENGTHS_NM = (630.0, 532.0, 467.0)

# n and k at RGB_WAVELENGTHS_NM, interpolated as rgb_nk does and rounded to 3 decimals, from the
# refractiveindex.info tables: gold, silver, copper from P. B. Johnson & R. W. Christy, "Optical
# constants of the noble metals", Phys. Rev. B 6, 4370 (1972) (main/{Au,Ag,Cu}/nk/Johnson.yml);
# aluminium from A. D. Rakić, "Algorithm for the determination of intrinsic optical constants of
# metal films: application to aluminum", Appl. Opt. 34, 4755 (1995) (main/Al/nk/Rakic.yml).
METALS = {
    "gold": ((0.188, 0.544, 1.325), (3.403, 2.231, 1.863)),
    "silver": ((0.057, 0.054, 0.048), (4.254, 3.429, 2.823)),
    "copper": ((0.275, 1.116, 1.248), (3.373, 2.596, 2.465)),
    "aluminium": ((1.430, 0.939, 0.693), (7.508, 6.420, 5.659)),
}
_ALIASES = {"aluminum": "aluminium"}

_FIX = "give a refractiveindex.info 'tabulated nk' YAML file (rows of wavelength in µm, n, k)"


class NK(NamedTuple):
    """A tabulated complex index: wavelengths (µm, strictly increasing), n, k; source names the
    file in error messages."""
    wavelength_um: np.ndarray
    n: np.ndarray
    k: np.ndarray
    source: str


def _short(line: str) -> str:
    return repr(line.strip()[:40])


def load_nk(path) -> NK:
    """Read a refractiveindex.info ``tabulated nk`` file; ValueError (one line, naming the file and
    the fix) for anything else."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ValueError(f"{path}: no such file; {_FIX}") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ValueError(f"{path}: cannot be read as text ({type(exc).__name__}); {_FIX}") from None
    types = [t.strip("'\"") for t in
             re.findall(r"^[ \t]*(?:-[ \t]+)?type:[ \t]*(.*?)[ \t]*$", text, re.M)]
    if types != ["tabulated nk"]:
        raise ValueError(f"{path}: needs exactly one DATA entry of type 'tabulated nk', found "
                         f"{types or 'none'}; {_FIX}")
    head = re.search(r"^([ \t]*)data:[ \t]*\|[ \t]*$", text, re.M)
    if head is None:
        raise ValueError(f"{path}: no 'data: |' block; {_FIX}")
    first = text.count("\n", 0, head.end()) + 2           # 1-based line number of the first row
    rows = []
    for i, line in enumerate(text[head.end():].split("\n")[1:], start=first):
        if not line.strip():
            continue
        if len(line) - len(line.lstrip()) <= len(head[1]):  # dedented: the block scalar ends
            break
        try:
            row = [float(x) for x in line.split()]
        except ValueError:
            row = []
        if len(row) != 3:
            raise ValueError(f"{path}:{i}: expected three numbers 'wavelength n k', got "
                             f"{_short(line)}; {_FIX}")
        if not np.all(np.isfinite(row)) or row[0] <= 0 or row[1] <= 0 or row[2] < 0:
            raise ValueError(f"{path}:{i}: needs finite wavelength > 0, n > 0, k ≥ 0, got "
                             f"{_short(line)}; fix or remove that row")
        rows.append((i, *row))
    if len(rows) < 2:
        raise ValueError(f"{path}: the 'data' block has {len(rows)} row(s), interpolation needs at "
                         f"least 2; {_FIX}")
    a = np.array(rows)
    bad = np.flatnonzero(np.diff(a[:, 1]) <= 0)
    if bad.size:
        j = bad[0] + 1
        raise ValueError(f"{path}:{int(a[j, 0])}: wavelengths must increase, {a[j, 1]:g} µm "
                         f"follows {a[j - 1, 1]:g} µm; sort the rows and drop repeats")
    return NK(a[:, 1], a[:, 2], a[:, 3], str(path))


def nk_at(table: NK, wavelength_nm):
    """(n, k) at wavelengths in nm, linear in wavelength between rows; ValueError outside the
    table (no extrapolation: metals' n and k change fast outside the visible)."""
    w = np.asarray(wavelength_nm, dtype=np.float64) / 1000.0
    lo, hi = table.wavelength_um[0], table.wavelength_um[-1]
    inside = (w >= lo) & (w <= hi)                        # False for NaN too
    if not np.all(inside):
        out = np.atleast_1d(w)[~np.atleast_1d(inside)][0] * 1000.0
        raise ValueError(f"{table.source}: {out:g} nm is outside the table's {lo * 1000:g}–"
                         f"{hi * 1000:g} nm; use a table that covers it")
    return (np.interp(w, table.wavelength_um, table.n), np.interp(w, table.wavelength_um, table.k))


def rgb_nk(table: NK):
    """(n, k), each of shape (3,), at RGB_WAVELENGTHS_NM."""
    return nk_at(table, RGB_WAVELENGTHS_NM)


def metal_nk(metal):
    """(n, k), each (3,) RGB, for a built-in metal's name, an :class:`NK` table, or an (n, k) pair
    of RGB triples."""
    if isinstance(metal, NK):
        return rgb_nk(metal)
    if isinstance(metal, str):
        name = _ALIASES.get(metal.lower(), metal.lower())
        if name not in METALS:
            raise ValueError(f"unknown metal {metal!r}; use one of {', '.join(METALS)}, or an "
                             "(n, k) pair of RGB triples")
        metal = METALS[name]
    try:
        n, k = (np.broadcast_to(np.asarray(x, dtype=np.float64), (3,)) for x in metal)
    except (TypeError, ValueError):
        raise ValueError(f"a metal is a name ({', '.join(METALS)}) or an (n, k) pair of RGB "
                         f"triples, got {metal!r:.60}") from None
    if not (np.all(np.isfinite(n)) and np.all(np.isfinite(k)) and np.all(n > 0) and np.all(k >= 0)):
        raise ValueError(f"a metal's index needs finite n > 0 and k ≥ 0, got n = {n}, k = {k}")
    return n, k


def fresnel_rgb(cos_theta, metal):
    """Unpolarised conductor Fresnel reflectance per RGB channel, shape (…, 3) for cos θ of
    shape (…)."""
    n, k = metal_nk(metal)
    return fresnel_conductor(cos_theta, n, k)


def f0_rgb(metal):
    """Normal-incidence reflectance F0, shape (3,): ((n − 1)² + k²)/((n + 1)² + k²) per
    channel."""
    return fresnel_rgb(1.0, metal)
