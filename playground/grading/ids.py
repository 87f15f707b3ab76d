"""Student ids: what a student folder's name (which may be hostile, or not UTF-8) becomes in file
names, result rows and the console. Used by the grader and by its result files alike."""
from __future__ import annotations

import os


def safe_id(name: str) -> str:
    """A file-system-safe, deterministic id for a student folder name (which may be hostile or
    not UTF-8): readable characters kept, the rest hex-escaped."""
    raw = os.fsencode(name)
    # ASCII only: a byte >= 0x80 read as Latin-1 may be "alphanumeric" (ÿ), which made the id
    # depend on how the name was decoded, and two names one id
    out = "".join(chr(b) if (chr(b).isascii() and chr(b).isalnum()) or chr(b) in "-_." else
                  f"%{b:02x}" for b in raw)
    return out.lstrip(".") or "%2e"


def display_name(name: str) -> str:
    return os.fsencode(name).decode("utf-8", "replace")
