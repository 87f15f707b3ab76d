"""One submission: lesson discovery (``lessons``), what a lesson's code sees (``context``), the one
check path (``checker``), image comparison (``compare``, ``diagnosis``), pictures (``report``),
references, and running the student's Python (``sandbox``, ``child``). Imports ``engine`` and
``optics``; nothing of ``grading``."""
