"""Lesson normal-maps, its part of the scene format: the tables and keys its scenes may hold,
as schema types (see the README, "Scene format"). Loaded only where a scene file is
validated, never by a render: msgspec's import is 15–20 ms of a cold check."""
from __future__ import annotations

from typing import Annotated, Literal

from playground.engine import schema


class Material(schema.Table, kw_only=True):
    model: Literal["phong", "torrance-sparrow"] = "phong"
    exponent: Annotated[float, schema.Meta(gt=0, description="phong: the lobe (r·v)^n")] = 20.0
    roughness: Annotated[float, schema.Meta(gt=0, description="torrance-sparrow: m")] = 0.3
    eta: Annotated[float, schema.Meta(gt=0, description="torrance-sparrow: F's index")] = 1.5
    ambient: schema.Colour = (0.0, 0.0, 0.0)
    diffuse: schema.Colour
    specular: schema.Colour


class Map(schema.Table, kw_only=True):
    source: Annotated[Literal["wallpaper", "student_bump", "object", "file"], schema.Meta(
        description="wallpaper: the procedural height field's tangent-space map; student_bump: "
                    "your height_to_normals() of it; object: an object-space map of the same "
                    "for the scene's sphere, torus or quad; file: a tangent-space map file")] = \
        "wallpaper"
    strength: Annotated[float, schema.Meta(gt=0, description="height units per texel")] = 4.0
    uv_scale: Annotated[tuple[float, float], schema.Meta(
        description="the map's repeats along u and v; negative mirrors (object: the "
                    "pattern's, baked into the map)")] = (1.0, 1.0)
    precision: Literal["float32", "float16", "uint8"] = "float32"
    mipmaps: Annotated[bool, schema.Meta(
        description="mip-map the map (2 × 2 box levels) and filter trilinearly")] = False
    path: Annotated[str, schema.Meta(description="file: relative to the scene file")] = ""
    convention: Annotated[Literal["opengl", "directx"], schema.Meta(
        description="file: y along +v (OpenGL) or -v (DirectX)")] = "opengl"


class Render(schema.Render, kw_only=True):
    path: Literal["pixel", "vertex"] = "pixel"
    output: Annotated[Literal["shade", "normal", "tangent", "coords"], schema.Meta(
        description="pixel path: the shading, or a debug view (the lesson's VIEWS)")] = "shade"


SCENE_TABLES = {"material": Material, "map": Map, "render": Render}
