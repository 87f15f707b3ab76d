"""Lesson glossy, its part of the scene format: the tables and keys its scenes may hold,
as schema types (see the README, "Scene format"). Loaded only where a scene file is
validated, never by a render: msgspec's import is 15–20 ms of a cold check."""
from __future__ import annotations

from typing import Annotated, Literal

from playground.engine import schema

from .passes import MATERIAL, PREFILTER   # the defaults, which a render reads from there


class Material(schema.Table, kw_only=True):
    reflect_exponent: Annotated[float, schema.Meta(ge=0, description="the glossy reflection's Phong exponent")] = MATERIAL["reflect_exponent"]
    transmit_exponent: Annotated[float, schema.Meta(ge=0, description="the glossy transmission's Phong exponent")] = MATERIAL["transmit_exponent"]
    eta: Annotated[float, schema.Meta(gt=1, description="n_far / n_near of the dielectric")] = MATERIAL["eta"]
    transmissive: Annotated[bool, schema.Meta(description="glass: glossy transmission below the reflection")] = MATERIAL["transmissive"]
    thin: Annotated[bool, schema.Meta(description="a thin plate: the transmission looks straight on, along -v")] = MATERIAL["thin"]
    albedo: Annotated[tuple[float, float, float], schema.Meta(description="an opaque object's diffuse albedo under its glossy coat")] = MATERIAL["albedo"]


class Prefilter(schema.Table, kw_only=True):
    kind: Literal["paraboloid", "cube"] = PREFILTER["kind"]
    res: Annotated[int, schema.Meta(ge=4, le=512, description="texels per map image side")] = PREFILTER["res"]
    samples: Annotated[int, schema.Meta(ge=1, le=4096, description="prefilter(): lobe samples per texel")] = PREFILTER["samples"]


class Render(schema.Render, kw_only=True):
    output: Annotated[Literal["shade", "reflection", "below", "fresnel", "per-pixel"], schema.Meta(
        description="the shading, a debug view (the lesson's VIEWS), or per-pixel: prefilter() "
                    "called per pixel at render time instead of the maps (the bench)")] = "shade"


SCENE_TABLES = {"material": Material, "prefilter": Prefilter, "render": Render}
