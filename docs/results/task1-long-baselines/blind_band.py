"""How far from the box a planner that cannot see it may commit and still place it.

    .venv/bin/python docs/results/task1-long-baselines/blind_band.py > blind_band.txt

The scripted expert on ``loco_manip_long`` with its belief of the box moved by ``dy`` along
the shelf (world y) until its hands have squeezed: it walks to, reaches for and squeezes a
box ``dy`` away from the real one, as a blind planner committed to one place would; from the
lift on it plans on the real box, which then sits between its hands (the squeeze is along y),
where the proprioception of the hands can tell it is. The width of the band
of ``dy`` that still places the box is the stretch of shelf one committed behaviour covers,
so the share of a box range it holds bounds what any blind control can reach.
"""

from __future__ import annotations

import argparse

import numpy as np

from equivdp3 import experts, sim, stamp

BOX_KEYS = ("world_T_box", "world_T_box_upright")


class BeliefShift:
    """``env`` as the expert sees it: the box moved by ``dy`` while ``shifted()`` holds."""

    def __init__(self, env, dy: float) -> None:
        self._env, self.dy, self.shifted = env, dy, lambda: True

    def __getattr__(self, name):
        return getattr(self._env, name)

    def privileged(self) -> dict:
        priv = self._env.privileged()
        if self.shifted():
            for key in BOX_KEYS:
                priv[key] = priv[key].copy()
                priv[key][1, 3] += self.dy
        return priv


def episode(env, dy: float, seed: int) -> bool:
    env.reset(seed=seed, capture_cloud=False)
    seen = BeliefShift(env, dy)
    expert = experts.make(env.task, seen)
    expert.reset()
    # wrist segments enter the log as they start: the lift starts once the squeeze is done
    seen.shifted = lambda: all(name != "lift" for name, *_ in expert.segment_log)
    obs = {}
    while True:
        obs, _, terminated, truncated, info = env.step(expert.select_action(obs), False)
        if terminated or truncated:
            return bool(info["success"])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=10, help="episodes per offset (seeds 0..N-1)")
    ap.add_argument("--max-offset", type=float, default=0.30)
    ap.add_argument("--step", type=float, default=0.05)
    args = ap.parse_args()
    env = sim.make("loco_manip_long", condition="id")
    offsets = np.round(np.arange(-args.max_offset, args.max_offset + 1e-9, args.step), 3) + 0.0
    code = stamp.code()
    print(f"code {code['commit']} (dirty: {code['dirty']}), simulation {stamp.sim_hash()}")
    print(f"loco_manip_long, ID, seeds 0-{args.seeds - 1}; dy: belief of the box minus its place")
    for dy in offsets:
        wins = [episode(env, float(dy), s) for s in range(args.seeds)]
        print(f"dy {dy:+.2f} m: placed {sum(wins)}/{len(wins)}", flush=True)


if __name__ == "__main__":
    main()
