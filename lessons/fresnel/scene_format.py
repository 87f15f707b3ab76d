"""Lesson fresnel, its part of the scene format: the tables and keys its scenes may hold,
as schema types (see the README, "Scene format"). Loaded only where a scene file is
validated, never by a render: msgspec's import is 15–20 ms of a cold check."""
from __future__ import annotations

from typing import Annotated, Literal

from playground.engine import schema


Positive3 = Annotated[tuple[schema.PositiveFloat, schema.PositiveFloat, schema.PositiveFloat],
                      schema.Meta(description="per RGB channel")]


class Material(schema.Table, kw_only=True):
    kind: Literal["dielectric", "conductor"] = "dielectric"
    eta: Annotated[float, schema.Meta(gt=0, description="dielectric: index of refraction")] = 1.5
    n: Annotated[Positive3, schema.Meta(description="conductor: real part of the index")] = \
        (1.0, 1.0, 1.0)
    k: Annotated[tuple[schema.NonNegative, schema.NonNegative, schema.NonNegative],
                 schema.Meta(description="conductor: extinction coefficient")] = (0.0, 0.0, 0.0)
    diffuse: schema.Colour = (0.0, 0.0, 0.0)
    variant: Annotated[Literal["add", "blend"], schema.Meta(
        description="add: L = F·Lm + Ld; blend: L = F·Lm + (1 - F)·Ld")] = "add"


class Render(schema.Render, kw_only=True):
    path: Literal["pixel", "fixed"] = "pixel"
    environment: Annotated[Literal["sky", "white"], schema.Meta(
        description="sky: the lesson's environment; white: radiance 1 everywhere (the white "
                    "furnace: with diffuse 0 the image is F itself)")] = "sky"


SCENE_TABLES = {"material": Material, "render": Render}
