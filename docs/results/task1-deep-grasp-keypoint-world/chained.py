"""What the keypoint frame's walk gives with a planner that lowers: the keypoint-frame
planner drives each episode until the first chunk whose executed steps it flags as the
carry (world goal), then a world-frame planner takes over for the rest of the episode. Both
are re-seeded from the episode's planner seed, as the evaluation does; 50 seeded ID
episodes of loco_manip_deep, evaluation seed 0, on 2 processes.

    .venv/bin/python docs/results/task1-deep-grasp-keypoint-world/chained.py KEYPOINT_RUN WORLD_RUN [EPISODES]

The runs are trained run directories (weights are not committed).
"""

import sys
from collections import Counter
from concurrent.futures import ProcessPoolExecutor

import torch

import equivdp3.policy.planner as planner_module
from equivdp3 import sim
from equivdp3.eval.policies import seed_policy
from equivdp3.eval.seeds import episode_seeds
from equivdp3.policy import DP3Planner
from equivdp3.sim.runners import run_episode


class Chained:
    """The Policy protocol over two planners: ``first`` until it flags the carry, then
    ``then``."""

    def __init__(self, first: DP3Planner, then: DP3Planner):
        self.first, self.then = first, then
        self.n_obs_steps, self.n_action_steps = first.n_obs_steps, first.n_action_steps
        self.switched_at = None
        self._steps = 0

    def reset(self, seed: int | None = None) -> None:
        seed_policy(self.first, seed)
        seed_policy(self.then, seed)
        self.switched_at, self._steps = None, 0

    def predict_action_chunk(self, history):
        if self.switched_at is None:
            flags = []
            original = planner_module.from_planned

            def spy(planned, state, anchor=None):
                flags.append(planned[0, :, -1].clone())
                return original(planned, state, anchor)

            planner_module.from_planned = spy
            try:
                chunk = self.first.predict_action_chunk(history)
            finally:
                planner_module.from_planned = original
            c = self.first.config
            executed = flags[0][c.action_start : c.action_start + c.n_action_steps]
            if float(executed.mean()) > 0.5:
                self.switched_at = self._steps
        if self.switched_at is not None:
            chunk = self.then.predict_action_chunk(history)
        self._steps += len(chunk)
        return chunk


def run(args):
    first_run, then_run, episode = args
    torch.set_num_threads(1)
    policy = Chained(
        DP3Planner.from_pretrained(f"{first_run}/policy", precision="auto"),
        DP3Planner.from_pretrained(f"{then_run}/policy", precision="auto"),
    )
    env = sim.make("loco_manip_deep", condition="id")
    seeds = episode_seeds(0, episode)
    policy.reset(seed=seeds.planner)
    result = run_episode(env, policy, seed=seeds.scene, runner="sync")
    return (
        episode,
        bool(result.success),
        result.end_stage,
        dict(result.subgoals),
        policy.switched_at,
    )


def main() -> None:
    first_run, then_run = sys.argv[1], sys.argv[2]
    n = int(sys.argv[3]) if len(sys.argv) > 3 else 50
    with ProcessPoolExecutor(2) as pool:
        rows = list(pool.map(run, [(first_run, then_run, e) for e in range(n)]))
    print("# chained.py: the keypoint-frame planner, then the world-frame one from the carry")
    for episode, success, stage, subgoals, switched in rows:
        print(episode, "placed" if success else stage, subgoals, "switched at", switched)
    lifted = sum(r[3].get("sg2") is not None for r in rows)
    placed = sum(r[1] for r in rows)
    stages = Counter(str(r[2]) for r in rows if not r[1])
    print(f"lifted {lifted} of {n}, placed {placed}; failures: {dict(stages)}")


if __name__ == "__main__":
    main()
