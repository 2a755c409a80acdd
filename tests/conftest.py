import os
from collections import defaultdict

import pytest

os.environ.setdefault("MUJOCO_GL", "egl")


@pytest.fixture(autouse=True)
def _own_cache_dir(tmp_path_factory, monkeypatch):
    """Per-machine measurements (auto's inference path) go to a fresh folder, never ~/.cache."""
    monkeypatch.setenv("EQUIVDP3_CACHE_DIR", str(tmp_path_factory.mktemp("cache")))


FAULT_ENDS = ("resumed", "named error")


def pytest_collection_modifyitems(items):
    """Carry each fault-suite case's ``@pytest.mark.fault(stage, kind, *ends)`` into its
    report, where ``pytest_terminal_summary`` counts it."""
    for item in items:
        mark = item.get_closest_marker("fault")
        if mark is None:
            continue
        stage, kind, *ends = mark.args
        if not ends or set(ends) - set(FAULT_ENDS):
            raise pytest.UsageError(f"{item.nodeid}: fault ends {ends} not in {FAULT_ENDS}")
        item.user_properties.append(("fault", (stage, kind, tuple(ends))))


def pytest_terminal_summary(terminalreporter):
    """The fault table: per stage, the cases tried, how many passed, and how each passing
    case ends (resumed with nothing lost, or a named error naming the file and the remedy;
    a case can do both, e.g. a full disk)."""
    rows = defaultdict(
        lambda: {"tried": 0, "passed": 0, "kinds": set(), **dict.fromkeys(FAULT_ENDS, 0)}
    )
    for outcome in ("passed", "failed", "error"):
        for report in terminalreporter.stats.get(outcome, []):
            fault = dict(getattr(report, "user_properties", ())).get("fault")
            if fault is None or (report.when != "call" and outcome == "passed"):
                continue
            stage, kind, ends = fault
            row = rows[stage]
            row["tried"] += 1
            row["kinds"].add(kind)
            if outcome == "passed":
                row["passed"] += 1
                for end in ends:
                    row[end] += 1
    if not rows:
        return
    write = terminalreporter.write_line
    terminalreporter.section("fault suite")
    write(f"{'stage':<12} {'tried':>5} {'passed':>6} {'resumed':>7} {'named error':>11}  kinds")
    for stage in sorted(rows):
        r = rows[stage]
        write(
            f"{stage:<12} {r['tried']:>5} {r['passed']:>6} {r['resumed']:>7} "
            f"{r['named error']:>11}  {', '.join(sorted(r['kinds']))}"
        )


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
