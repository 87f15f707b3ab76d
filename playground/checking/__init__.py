"""One submission: lesson discovery (``lessons``), what a lesson's code sees (``context``), the one
check path (``checker``), image comparison (``compare``, ``diagnosis``), pictures (``report``),
references, and running the student's Python (``sandbox``, ``child``). Imports ``engine`` and
``optics``; nothing of ``grading``."""

# One BLAS thread for every interpreter that checks (``playground`` itself, unless the user's
# environment says otherwise, and the student's child always). OpenBLAS starts a thread per
# core when numpy is imported, and each spins for about 0.1 s of CPU waiting for work that never
# comes (`time python -c "import numpy"`: 0.18–0.23 s of CPU, 0.12 s with one thread); on two
# cores that spin takes the core the student's child, the rasteriser and the pictures' thread
# need. A check's products are small; the heaviest the playground has (the float64 prefiltering
# of `playground bench glossy --quick`) took the same time with one thread, within the noise.
ONE_BLAS_THREAD = {"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1"}
