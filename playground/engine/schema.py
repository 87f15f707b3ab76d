"""The scene format as one schema (msgspec), from which both the checks of a scene file and the
README's table of its keys come. A lesson adds its own tables and keys (``SCENE_TABLES`` in its
``passes.py``: ``[material]``, the lesson's keys of ``[render]`` and ``[table]``, tables of its
own such as envmaps' ``[map]``), written with the same types.

Errors are the user's: each names the file, the line where the key is, the table and key, what
was given and what is allowed, with "did you mean" for a misspelt key, table or value.
"""
from __future__ import annotations

import difflib
import re
from typing import Annotated, Literal, Union

import msgspec

Meta = msgspec.Meta
Vec2 = Annotated[tuple[float, float], Meta(description="[x, y]")]
Vec3 = Annotated[tuple[float, float, float], Meta(description="[x, y, z]")]
NonNegative = Annotated[float, Meta(ge=0)]
Colour = Annotated[tuple[NonNegative, NonNegative, NonNegative], Meta(description="linear RGB")]
PositiveFloat = Annotated[float, Meta(gt=0)]
Count = Annotated[int, Meta(ge=3, le=4096)]


class Table(msgspec.Struct, forbid_unknown_fields=True, kw_only=True):
    """Base of every table: unknown keys are errors."""


class Output(Table, kw_only=True):
    width: Annotated[int, Meta(ge=1, le=8192, description="pixels")] = 128
    height: Annotated[int, Meta(ge=1, le=8192, description="pixels")] = 128


class _Mesh(Table, tag_field="kind", kw_only=True):
    instances: list[Vec3] = []          # copies moved by each offset (one draw call)


class Sphere(_Mesh, tag="sphere", kw_only=True):
    radius: PositiveFloat = 1.0
    segments: Count = 64
    rings: Count = 32
    normals: Annotated[Literal["interpolated", "exact"], Meta(
        description="per-pixel paths: the mesh's interpolated normal, or the sphere's own where "
                    "the pixel's ray meets it")] = "interpolated"


class Torus(_Mesh, tag="torus", kw_only=True):
    major_radius: PositiveFloat = 1.0
    minor_radius: PositiveFloat = 0.4
    segments: Count = 64
    sides: Count = 32


class Quad(_Mesh, tag="quad", kw_only=True):
    width: PositiveFloat = 2.0
    height: PositiveFloat = 2.0


class MeshFile(_Mesh, tag="file", kw_only=True):
    path: Annotated[str, Meta(description="OBJ/PLY/GLB/STL, relative to the scene file")]


class Camera(Table, kw_only=True):
    projection: Literal["orthographic", "perspective"] = "orthographic"
    eye: Vec3 = (0.0, 0.0, 5.0)
    target: Vec3 = (0.0, 0.0, 0.0)
    up: Vec3 = (0.0, 1.0, 0.0)
    half_height: Annotated[PositiveFloat, Meta(description="orthographic: world units")] = 1.5
    fov_y: Annotated[float, Meta(gt=0, lt=180, description="perspective: degrees")] = 40.0
    near: PositiveFloat = 0.1
    far: PositiveFloat = 100.0
    pixel_offset: Annotated[Vec2, Meta(description="sub-pixel shift, pixels")] = (0.0, 0.0)


class Light(Table, kw_only=True):
    kind: Literal["directional"] = "directional"
    direction: Annotated[Vec3, Meta(description="towards the light; not zero")] = (0.0, 0.0, 1.0)
    color: Colour = (1.0, 1.0, 1.0)


class TableSpec(Table, kw_only=True):
    """``[table]``: lookup tables. A lesson adds its own keys by subclassing."""
    size: Annotated[int, Meta(ge=2, le=16384, description="entries per axis")] = 256
    precision: Literal["float32", "float16", "uint8"] = "float32"


class Render(Table, kw_only=True):
    """``[render]``: a lesson adds its own keys (its paths) by subclassing."""
    framebuffer: Literal["float32", "uint8"] = "float32"


CORE = {"output": Output, "mesh": Union[Sphere, Torus, Quad, MeshFile], "camera": Camera,
        "lights": list[Light], "table": TableSpec, "render": Render}


class SchemaError(ValueError):
    """A scene file that does not follow the schema; the message says where and how."""


