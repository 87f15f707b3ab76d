"""Scenes as TOML files (the format is documented in the README, section "Scene format")."""
from __future__ import annotations

import copy
import sys
from dataclasses import dataclass, field
from pathlib import Path

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib


class SceneError(ValueError):
    """A scene file that cannot be used; the message names the file, the line and the key."""


@dataclass
class Scene:
    name: str
    path: Path | None
    technique: str
    width: int
    height: int
    mesh: dict
    camera: dict
    lights: list
    material: dict = field(default_factory=dict)
    table: dict = field(default_factory=dict)
    render: dict = field(default_factory=dict)
    extra: dict = field(default_factory=dict)    # a lesson's own tables, e.g. [map]

    def to_dict(self) -> dict:
        return {**self.extra, "name": self.name, "technique": self.technique,
                "output": {"width": self.width, "height": self.height}, "mesh": self.mesh,
                "camera": self.camera, "lights": self.lights, "material": self.material,
                "table": self.table, "render": self.render}


def from_dict(data: dict, name: str, path: Path | None = None, tables: dict | None = None,
              text: str | None = None) -> Scene:
    """A Scene from parsed TOML. ``tables``: the lesson's own tables (see
    :mod:`playground.engine.schema`); given, the whole file is validated against the schema
    first (None: only what the engine itself needs, for scenes already validated)."""
    where = str(path) if path else name
    if tables is not None:
        from . import schema
        try:
            schema.validate(data, tables, where, text)
        except schema.SchemaError as exc:
            raise SceneError(str(exc)) from None
    try:
        out = data.get("output", {})
        width, height = int(out.get("width", 128)), int(out.get("height", 128))
        if not (1 <= width <= 8192 and 1 <= height <= 8192):
            raise SceneError(f"{where}: [output] width/height must be 1..8192, got {width}×{height}")
        if "mesh" not in data or "kind" not in data["mesh"]:
            raise SceneError(f"{where}: needs a [mesh] table with a 'kind' (sphere, torus, quad, file)")
        if "technique" not in data:
            raise SceneError(f"{where}: needs 'technique = \"<lesson id>\"' naming the lesson whose "
                             "code shades it (see `playground list`)")
        lights = data.get("lights", [])
        if not isinstance(lights, list):
            raise SceneError(f"{where}: lights must be an array of tables: [[lights]]")
        return Scene(name=name, path=path, technique=str(data["technique"]), width=width,
                     height=height, mesh=dict(data["mesh"]), camera=dict(data.get("camera", {})),
                     lights=[dict(x) for x in lights], material=dict(data.get("material", {})),
                     table=dict(data.get("table", {})), render=dict(data.get("render", {})),
                     extra={k: copy.deepcopy(v) for k, v in data.items() if k not in _KNOWN})
    except (TypeError, ValueError, AttributeError) as exc:
        if isinstance(exc, SceneError):
            raise
        raise SceneError(f"{where}: malformed scene ({exc})") from None


_KNOWN = {"name", "technique", "output", "mesh", "camera", "lights", "material", "table", "render"}
_PARSED: dict = {}


def _parse(path: Path) -> tuple[dict, str]:
    """TOML of a scene file and its text, parsed once per process and file version: a check asks
    for each lesson scene several times, and the grader checks many submissions."""
    key = (path, path.stat().st_mtime_ns)
    if key not in _PARSED:
        text = path.read_text(encoding="utf-8")
        _PARSED[key] = (tomllib.loads(text), text)
    data, text = _PARSED[key]
    return copy.deepcopy(data), text         # callers may change their Scene freely


def apply_settings(data: dict, settings, where: str = "--set") -> dict:
    """A copy of a scene's parsed TOML with ``table.key=value`` settings applied (``--set``):
    the value is read as TOML (``0.2``, ``[1, 0, 0]``, ``true``, ``"exact"``; a bare word is a
    string), a numeric part of the path indexes an array (``lights.0.color``). What the keys
    may be is the schema's to say: the scene is validated after."""
    data = copy.deepcopy(data)
    for setting in settings:
        key, sep, text = str(setting).partition("=")
        parts = [p.strip() for p in key.split(".")]
        if not sep or len(parts) < 2 or not all(parts):
            raise SceneError(f"{where} {setting!r}: write TABLE.KEY=VALUE, e.g. "
                             "material.roughness=0.2 or lights.0.color=[1, 0.9, 0.8]")
        try:
            value = tomllib.loads(f"v = {text.strip()}")["v"]
        except tomllib.TOMLDecodeError:
            value = text.strip()                  # a bare word: the string itself
        node = data
        for i, part in enumerate(parts[:-1]):
            nxt = parts[i + 1]
            if isinstance(node, list):
                if not part.isdigit() or int(part) >= len(node):
                    raise SceneError(f"{where} {setting!r}: {'.'.join(parts[:i])} has "
                                     f"{len(node)} entries; {part!r} is not one of them")
                node = node[int(part)]
            else:
                node = node.setdefault(part, [] if nxt.isdigit() else {})
            if not isinstance(node, (dict, list)):
                raise SceneError(f"{where} {setting!r}: {'.'.join(parts[:i + 1])} is a value, "
                                 "not a table")
        last = parts[-1]
        if isinstance(node, list):
            if not last.isdigit() or int(last) >= len(node):
                raise SceneError(f"{where} {setting!r}: no entry {last!r} to set")
            node[int(last)] = value
        else:
            node[last] = value
    return data


def technique(path) -> str | None:
    """The lesson a scene file names (``technique = "..."``), or None; SceneError if unreadable."""
    return load_raw(Path(path))[0].get("technique")


def load_raw(path: Path) -> tuple[dict, str]:
    try:
        return _parse(path)
    except FileNotFoundError:
        raise SceneError(f"{path}: no such scene file") from None
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise SceneError(f"{path}: not valid TOML ({exc}); see the README's scene format") from None


def load(path, tables: dict | None = None) -> Scene:
    """A scene file; with ``tables`` (the lesson's, see :func:`from_dict`) validated."""
    path = Path(path)
    data, text = load_raw(path)
    return from_dict(data, path.stem, path, tables, text)
