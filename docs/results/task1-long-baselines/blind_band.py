"""How far from the box a planner that cannot see it may commit and still place it.

    .venv/bin/python docs/results/task1-long-baselines/blind_band.py > blind_band.txt
    .venv/bin/python docs/results/task1-long-baselines/blind_band.py --axis x \
        --offsets -0.25 -0.2 -0.15 -0.1 -0.075 -0.05 -0.025 0 0.025 0.05 0.075 0.1 0.15 \
        > docs/results/task1-deep/band_x.txt

The scripted expert on ``loco_manip_long`` with its belief of the box moved by ``dy`` along
the shelf (world y) until its hands have squeezed: it walks to, reaches for and squeezes a
box ``dy`` away from the real one, as a blind planner committed to one place would; from the
lift on it plans on the real box, which then sits between its hands (the squeeze is along y),
where the proprioception of the hands can tell it is. The width of the band
of ``dy`` that still places the box is the stretch of shelf one committed behaviour covers,
so the share of a box range it holds bounds what any blind control can reach. ``--axis x``
moves the belief towards the shelf instead (world x; for ``loco_manip_deep``, whose shelf's
distance is drawn too).
"""

from __future__ import annotations

import argparse

import numpy as np

from equivdp3 import experts, sim, stamp

BOX_KEYS = ("world_T_box", "world_T_box_upright")


class BeliefShift:
    """``env`` as the expert sees it: the box moved by ``dy`` while ``shifted()`` holds."""

    def __init__(self, env, dy: float, axis: int = 1) -> None:
        self._env, self.dy, self.axis, self.shifted = env, dy, axis, lambda: True

    def __getattr__(self, name):
        return getattr(self._env, name)

    def privileged(self) -> dict:
        priv = self._env.privileged()
        if self.shifted():
            for key in BOX_KEYS:
                priv[key] = priv[key].copy()
                priv[key][self.axis, 3] += self.dy
        return priv


def episode(env, dy: float, seed: int, axis: int = 1) -> bool:
    env.reset(seed=seed, capture_cloud=False)
    seen = BeliefShift(env, dy, axis)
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
    ap.add_argument("--axis", choices=("x", "y"), default="y")
    ap.add_argument("--offsets", type=float, nargs="*", help="instead of the range above")
    args = ap.parse_args()
    env = sim.make("loco_manip_long", condition="id")
    offsets = np.round(np.arange(-args.max_offset, args.max_offset + 1e-9, args.step), 3) + 0.0
    if args.offsets:
        offsets = np.array(args.offsets) + 0.0
    axis, name = ("xy".index(args.axis), "d" + args.axis)
    digits = 2 if np.allclose(offsets, np.round(offsets, 2)) else 3
    code = stamp.code()
    print(f"code {code['commit']} (dirty: {code['dirty']}), simulation {stamp.sim_hash()}")
    print(
        f"loco_manip_long, ID, seeds 0-{args.seeds - 1}; {name}: belief of the box minus its place"
    )
    for dy in offsets:
        wins = [episode(env, float(dy), s, axis) for s in range(args.seeds)]
        print(f"{name} {dy:+.{digits}f} m: placed {sum(wins)}/{len(wins)}", flush=True)


if __name__ == "__main__":
    main()
