"""``equivdp3 expert-rate``: the tallies it prints are the ones its JSON record keeps."""

from __future__ import annotations

import json

import pytest
from typer.testing import CliRunner

pytest.importorskip("mujoco")


def test_expert_rate_writes_its_tallies_with_the_stamp(tmp_path):
    from equivdp3.cli import app

    out = tmp_path / "rate.json"
    args = ["expert-rate", "--task", "pick_place", "--episodes", "1", "--seed", "3"]
    result = CliRunner().invoke(app, [*args, "--json", str(out)])
    assert result.exit_code == 0, result.output
    assert "pick_place / id: 1/1 successes" in result.output
    record = json.loads(out.read_text())
    assert record["command"] == (
        f"equivdp3 expert-rate --task pick_place --condition id --episodes 1 --seed 3 "
        f"--ik pink --json {out}"
    )
    tally = record["results"]
    assert (tally["episodes"], tally["successes"], tally["rate"]) == (1, 1, 1.0)
    assert tally["failed_seeds"] == [] and tally["steps"] > 0
    assert tally["real_time_factor"] == pytest.approx(tally["sim_s"] / tally["wall_s"])
    assert record["stamp"]["sim"].startswith("sha256:")
