import shutil
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parent.parent
DATA = Path(__file__).resolve().parent / "data"
TINY_CONFIG = DATA / "tiny_config.yaml"
TINY_RUN = DATA / "tiny_run"


@pytest.fixture
def tiny_run_copy(tmp_path):
    """A writable copy of the real tiny LIGGGHTS run."""
    dst = tmp_path / "run"
    shutil.copytree(TINY_RUN, dst)
    return dst
