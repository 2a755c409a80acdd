"""The invariance table: the paper's expected pattern, the formats, and the CLI commands."""

import json

import pytest
import torch
from typer.testing import CliRunner

from equivdp3.cli import app
from equivdp3.encoders.invariance import (
    ALL_ROWS,
    DEFAULT_ROWS,
    encoder_table,
    format_results,
    run_invariance_check,
)
from equivdp3.encoders.synthetic import random_scales, structured_clouds
from equivdp3.spec import ENCODERS


@pytest.fixture(scope="module")
def results():
    rows = tuple(r for r in DEFAULT_ROWS if r[1] in ("equivdp3", "pointnet"))
    out = run_invariance_check(trials=12, num_points=256, seed=0, rows=rows)
    return {r.label: r for r in out}


def test_ours_is_sim3_invariant_to_float32_round_off(results):
    r = results["EquivDP3 (ours)"]
    assert max(r.rotation, r.translation, r.scale) < 1e-5, r


def test_ours_without_layernorm_loses_scale_invariance_only(results):
    r = results["Ours, no LayerNorm"]
    assert r.rotation < 1e-5 and r.translation < 1e-5, r
    assert r.scale > 0.1, r


def test_pointnet_is_not_invariant(results):
    r = results["PointNet"]
    assert min(r.rotation, r.translation, r.scale) > 1e-2, r


def test_other_baselines_run_and_are_not_invariant():
    rows = tuple(r for r in ALL_ROWS if r[1] in ("dgcnn", "pct", "pointnet_aug"))
    out = run_invariance_check(trials=2, num_points=64, seed=1, rows=rows)
    assert [r.label for r in out] == ["PointNet+Aug", "DGCNN", "PCT"]
    for r in out:
        assert min(r.rotation, r.translation) > 1e-3, r


def test_same_seed_same_table():
    rows = DEFAULT_ROWS[:1]
    a = run_invariance_check(trials=2, num_points=32, seed=3, rows=rows)
    b = run_invariance_check(trials=2, num_points=32, seed=3, rows=rows)
    assert a == b


def test_formats(results):
    md = format_results(list(results.values()), "md")
    assert md.splitlines()[0] == "| Encoder | Rotation | Translation | Scale |"
    for label in ("EquivDP3 (ours)", "PointNet", "Ours, no LayerNorm"):
        assert f"| {label} |" in md
    parsed = json.loads(format_results(list(results.values()), "json"))
    assert {p["label"] for p in parsed} == set(results)
    assert all(p["rotation_max"] >= p["rotation"] for p in parsed)
    with pytest.raises(ValueError):
        format_results([], "csv")


def test_structured_clouds_are_scenes_not_blobs():
    g = torch.Generator().manual_seed(0)
    clouds = structured_clouds(4, 512, g)
    assert clouds.shape == (4, 512, 3)
    # a large share of the points lies on the z = 0 plane (up to the millimetre noise)
    on_plane = (clouds[..., 2].abs() < 5e-3).float().mean(dim=1)
    assert (on_plane > 0.1).all()
    s = random_scales(1000, g)
    assert s.min() >= 0.5 and s.max() <= 2.0
    assert abs(float(s.log().mean())) < 0.1  # log-uniform: symmetric around 1


def test_encoder_table_lists_every_encoder():
    table = encoder_table()
    assert table.splitlines()[0].startswith("| Encoder | Parameters |")
    assert (
        "| equivdp3 | 130,368 | 127k | 128 | permutation, rotation, translation, scale |" in table
    )
    assert "| blind | 130,368 | 127k | 128 |" in table
    assert "| proprio | 0 | 0 | 0 |" in table
    assert len(table.splitlines()) == 2 + len(ENCODERS)


def test_cli_commands(tmp_path):
    runner = CliRunner()
    out = runner.invoke(app, ["encoders"])
    assert out.exit_code == 0 and "| pointnet | 75,648 |" in out.output
    out = runner.invoke(
        app, ["check-invariance", "--trials", "2", "--points", "32", "--format", "json"]
    )
    assert out.exit_code == 0, out.output
    labels = [r["label"] for r in json.loads(out.output)]
    assert labels[0] == "EquivDP3 (ours)" and "Ours, no LayerNorm" in labels
    assert "DGCNN" not in labels
    out = runner.invoke(
        app,
        [
            "check-invariance",
            "--trials",
            "1",
            "--points",
            "24",
            "--format",
            "json",
            "--all-encoders",
            "--out",
            str(tmp_path / "inv.json"),
        ],
    )
    assert out.exit_code == 0, out.output
    assert {"DGCNN", "PCT", "EquivDP3, chiral"} <= {r["label"] for r in json.loads(out.output)}
    saved = json.loads((tmp_path / "inv.json").read_text())
    assert saved["command"].startswith("equivdp3 check-invariance --trials 1 --points 24")
    assert "--all-encoders" in saved["command"] and saved["stamp"]["sim"]
