"""Success rate and speed of a scripted expert over seeded episodes.

Real-time factor = simulated time / wall time, with clouds captured at the planner's rate
(one per ``cloud_every`` = 8 control steps) so it prices what a policy rollout costs.
"""

from __future__ import annotations

import dataclasses
from collections import Counter
from dataclasses import dataclass, field


@dataclass
class ExpertRate:
    task: str
    condition: str
    episodes: int
    successes: int
    failure_reasons: dict[str, int]
    steps: int
    wall_s: float
    sim_s: float
    cpu_s: float
    failed_seeds: list[int] = field(default_factory=list)
    subgoal_counts: dict[str, int] = field(default_factory=dict)  # episodes reaching each

    @property
    def rate(self) -> float:
        return self.successes / self.episodes if self.episodes else 0.0

    @property
    def real_time_factor(self) -> float:
        return self.sim_s / self.wall_s if self.wall_s > 0 else float("nan")

    def to_dict(self) -> dict:
        """The tallies and the derived rates, for ``expert-rate --json``."""
        return {
            **dataclasses.asdict(self),
            "rate": self.rate,
            "real_time_factor": self.real_time_factor,
            "real_time_factor_per_cpu_s": self.sim_s / self.cpu_s if self.cpu_s > 0 else None,
        }

    def lines(self) -> list[str]:
        return [
            f"{self.task} / {self.condition}: {self.successes}/{self.episodes} successes "
            f"({100 * self.rate:.1f}%)",
            f"failure reasons: {self.failure_reasons or 'none'}"
            + (f" (seeds {self.failed_seeds})" if self.failed_seeds else ""),
            "subgoals reached: "
            + (
                ", ".join(
                    f"{k} {100 * v / self.episodes:.0f}%" for k, v in self.subgoal_counts.items()
                )
                or "none recorded"
            ),
            f"{self.steps} control steps, {self.sim_s:.1f} s simulated in {self.wall_s:.1f} s "
            f"wall: {self.real_time_factor:.1f}x real time ({self.sim_s / self.cpu_s:.1f}x per CPU "
            f"second; clouds every 8 steps, resets included)",
        ]


def expert_rate(
    task: str, condition: str, seeds, *, cloud_every: int = 8, progress=None, **env_options
) -> ExpertRate:
    """Run ``experts.make(task, env)`` over ``seeds`` and tally successes and failures."""
    from equivdp3 import experts, sim
    from equivdp3.sim.record import rollout

    env = sim.make(task, condition=condition, **env_options)
    reasons: Counter[str] = Counter()
    subgoals: Counter[str] = Counter()
    successes = steps = 0
    wall = cpu = 0.0
    seeds = [int(s) for s in seeds]
    failed = []
    for seed in seeds:
        result = rollout(
            env, experts.make(task, env), seed, cloud_every=cloud_every, record_extras=False
        )
        steps += result.length
        subgoals.update({k: 0 for k in result.subgoals})
        subgoals.update([k for k, v in result.subgoals.items() if v is not None])
        wall += result.wall_s
        cpu += result.cpu_s
        if result.success:
            successes += 1
        else:
            reasons[result.failure_reason or "unknown"] += 1
            failed.append(seed)
        if progress is not None:
            progress(result)
    return ExpertRate(
        task,
        condition,
        len(seeds),
        successes,
        dict(reasons),
        steps,
        wall,
        steps * env.control_dt,
        cpu,
        failed,
        dict(subgoals),
    )
