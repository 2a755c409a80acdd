import sys
from pathlib import Path

import pytest
import torch

sys.path.insert(0, str(Path(__file__).parent))  # the synthetic dataset helper


@pytest.fixture(autouse=True)
def one_thread():
    """The test machine's cores are shared: torch's multi-threaded kernels spin badly when
    oversubscribed, one thread is many times faster there."""
    before = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(before)
