"""Lesson phong-table, its part of the scene format: the tables and keys its scenes may hold,
as schema types (see the README, "Scene format"). Loaded only where a scene file is
validated, never by a render: msgspec's import is 15–20 ms of a cold check."""
from __future__ import annotations

from typing import Annotated, Literal

from playground.engine import schema


class Material(schema.Table, kw_only=True):
    model: Literal["phong", "blinn"] = "phong"
    exponent: Annotated[float, schema.Meta(gt=0, description="the lobe cos^n")]
    ambient: schema.Colour = (0.0, 0.0, 0.0)
    diffuse: schema.Colour
    specular: schema.Colour


class Render(schema.Render, kw_only=True):
    path: Literal["pixel", "vertex"] = "pixel"


SCENE_TABLES = {"material": Material, "render": Render}
