"""Lesson refraction, its part of the scene format: the tables and keys its scenes may hold,
as schema types (see the README, "Scene format"). Loaded only where a scene file is
validated, never by a render: msgspec's import is 15–20 ms of a cold check."""
from __future__ import annotations

from typing import Annotated, Literal

from playground.engine import schema


class Material(schema.Table, kw_only=True):
    eta: Annotated[float, schema.Meta(gt=0, description="n_far / n_near")] = 1.5


class Render(schema.Render, kw_only=True):
    path: Literal["pixel", "exact"] = "pixel"
    output: Annotated[Literal["shade", "refract", "fresnel"], schema.Meta(
        description="pixel path: the shading, or a debug view (the lesson's VIEWS)")] = "shade"


class Trace(schema.Table, kw_only=True):
    depth: Annotated[int, schema.Meta(ge=1, le=64, description="how often a path meets the surface from inside")] = 8
    thickness: Annotated[float, schema.Meta(gt=0, description="a slab's (quad's) thickness")] = 0.3


SCENE_TABLES = {"material": Material, "render": Render, "trace": Trace}
