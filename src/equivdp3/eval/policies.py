"""The policy an episode runs, built one way for evaluation and rendering alike."""

from __future__ import annotations

import inspect
from pathlib import Path


def make_policy(
    kind: str,
    task: str,
    env,
    policy_dir: str | Path | None = None,
    *,
    device: str = "cpu",
    precision: str = "fp32",
    probe: str = "none",
):
    """``kind`` ``expert``: the task's scripted expert driving ``env``; ``planner``: the saved
    planner in ``policy_dir`` (``eval.target.resolve`` finds it), fed doctored clouds when
    ``probe`` is not ``none`` (``eval.probes``)."""
    if kind == "expert":
        from equivdp3 import experts

        return experts.make(task, env)
    from equivdp3.policy.planner import DP3Planner

    policy = DP3Planner.from_pretrained(policy_dir, device=device, precision=precision)
    if probe == "none":
        return policy
    from equivdp3 import sim
    from equivdp3.eval.probes import DONOR_PROBES, ProbedPolicy

    donor = sim.make(task, env.condition) if probe in DONOR_PROBES else None
    return ProbedPolicy(policy, probe, env, donor)


def seed_policy(policy, seed: int) -> None:
    """``reset(seed=...)`` where the policy takes a seed (the planner re-seeds its DDIM noise;
    the runner's own ``reset()`` then keeps it); scripted experts are deterministic given the
    scene and take none."""
    if "seed" in inspect.signature(policy.reset).parameters:
        policy.reset(seed=seed)
    else:
        policy.reset()
