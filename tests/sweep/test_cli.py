"""``equivdp3 sweep``: dry-run prints the plan and the SLURM array, --status the counts."""

from __future__ import annotations

from typer.testing import CliRunner

from equivdp3.cli import app


def test_sweep_dry_run_and_status(tmp_path):
    runner = CliRunner()
    out = str(tmp_path / "sw")
    args = ["sweep", "--grid", "cpu", "--out", out, "--data-root", str(tmp_path)]
    res = runner.invoke(app, [*args, "--dry-run", "--launcher", "slurm", "--partition", "p1"])
    assert res.exit_code == 0, res.output
    assert "chain loco_manip/blind/n5/seed42" in res.output
    assert "[pending] eval/loco_manip/blind/n5/seed42/camera" in res.output
    assert "#SBATCH --array=0-15%16" in res.output and "#SBATCH --partition=p1" in res.output
    assert "pick_place.zarr (generate recipe given)" in res.output
    assert "[pending] generate/loco_manip" in res.output
    assert not (tmp_path / "sw").exists()  # a dry run writes nothing
    res = runner.invoke(app, [*args, "--status"])
    assert res.exit_code == 0, res.output
    assert res.output.splitlines()[-1].split() == ["all", "0", "0", "0", "0", "56", "56"]
    res = runner.invoke(app, [*args, "--launcher", "nope", "--dry-run"])
    assert res.exit_code != 0 and "unknown launcher" in str(res.exception)
