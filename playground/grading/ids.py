"""Student ids: what a student folder's name (which may be hostile, or not UTF-8) becomes in file
names, result rows and the console. Used by the grader and by its result files alike.

An id is the folder name itself when that is already safe everywhere: lower-case ASCII letters,
digits and ``-_.``, not starting with ``.`` or ``-``, not ending with ``.``, not a reserved
Windows device name, at most :data:`MAX_READABLE` characters. Any other name keeps what it can
of itself (accents dropped, every other character a ``_``, cut to :data:`MAX_READABLE`) and gets
``-`` plus the first :data:`HASH_HEX` hex digits of the SHA-256 of its exact bytes. A kept name
never ends like a hash suffix (such a name gets a hash of its own), so a kept id and a hashed id
never meet, and two kept ids differ in more than case (they have no upper case): ids stay
distinct on case-insensitive file systems too. :func:`class_ids` settles the one case left, two
hashes that agree in their first digits, with a longer hash.
"""
from __future__ import annotations

import hashlib
import os
import re
import unicodedata

MAX_READABLE = 64            # characters kept of a name; an id is at most 64 + 1 + 8 = 73
HASH_HEX = 8
MAX_ID = 80
_KEPT = re.compile(r"[a-z0-9_.-]+")
_NOT_KEPT = re.compile(r"[^A-Za-z0-9_.-]+")
_HASHED = re.compile(r"-[0-9a-f]{8,64}$")
# DOS device names: reserved on Windows (also with an extension, ``con.txt``), in any case
_RESERVED = ({"con", "prn", "aux", "nul", "clock$", "conin$", "conout$"}
             | {f"{p}{n}" for p in ("com", "lpt") for n in "0123456789¹²³"})


def _raw(name) -> bytes:
    return name if isinstance(name, bytes) else os.fsencode(name)


def _readable(raw: bytes) -> str:
    """The name's bytes as ASCII letters, digits and ``-_.``: accents dropped (é -> e), other
    characters (and bytes that are not UTF-8) one ``_`` per run; no leading ``.``/``-``/``_``,
    no trailing ``.``/``_``."""
    text = raw.decode("utf-8", "replace")
    text = "".join(unicodedata.normalize("NFKD", c).encode("ascii", "ignore").decode("ascii")
                   or "_" for c in text)
    text = _NOT_KEPT.sub("_", text)
    return text.lstrip("._-").rstrip("._")


def _reserved(text: str) -> bool:
    return text.split(".", 1)[0].lower() in _RESERVED


def safe_id(name, hex_digits: int = HASH_HEX) -> str:
    """A deterministic id for a student folder name (a str, with surrogate escapes when the name
    is not UTF-8, or bytes) that is safe as a file name on every file system, in a CSV cell, an
    URL and on a terminal: at most :data:`MAX_ID` characters of ``[A-Za-z0-9_.-]``.

    Unique: see the module's docstring (and :func:`class_ids` for a whole class)."""
    raw = _raw(name)
    text = raw.decode("ascii", "replace")
    if (_KEPT.fullmatch(text) and text[0] not in ".-" and text[-1] != "."
            and len(text) <= MAX_READABLE and not _HASHED.search(text) and not _reserved(text)):
        return text
    readable = _readable(raw)
    if _reserved(readable):
        readable = "_" + readable
    digest = hashlib.sha256(raw).hexdigest()[:hex_digits]
    keep = min(MAX_READABLE, MAX_ID - 1 - hex_digits)
    readable = (readable[:keep].rstrip("._") or "student")
    return f"{readable}-{digest}"


def class_ids(names) -> dict:
    """Each name's id, distinct within the class even where two names' hashes share their first
    :data:`HASH_HEX` hex digits (compared case-insensitively): those get longer hashes."""
    names = sorted(set(names), key=_raw)
    ids = {n: safe_id(n) for n in names}
    for digits in (16, 32, 64):
        seen: dict = {}
        for n in names:
            seen.setdefault(ids[n].lower(), []).append(n)
        clashes = [n for group in seen.values() if len(group) > 1 for n in group]
        if not clashes:
            break
        for n in clashes:
            ids[n] = safe_id(n, digits)
    return ids


def display_name(name) -> str:
    """The name as text: bytes that are not UTF-8 become U+FFFD (for result files; see
    :func:`terminal` for what may be printed)."""
    return _raw(name).decode("utf-8", "replace")


_BIDI = "\u061c\u200e\u200f\u202a\u202b\u202c\u202d\u202e\u2066\u2067\u2068\u2069"
_UNSAFE = re.compile("[\x00-\x1f\x7f-\x9f\ud800-\udfff\u2028\u2029" + _BIDI + "]")
_UNSAFE_KEEP_LINES = re.compile("[\x00-\x08\x0b-\x1f\x7f-\x9f\ud800-\udfff\u2028\u2029"
                                + _BIDI + "]")


def _escape(m: re.Match) -> str:
    c = ord(m.group())
    if 0xdc80 <= c <= 0xdcff:         # a byte that is not UTF-8, as os.fsdecode carries it
        return f"\\x{c - 0xdc00:02x}"
    return f"\\x{c:02x}" if c < 0x100 else f"\\u{c:04x}"


def terminal(text, keep_lines: bool = False) -> str:
    """Text that is safe to print on a terminal: control characters (C0, DEL, C1: ESC starts
    colour, title (OSC) and other sequences, ``\\x9b`` is a one-byte CSI), lone surrogates (bytes
    that are not UTF-8), line separators and bidirectional overrides become visible escapes
    (``\\x1b``, ``\\xff``, ``\\u202e``). With ``keep_lines``, newlines and tabs stay."""
    if isinstance(text, bytes):
        text = os.fsdecode(text)
    return (_UNSAFE_KEEP_LINES if keep_lines else _UNSAFE).sub(_escape, str(text))
