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


@pytest.fixture(scope="session")
def tiny_planner():
    """``make(seed=0, path=None, encoder="pointnet")``: an untrained tiny planner (seeded weights,
    normalisers fitted on noise), saved to ``path`` when given (then the path is returned).
    For tests that need a real planner to run, not a good one."""
    import torch

    from equivdp3.policy.config import preset
    from equivdp3.policy.planner import DP3Planner

    def make(seed: int = 0, path=None, encoder: str = "pointnet"):
        torch.manual_seed(seed)
        planner = DP3Planner(preset("cpu", encoder=encoder, down_dims=(32, 64), step_embed_dim=32))
        g = torch.Generator().manual_seed(seed)
        planner.fit_normalizers(torch.randn(64, 23, generator=g), torch.randn(64, 28, generator=g))
        if path is None:
            return planner
        planner.save_pretrained(path)
        return path

    return make
