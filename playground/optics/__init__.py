"""The float64 truth, no GL: reflectance (``brdf``), environment-map coordinates and solid angles
(``envmap``), environments (``environment``), map building (``mapbuild``), metals' complex
indices (``metals``) and prefiltered maps (``prefilter``). Imports nothing of the other wings, so it runs anywhere numpy does."""
