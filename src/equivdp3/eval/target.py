"""Resolve ``--policy``: the scripted expert, a run directory, or a policy directory.

A run directory (from ``equivdp3 train``) holds ``policy/`` (config.json + model.safetensors)
and a ``config.json`` naming its task; its evaluations default to ``<run>/eval/<condition>/``.
A bare policy directory needs ``--task`` and ``--out`` unless it is a run's ``policy/``
or one of its training snapshots (``<run>/snapshots/step_<k>/``, evaluated into
``<run>/snapshots/step_<k>/eval/<condition>/``: learning-curve points, which the report keeps
apart from the run's final policy). A probed evaluation (``--probe``) writes into
``.../probes/<probe>/eval/<condition>/`` instead (``layout.eval_dir``).
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

from equivdp3.eval.config import EvalConfig
from equivdp3.eval.exceptions import EvalConfigError, PolicyNotFound
from equivdp3.eval.identity import expert_policy_id, policy_fingerprint, policy_id
from equivdp3.layout import eval_dir, is_snapshot


@dataclass(frozen=True)
class Target:
    kind: str  # "expert" | "planner"
    task: str
    out: Path
    policy_dir: Path | None = None
    run_dir: Path | None = None

    def policy_id(self) -> str:
        if self.kind == "expert":
            return expert_policy_id(self.task)
        return policy_id(self.policy_dir)

    def fingerprint(self) -> dict | None:
        return None if self.policy_dir is None else policy_fingerprint(self.policy_dir)


def resolve(cfg: EvalConfig) -> Target:
    if cfg.policy == "expert":
        out = (
            Path(cfg.out)
            if cfg.out
            else Path("runs") / cfg.task / "expert" / "eval" / cfg.condition
        )
        return Target(kind="expert", task=cfg.task, out=out)
    given = Path(cfg.policy)
    if (given / "policy" / "model.safetensors").is_file():
        policy_dir = given / "policy"
        run_dir = given if (given / "config.json").is_file() else None
    elif (given / "model.safetensors").is_file():
        policy_dir = given
        parent = given.parent
        run_dir = parent if given.name == "policy" and (parent / "config.json").is_file() else None
        if is_snapshot(given) and (parent.parent / "config.json").is_file():
            run_dir = parent.parent  # a training snapshot: evaluated into its own eval/
    else:
        raise PolicyNotFound(
            f"--policy {cfg.policy!r}: expected `expert`, a run directory holding "
            "policy/model.safetensors, or a policy directory holding model.safetensors; "
            "found neither (has training finished?)"
        )
    if not (policy_dir / "config.json").is_file():
        raise PolicyNotFound(f"{policy_dir} has model.safetensors but no config.json")
    task = cfg.task
    if run_dir is not None:
        run_task = json.loads((run_dir / "config.json").read_text()).get("task")
        if task is not None and run_task is not None and task != run_task:
            raise EvalConfigError(
                f"--task {task!r} contradicts the run's config.json (task {run_task!r}); "
                "drop --task or pick the matching run"
            )
        task = task or run_task
    if task is None:
        raise EvalConfigError(f"{policy_dir}: cannot tell the task; pass --task")
    if cfg.out:
        out = Path(cfg.out)
    elif run_dir is not None:
        out = eval_dir(policy_dir if is_snapshot(policy_dir) else run_dir, cfg.condition, cfg.probe)
    else:
        raise EvalConfigError(f"{policy_dir} is not inside a run directory; pass --out")
    return Target(kind="planner", task=task, out=out, policy_dir=policy_dir, run_dir=run_dir)
