"""Names inside a run directory that several layers share (train writes them, eval, sweep
and analysis find them): see docs/architecture.md, "Run directories"."""

from __future__ import annotations

from pathlib import Path

SNAPSHOTS = "snapshots"  # <run>/snapshots/step_<k>/: EMA policies saved during training
PROBES = "probes"  # <policy base>/probes/<probe>/eval/<condition>/: probed evaluations
SENSITIVITY = "sensitivity.json"  # <run>/sensitivity.json: the offline cloud-vs-state measure
INVARIANCE = "invariance.json"  # <runs>/invariance.json: `check-invariance --out`, for the report


def snapshot_dir(run: str | Path, step: int) -> Path:
    """Where training saves the EMA policy of gradient step ``step`` (``snapshot_steps``)."""
    return Path(run) / SNAPSHOTS / f"step_{step:07d}"


def is_snapshot(policy_dir: str | Path) -> bool:
    return Path(policy_dir).parent.name == SNAPSHOTS


def eval_dir(base: str | Path, condition: str, probe: str = "none") -> Path:
    """Where an evaluation of the policy at ``base`` (a run, or one of its snapshots) under
    ``condition`` writes its log; probed ones apart, so they never pool with plain ones."""
    base = Path(base) if probe == "none" else Path(base) / PROBES / probe
    return base / "eval" / condition
