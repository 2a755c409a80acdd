"""Every committed report rebuilds, byte for byte, from the logs committed beside it."""

from __future__ import annotations

from pathlib import Path

import pytest

from equivdp3.analysis.report import build_report

ROOT = Path(__file__).resolve().parents[2]
COMMITTED = sorted(p.parent for p in (ROOT / "docs" / "results").glob("*/runs"))


def test_there_are_committed_results():
    assert COMMITTED, "docs/results/*/runs (logs of a committed report) is missing"


@pytest.mark.parametrize("folder", COMMITTED, ids=lambda p: p.name)
def test_committed_report_rebuilds_from_its_logs(folder, tmp_path, monkeypatch):
    monkeypatch.chdir(ROOT)  # the report names its runs folder relative to the working dir
    rebuilt = build_report(folder.relative_to(ROOT) / "runs", tmp_path / "report")
    committed = folder / "report"
    assert rebuilt.read_text() == (committed / "report.md").read_text()
    assert (tmp_path / "report" / "summary.json").read_text() == (
        committed / "summary.json"
    ).read_text()
