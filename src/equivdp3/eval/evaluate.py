"""The seeded, resumable evaluation loop behind ``equivdp3 eval``.

1. resolve ``--policy`` (expert, run directory or policy directory) and the output folder;
2. take an exclusive lock on it, load ``episodes.jsonl`` and refuse foreign records;
3. run the missing episodes ``i`` in ``0 .. episodes-1`` (each with the seeds
   ``episode_seeds(seed, i)``), in this process or in ``workers`` processes, appending each
   record whole in episode order;
4. write ``eval_info.json`` (records + aggregate) atomically.

Killing it at any moment loses at most the episodes in flight; the next run with the same
options resumes from the log and produces the same records.
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path
from typing import Any

from equivdp3.eval.config import EvalConfig
from equivdp3.eval.exceptions import PolicyNotFound
from equivdp3.eval.info import LOG_NAME, read_eval_info, write_eval_info
from equivdp3.eval.log import EpisodeLog, LogIdentity, output_lock
from equivdp3.eval.parallel import run_episodes
from equivdp3.eval.target import Target, resolve
from equivdp3.eval.worker import WorkerSpec, video_path
from equivdp3.stamp import stamp


def _header(cfg: EvalConfig, target: Target, ident: LogIdentity) -> dict[str, Any]:
    return {
        "policy": str(target.policy_dir) if target.policy_dir else "expert",
        "policy_id": ident.policy_id,
        "policy_fingerprint": target.fingerprint(),
        "task": target.task,
        "condition": cfg.condition,
        "seed": cfg.seed,
        "episodes": cfg.episodes,
        "runner": cfg.runner,
        "workers": cfg.workers,
        "max_steps": cfg.max_steps,
        "precision": ident.precision,
        "device": ident.device,
        "probe": ident.probe,
        "stamp": stamp(
            target.task, precision=ident.precision, device=ident.device, threads=_threads()
        ),
        "seed_schedule": "numpy SeedSequence(seed, spawn_key=(episode,)): words (scene, planner)",
    }


def _threads() -> int | None:
    """torch's intra-op threads, where torch is loaded (planners; experts never load it)."""
    torch = sys.modules.get("torch")
    return None if torch is None else torch.get_num_threads()


def planned_precision(cfg: EvalConfig, target: Target) -> str | None:
    """The inference path a planner's workers will take (``auto`` resolved here, once, on a
    U-Net of the saved architecture on this machine), so a resume can refuse to mix paths
    and every worker plans on the same one."""
    if target.kind == "expert":
        return None
    from equivdp3.policy import DP3Planner, PlannerConfig
    from equivdp3.policy.config import AUTO_MIN_PARAMS

    if cfg.precision != "auto":
        return cfg.precision
    meta = json.loads((Path(target.policy_dir) / "config.json").read_text())
    if int(meta.get("unet_parameters", 0)) < AUTO_MIN_PARAMS:
        return "fp32"  # what auto means for a small U-Net, without building one
    planner = DP3Planner(PlannerConfig.from_dict(meta["planner"]), device=cfg.device)
    return planner.set_inference("auto")


def evaluate(cfg: EvalConfig) -> dict[str, Any]:
    """Run (or resume) one evaluation; returns the eval_info dict it wrote."""
    target = resolve(cfg)
    out = Path(target.out)
    out.mkdir(parents=True, exist_ok=True)
    with output_lock(out):
        pid = target.policy_id()
        ident = LogIdentity(
            target.task,
            cfg.condition,
            pid,
            cfg.seed,
            cfg.runner,
            cfg.max_steps,
            precision=planned_precision(cfg, target),
            device=None if target.kind == "expert" else cfg.device,
            allow_mixed_precision=cfg.allow_mixed_precision,
            probe=None if cfg.probe == "none" else cfg.probe,
        )
        log = EpisodeLog(out / LOG_NAME, ident)
        done = log.load()
        todo = [i for i in range(cfg.episodes) if i not in done]
        spec = WorkerSpec(
            kind=target.kind,
            task=target.task,
            condition=cfg.condition,
            policy_dir=str(target.policy_dir) if target.policy_dir else None,
            policy_id=pid,
            seed=cfg.seed,
            runner=cfg.runner,
            device=cfg.device,
            precision=ident.precision or cfg.precision,
            max_steps=cfg.max_steps,
            video=cfg.video,
            video_dir=str(out / "videos"),
            threads=None,
            probe=cfg.probe,
        )
        started = time.perf_counter()
        bar = _progress(cfg, total=cfg.episodes, initial=cfg.episodes - len(todo))
        try:
            for record in run_episodes(spec, todo, cfg.workers):
                log.append(record)
                done[record.episode] = record
                if bar is not None:
                    wins = sum(r.success for r in done.values())
                    bar.set_postfix_str(f"success {100.0 * wins / len(done):.1f}%")
                    bar.update(1)
        finally:
            if bar is not None:
                bar.close()
        records = [done[i] for i in range(cfg.episodes)]
        videos = [
            str(p)
            for i in range(min(cfg.video, cfg.episodes))
            if (p := video_path(out / "videos", i)).exists()
        ]
        header = _header(cfg, target, ident)
        header["eval_s_this_run"] = time.perf_counter() - started
        return write_eval_info(out, records, header, videos)


def _progress(cfg: EvalConfig, total: int, initial: int):
    if not cfg.progress:
        return None
    from tqdm import tqdm

    return tqdm(total=total, initial=initial, desc=f"eval {cfg.condition}", unit="ep")


def is_complete(cfg: EvalConfig) -> bool:
    """True when ``eval_info.json`` in the output folder is this evaluation, finished, for the
    policy as it is now (fingerprint equal, or else its hash equal)."""
    try:
        target = resolve(cfg)
    except PolicyNotFound:
        return False
    info = read_eval_info(target.out)
    if info is None:
        return False
    want = {
        "task": target.task,
        "condition": cfg.condition,
        "seed": cfg.seed,
        "episodes": cfg.episodes,
        "max_steps": cfg.max_steps,
        "runner": cfg.runner,
        "probe": None if cfg.probe == "none" else cfg.probe,
    }
    if any(info.get(k) != v for k, v in want.items()):
        return False
    if info.get("aggregated", {}).get("n_episodes") != cfg.episodes:
        return False
    if target.kind == "planner" and info.get("policy_fingerprint") != target.fingerprint():
        return info.get("policy_id") == target.policy_id()
    return info.get("policy_id") == target.policy_id() if target.kind == "expert" else True
