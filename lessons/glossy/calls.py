"""Lesson glossy, the calls: the lesson has no Python part (its student writes GLSL only, and
every probe runs on the GPU, see checks.py), so there is nothing to call beside the student's
code. The checker never starts a student process for it."""
from __future__ import annotations


def compute(student, scene, call):
    return None
