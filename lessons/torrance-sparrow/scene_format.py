"""Lesson torrance-sparrow, its part of the scene format: the tables and keys its scenes may hold,
as schema types (see the README, "Scene format"). Loaded only where a scene file is
validated, never by a render: msgspec's import is 15–20 ms of a cold check."""
from __future__ import annotations

from typing import Annotated, Literal, Union

from playground.engine import schema


class Material(schema.Table, kw_only=True):
    roughness: Annotated[float, schema.Meta(gt=0, le=1, description="Beckmann m")]
    eta: Annotated[float, schema.Meta(gt=0, description="refractive index for F")] = 1.5
    ambient: schema.Colour = (0.0, 0.0, 0.0)
    diffuse: schema.Colour
    specular: schema.Colour = (1.0, 1.0, 1.0)


class Render(schema.Render, kw_only=True):
    path: Literal["pixel", "multitexture", "two_pass", "two_pass_diffuse"] = "pixel"


class Tables(schema.TableSpec, kw_only=True):
    error: Union[Annotated[float, schema.Meta(
        gt=0, lt=1, description="sizes the tables for the roughness instead of size: the "
        "largest error of D looked up in T1, relative to its peak (the size its closed form "
        "gives, rounded up to a power of two)")], None] = None
    scale: Annotated[bool, schema.Meta(description="8-bit tables scaled to their maximum")] = False
    collapse: Annotated[bool, schema.Meta(description="T1 as one row where cos θ is constant")] = True


SCENE_TABLES = {"material": Material, "render": Render, "table": Tables}
