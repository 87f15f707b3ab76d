import os
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parent.parent
SHARED = REPO.parent / "shared" / "data"


@pytest.fixture(scope="session")
def ctx():
    from playground.engine import gpu
    return gpu.context()


@pytest.fixture
def shared_data():
    if not SHARED.is_dir():
        pytest.skip("../shared/data is not present")
    return SHARED


os.environ.setdefault("PYOPENGL_PLATFORM", "egl")   # pyrender's headless backend
