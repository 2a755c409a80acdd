"""Synthetic run trees in the documented layout (runs/<task>/<encoder>/n<budget>/seed<seed>/)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from equivdp3.analysis.labels import SUBGOALS
from equivdp3.io import atomic_write_json
from equivdp3.layout import PROBES, snapshot_dir
from equivdp3.records import EpisodeRecord


class RunTree:
    """Writes episodes.jsonl files whose success counts (and subgoals, lengths, latencies)
    are exactly what a test asks for."""

    def __init__(self, root: Path):
        self.root = root

    def run_dir(self, task: str, encoder: str, n_demo: int | None, seed: int | None) -> Path:
        if encoder == "expert":
            return self.root / task / "expert"
        return self.root / task / encoder / f"n{n_demo}" / f"seed{seed}"

    def write_config(self, task, encoder, n_demo, seed, encoder_parameters=None) -> Path:
        d = self.run_dir(task, encoder, n_demo, seed)
        cfg = {
            "task": task,
            "encoder": encoder,
            "n_demo": n_demo,
            "seed": seed,
            "preset": "paper",
            "encoder_parameters": encoder_parameters,
            "policy": {},
            "train": {},
        }
        atomic_write_json(d / "config.json", cfg)
        return d

    def add_eval(
        self,
        task: str,
        encoder: str,
        n_demo: int | None,
        seed: int | None,
        condition: str,
        successes: int,
        trials: int,
        *,
        eval_seed: int = 0,
        folder: str | None = None,
        policy_id: str | None = None,
        subgoal_counts: dict[str, int] | None = None,
        latency_ms: list[float] | None = None,
        num_envs: int = 1,
        length_success: int = 900,
        length_failure: int = 1500,
        encoder_parameters: int | None = None,
        config: bool = True,
        snapshot: tuple[int, float] | None = None,
        failure_stage: str | None = None,
        probe: str | None = None,
    ) -> Path:
        """Append ``trials`` records (the first ``successes`` succeed) to
        eval/<folder or condition>/episodes.jsonl, episode seeds offset by 10000 * eval_seed.
        ``snapshot`` = (step, train_s) writes them under the run's snapshots/step_<k>/ instead
        (a learning-curve point), ``probe`` under the run's probes/<probe>/ (a probed
        evaluation); failed records carry ``failure_stage`` as end_stage."""
        d = self.run_dir(task, encoder, n_demo, seed)
        if config and encoder != "expert" and not (d / "config.json").exists():
            self.write_config(task, encoder, n_demo, seed, encoder_parameters)
        base = d
        if snapshot is not None:
            base = snapshot_dir(d, snapshot[0])
            atomic_write_json(base / "config.json", {"step": snapshot[0], "train_s": snapshot[1]})
        if probe is not None:
            base = base / PROBES / probe
        path = base / "eval" / (folder or condition) / "episodes.jsonl"
        path.parent.mkdir(parents=True, exist_ok=True)
        pid = policy_id or f"{task}/{encoder}/n{n_demo}/seed{seed}"
        names = SUBGOALS[task]
        lines = []
        for i in range(trials):
            ok = i < successes
            if subgoal_counts is None:
                sg = {nm: (10 if ok else None) for nm in names}
            else:
                sg = {nm: (10 if i < subgoal_counts[nm] else None) for nm in names}
            rec = EpisodeRecord(
                episode=i,
                seed=10000 * eval_seed + i,
                task=task,
                condition=condition,
                policy_id=pid,
                success=ok,
                failure_reason=None if ok else "timeout",
                length=length_success if ok else length_failure,
                subgoals=sg,
                chunk_latency_ms=list(latency_ms or []),
                num_envs=num_envs,
                end_stage="placed" if ok else failure_stage,
                probe=probe,
            )
            lines.append(json.dumps(rec.to_json()) + "\n")
        with open(path, "a") as f:
            f.writelines(lines)
        atomic_write_json(path.parent / "eval_info.json", {"episodes": trials})
        return path


@pytest.fixture
def tree(tmp_path: Path) -> RunTree:
    return RunTree(tmp_path / "runs")


@pytest.fixture(scope="session")
def run_tree_class() -> type[RunTree]:
    return RunTree
