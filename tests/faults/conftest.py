import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parents[1] / "train"))  # the synthetic dataset helper


@pytest.fixture(autouse=True)
def _one_thread(one_thread):
    """Every fault test trains on one torch thread (see tests/conftest.py)."""
