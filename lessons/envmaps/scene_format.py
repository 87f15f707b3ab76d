"""Lesson envmaps, its part of the scene format: the tables and keys its scenes may hold,
as schema types (see the README, "Scene format"). Loaded only where a scene file is
validated, never by a render: msgspec's import is 15–20 ms of a cold check."""
from __future__ import annotations

from typing import Annotated, Literal

from playground.engine import schema


class MapView(schema.Table, kw_only=True):
    eye: schema.Vec3
    target: schema.Vec3 = (0.0, 0.0, 0.0)


class Map(schema.Table, kw_only=True):
    kind: Literal["sphere", "cube", "paraboloid"] = "paraboloid"
    res: Annotated[int, schema.Meta(ge=4, le=4096, description="texels per side")] = 64
    samples: Annotated[int, schema.Meta(ge=1, le=16, description="sub-samples per axis")] = 2
    precision: Literal["float32", "float16", "uint8"] = "float32"
    seamless: Annotated[bool, schema.Meta(description="cube maps")] = True
    environment: Annotated[str, schema.Meta(description='"default" or a lat-long file')] = \
        "default"
    environment_convention: Annotated[
        Literal["playground", "mitsuba", "threejs"],
        schema.Meta(description="the renderer the lat-long file was made for")] = "playground"
    view: Annotated[MapView | None, schema.Meta(description="a sphere map's view")] = None


class Render(schema.Render, kw_only=True):
    path: Literal["pixel", "vertex"] = "pixel"


SCENE_TABLES = {"render": Render, "map": Map}
