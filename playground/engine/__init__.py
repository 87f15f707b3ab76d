"""The GL wing: the headless context (``gpu``), passes as values (``passes``), meshes
(``geometry``), cameras, scene files (``scene``), the shared render passes (``render``) and image
I/O (``images``). Imports ``optics`` at most; nothing of ``checking`` or ``grading``."""
