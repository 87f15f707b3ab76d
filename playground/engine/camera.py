"""Cameras and lights. Right-handed, y up, the camera looks down its own −z axis.

All direction vectors point away from the surface: a light's ``direction`` points towards the light,
and the view vector v points towards the viewer.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


def normalize(v, axis=-1, eps=1e-30):
    v = np.asarray(v, dtype=np.float64)
    return v / np.maximum(np.linalg.norm(v, axis=axis, keepdims=True), eps)


def look_at(eye, target, up=(0.0, 1.0, 0.0)) -> np.ndarray:
    """World-to-camera matrix (4×4, row-major numpy, acts on column vectors)."""
    eye = np.asarray(eye, dtype=np.float64)
    f = normalize(np.asarray(target, dtype=np.float64) - eye)
    s = np.cross(f, up)
    if np.linalg.norm(s) < 1e-9:
        raise ValueError(f"camera 'up' {tuple(up)} is parallel to the viewing direction")
    s = normalize(s)
    u = np.cross(s, f)
    m = np.eye(4)
    m[0, :3], m[1, :3], m[2, :3] = s, u, -f
    m[:3, 3] = -m[:3, :3] @ eye
    return m


def orthographic(half_width, half_height, near, far) -> np.ndarray:
    m = np.eye(4)
    m[0, 0], m[1, 1] = 1.0 / half_width, 1.0 / half_height
    m[2, 2], m[2, 3] = -2.0 / (far - near), -(far + near) / (far - near)
    return m


def perspective(fov_y_deg, aspect, near, far) -> np.ndarray:
    t = 1.0 / np.tan(np.radians(fov_y_deg) / 2)
    m = np.zeros((4, 4))
    m[0, 0], m[1, 1] = t / aspect, t
    m[2, 2], m[2, 3] = (far + near) / (near - far), 2 * far * near / (near - far)
    m[3, 2] = -1.0
    return m


@dataclass
class Camera:
    view: np.ndarray          # world -> camera
    projection: np.ndarray    # camera -> clip
    eye: np.ndarray
    forward: np.ndarray       # unit vector the camera looks along
    orthographic: bool

    def view_dir(self, points=None) -> np.ndarray:
        """v at world points (unit, towards the viewer); constant for a viewer at infinity."""
        if self.orthographic or points is None:
            return -self.forward if points is None else np.broadcast_to(-self.forward,
                                                                        np.shape(points)).copy()
        return normalize(self.eye - np.asarray(points, dtype=np.float64))

    @property
    def view_projection(self) -> np.ndarray:
        return self.projection @ self.view


def from_spec(spec: dict, width: int, height: int) -> Camera:
    """A camera from a scene's ``[camera]`` table.

    ``pixel_offset = [dx, dy]`` shifts the image by a fraction of a pixel (right, up), as a
    rasteriser with other sample positions would: the checker's robustness tests use it.
    """
    aspect = width / height
    eye = np.asarray(spec.get("eye", [0.0, 0.0, 5.0]), dtype=np.float64)
    target = np.asarray(spec.get("target", [0.0, 0.0, 0.0]), dtype=np.float64)
    up = spec.get("up", [0.0, 1.0, 0.0])
    near, far = float(spec.get("near", 0.1)), float(spec.get("far", 100.0))
    kind = spec.get("projection", "orthographic")
    if kind == "orthographic":
        hh = float(spec.get("half_height", 1.5))
        proj = orthographic(hh * aspect, hh, near, far)
    elif kind == "perspective":
        proj = perspective(float(spec.get("fov_y", 40.0)), aspect, near, far)
    else:
        raise ValueError(f"[camera] projection must be 'orthographic' or 'perspective', got {kind!r}")
    dx, dy = spec.get("pixel_offset", [0.0, 0.0])
    shift = np.eye(4)
    shift[0, 3], shift[1, 3] = 2.0 * dx / width, 2.0 * dy / height
    return Camera(look_at(eye, target, up), shift @ proj, eye, normalize(target - eye),
                  kind == "orthographic")


@dataclass
class DirectionalLight:
    direction: np.ndarray     # unit, towards the light
    color: np.ndarray         # linear RGB radiance scale


def lights_from_spec(specs) -> list[DirectionalLight]:
    out = []
    for s in specs:
        if s.get("kind", "directional") != "directional":
            raise ValueError(f"only directional lights are supported, got {s.get('kind')!r}")
        d = np.asarray(s["direction"], dtype=np.float64)
        if not np.all(np.isfinite(d)) or np.linalg.norm(d) < 1e-12:
            raise ValueError(f"light direction {s['direction']} must be a finite non-zero vector")
        out.append(DirectionalLight(normalize(d), np.asarray(s.get("color", [1.0, 1.0, 1.0]),
                                                             dtype=np.float64)))
    return out