def validate(data: dict, lesson_tables: dict, where: str, text: str | None = None) -> None:
    """Check a parsed scene file (``data``) against the core tables and the lesson's
    (``lesson_tables``: name -> Struct type, overriding the core's ``table``/``render``).
    ``text`` (the file's TOML) lets the message give the key's line. Raises SchemaError."""
    tables = {**CORE, **lesson_tables}
    for name in data:
        if name not in tables and name != "technique":
            raise SchemaError(_at(where, text, name, None) + f"unknown table [{name}]"
                              + _did_you_mean(name, [*tables, "technique"])
                              + f"; a scene has {', '.join(f'[{t}]' for t in tables)}.")
    for name, kind in tables.items():
        if name not in data:
            continue
        try:
            msgspec.convert(data[name], kind, strict=False)
        except msgspec.ValidationError as exc:
            raise SchemaError(_explain(where, text, name, kind, str(exc), data[name])) from None
    for i, light in enumerate(data.get("lights", [])):
        if isinstance(light, dict) and all(abs(float(c)) < 1e-12 for c in light.get("direction", [1])):
            raise SchemaError(_at(where, text, "lights", "direction")
                              + f"[[lights]] #{i + 1}: direction is zero; it points towards the "
                              "light, e.g. [0.5, 1.0, 0.8].")
    cam = data.get("camera", {})
    if cam.get("eye") is not None and list(cam.get("eye")) == list(cam.get("target", [0, 0, 0])):
        raise SchemaError(_at(where, text, "camera", "eye") + "[camera] eye and target are the "
                          f"same point {list(cam['eye'])}: the camera would look nowhere.")
    if float(cam.get("near", 0.1)) >= float(cam.get("far", 100.0)):
        raise SchemaError(_at(where, text, "camera", "near") + "[camera] near must be less than "
                          "far.")


def _explain(where, text, table, kind, msg: str, given) -> str:
    """msgspec's message, in the user's terms: [table] key, given, allowed, did you mean."""
    path = re.search(r"at `\$(.*)`", msg)
    tokens = [(name or int(index)) for name, index in
              re.findall(r"\.(\w+)|\[(\d+)\]", path.group(1) if path else "")]
    keys = [k for k in tokens if isinstance(k, str)]
    key = keys[-1] if keys else None
    head = msg.split(" - at ")[0]
    items = [k for k in tokens if isinstance(k, int)]
    label = (f"[[{table}]] #{items[0] + 1}" if items and table == "lights" else f"[{table}]") + \
        (f" {'.'.join(keys)}" if keys else "")
    unknown = re.match(r"Object contains unknown field `(\w+)`", head)
    struct = _struct_at(kind, _lookup(given, tokens[:1]) if items else given, keys)
    if unknown:
        bad = unknown.group(1)
        fields = list(getattr(struct, "__struct_fields__", ())) if struct else []
        return (_at(where, text, table, bad) + f"{label} has no key {bad!r}"
                + _did_you_mean(bad, fields)
                + (f"; its keys are {', '.join(fields)}." if fields else "."))
    value = _lookup(given, tokens)
    if key == "kind" and table == "mesh":
        kinds = ["sphere", "torus", "quad", "file"]
        return (_at(where, text, table, key) + f"[mesh] kind = {value!r} is not a mesh"
                + _did_you_mean(str(value), kinds) + f"; the kinds are {', '.join(kinds)}.")
    allowed = _allowed(struct, key)
    if allowed:
        return (_at(where, text, table, key) + f"{label} = {value!r} is not allowed"
                + _did_you_mean(str(value), allowed)
                + f"; allowed: {', '.join(map(repr, allowed))}.")
    return (_at(where, text, table, key) + f"{label} = {value!r}: "
            + head[0].lower() + head[1:] + ".")


def _struct_at(kind, given, keys):
    """The Struct type the failing key belongs to (a mesh kind's own, say)."""
    t = kind
    if getattr(t, "__origin__", None) is Union:
        tag = given.get("kind") if isinstance(given, dict) else None
        t = next((a for a in t.__args__ if getattr(a, "__struct_config__", None)
                  and a.__struct_config__.tag == tag), None)
    if getattr(t, "__origin__", None) is list:
        t = t.__args__[0]
    return t if isinstance(t, type) and issubclass(t, msgspec.Struct) else None


