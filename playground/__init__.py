"""A headless teaching playground for Heidrich & Seidel, "Realistic, Hardware-accelerated Shading
and Lighting" (SIGGRAPH 1999). Conventions: see the README, section "Conventions"."""
__version__ = "0.1.0"
