import os

import pytest

os.environ.setdefault("MUJOCO_GL", "egl")


@pytest.fixture
def one_thread():
    """The test machine's cores are shared: torch's multi-threaded kernels spin badly when
    oversubscribed, one thread is many times faster there."""
    import torch

    before = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(before)