def _allowed(struct, key) -> list:
    """The values a key may take, where the schema lists them (a Literal)."""
    if struct is None:
        return []
    for f in msgspec.inspect.type_info(struct).fields:
        if f.name == key:
            t = f.type.type if isinstance(f.type, msgspec.inspect.Metadata) else f.type
            return list(t.values) if isinstance(t, msgspec.inspect.LiteralType) else []
    return []


def _lookup(given, tokens):
    for k in tokens:
        if isinstance(k, int):
            given = given[k] if isinstance(given, list) and k < len(given) else None
        else:
            given = given.get(k) if isinstance(given, dict) else None
    return given


def _did_you_mean(word: str, options) -> str:
    close = difflib.get_close_matches(word, [str(o) for o in options], n=1, cutoff=0.6)
    return f" (did you mean {close[0]!r}?)" if close else ""


def _at(where: str, text: str | None, table: str, key: str | None) -> str:
    """``file:line: `` for the key of a table (its first line in the file), else ``file: ``."""
    if text:
        lines = text.splitlines()
        in_table = table is None
        for i, line in enumerate(lines, 1):
            s = line.strip()
            if re.match(r"^\[\[?\s*" + re.escape(table) + r"\s*\]\]?", s):
                in_table = True
                if key is None:
                    return f"{where}:{i}: "
                continue
            if s.startswith("[") and in_table:
                in_table = False
            if key and in_table and re.match(re.escape(key) + r"\s*=", s):
                return f"{where}:{i}: "
    return f"{where}: "


def describe(lesson_tables: dict | None = None, core: bool = True) -> str:
    """The schema as Markdown rows: table, key, type and allowed values, default. ``core``:
    the core tables too (else the lesson's alone)."""
    rows = []
    tables = {**(CORE if core else {}), **(lesson_tables or {})}
    for name, kind in tables.items():
        kinds = kind.__args__ if getattr(kind, "__origin__", None) is Union else (
            (kind.__args__[0],) if getattr(kind, "__origin__", None) is list else (kind,))
        for k in kinds:
            tag = getattr(getattr(k, "__struct_config__", None), "tag", None)
            label = f"[{name}]" + (f" kind = \"{tag}\"" if tag else "")
            if name == "lights":
                label = "[[lights]]"
            info = msgspec.inspect.type_info(k)
            for f in info.fields:
                default = f.default if f.default is not msgspec.NODEFAULT else (
                    f.default_factory() if f.default_factory is not msgspec.NODEFAULT else None)
                rows.append(f"| `{label}` | `{f.name}` | {_kind(f.type)} | "
                            f"{'—' if f.required else _default(default)} |")
    return "| table | key | type | default |\n|---|---|---|---|\n" + "\n".join(rows)


def _kind(t) -> str:
    ti = msgspec.inspect
    if isinstance(t, ti.Metadata):
        desc = (t.extra_json_schema or {}).get("description")
        return _kind(t.type) + (f" ({desc})" if desc else "")
    if isinstance(t, (ti.IntType, ti.FloatType)):
        bounds = [f"{op} {getattr(t, a):g}" for a, op in (("gt", ">"), ("ge", "≥"), ("lt", "<"),
                                                          ("le", "≤")) if getattr(t, a) is not None]
        return ("integer" if isinstance(t, ti.IntType) else "number") + \
            (f" {', '.join(bounds)}" if bounds else "")
    if isinstance(t, ti.LiteralType):
        return " \\| ".join(f'"{v}"' for v in t.values)
    if isinstance(t, ti.TupleType):
        return f"{len(t.item_types)} numbers" + (
            " " + _kind(t.item_types[0]).split(" ", 1)[1] if " " in _kind(t.item_types[0]) else "")
    if isinstance(t, ti.ListType):
        return f"list of {_kind(t.item_type)}"
    if isinstance(t, ti.UnionType):
        return " or ".join(_kind(x) for x in t.types if not isinstance(x, ti.NoneType))
    if isinstance(t, ti.StructType):
        return "table: " + ", ".join(f.name for f in t.fields)
    return {ti.StrType: "string", ti.BoolType: "true \\| false"}.get(type(t), type(t).__name__)


def _default(v) -> str:
    if isinstance(v, tuple):
        return "`[" + ", ".join(f"{x:g}" for x in v) + "]`"
    if isinstance(v, str):
        return f'`"{v}"`'
    if isinstance(v, bool):
        return f"`{str(v).lower()}`"
    if v is None:
        return "none"
    return f"`{v}`" if v != [] else "`[]`"
