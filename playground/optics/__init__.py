"""The float64 truth, no GL: reflectance (``brdf``), environment-map coordinates and solid angles
(``envmap``), environments (``environment``) and map building (``mapbuild``). Imports nothing of
the other wings, so it runs anywhere numpy does."""
