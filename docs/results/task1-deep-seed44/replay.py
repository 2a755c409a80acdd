"""Where a withheld-walk planner stalls with a lifted box: replays seeded evaluation episodes
(evaluation seed 0, condition id, as the sweep ran them) and prints, every few chunks from
the lift on, what the planner decided: the pass with the position withheld, its flag on the
first executed step (above 0.5: the full-state pass plans the chunk), the executed steps'
flags of the plan that ran, its world goal x, y, the pelvis, box and bin x, y and the
commanded wrist height.

    .venv/bin/python docs/results/task1-deep-seed44/replay.py RUN EPISODE [EPISODE ...] [--every K]

RUN is a trained run directory (weights are not committed); the episodes' outcomes must
match the run's own eval log (the script says so where they do not).
"""

import argparse
import json
from pathlib import Path

import numpy as np
import torch

from equivdp3 import sim
from equivdp3.eval.policies import seed_policy
from equivdp3.eval.seeds import episode_seeds
from equivdp3.policy import DP3Planner
from equivdp3.sim.runners import run_episode
from equivdp3.spec import Command, State


class Recorder:
    """Wraps a planner's ``denoise`` and ``plan_window`` (the RNG is untouched, so the
    episode is the evaluation's) and keeps one row per chunk."""

    def __init__(self, planner: DP3Planner):
        self.planner = planner
        self.rows: list[dict] = []
        self._passes: list[torch.Tensor] = []
        denoise, plan_window = planner.denoise, planner.plan_window

        def recording_denoise(cond, noise, held=None):
            out = denoise(cond, noise, held)
            self._passes.append(out.clone())
            return out

        def recording_plan_window(points, state, generator=None, world=None, latched=None):
            self._passes.clear()
            x, keypoint = plan_window(points, state, generator, world, latched)
            c = planner.config
            steps = slice(c.action_start, c.action_start + c.n_action_steps)
            first = planner.action_normalizer.unnormalize(self._passes[0])[0]
            self.rows.append(
                {
                    "withheld_flag": float(first[c.action_start, -1]),
                    "passes": len(self._passes),
                    "flags": x[0, steps, -1].tolist(),
                    "pelvis": state[0, -1, State.BASE_POS][:2].tolist(),
                }
            )
            return x, keypoint

        planner.denoise = recording_denoise
        planner.plan_window = recording_plan_window


def replay(run: Path, episode: int) -> tuple[dict, list[dict]]:
    torch.set_num_threads(1)
    planner = DP3Planner.from_pretrained(run / "policy", precision="auto")
    recorder = Recorder(planner)
    env = sim.make("loco_manip_deep", condition="id")
    seeds = episode_seeds(0, episode)
    seed_policy(planner, seeds.planner)
    scene: dict[int, tuple[list, list]] = {}

    def on_frame(step, env, obs):
        inner = getattr(env, "unwrapped", env)
        scene[step] = (
            inner.data.xpos[inner._box][:2].tolist(),
            inner.data.xpos[inner._bin][:2].tolist(),
        )

    chunks: list[np.ndarray] = []
    predict = planner.predict_action_chunk

    def keep(history, generator=None):
        chunk = predict(history, generator)
        chunks.append(chunk)
        return chunk

    planner.predict_action_chunk = keep
    result = run_episode(env, planner, seed=seeds.scene, runner="sync", on_frame=on_frame)
    n_act = planner.config.n_action_steps
    for i, (row, chunk) in enumerate(zip(recorder.rows, chunks, strict=True)):
        row["step"] = i * n_act
        row["goal"] = chunk[0, Command.BASE_GOAL][:2].tolist()
        left, right = (
            chunk[:, Command.LEFT_WRIST_POS][:, 2],
            chunk[:, Command.RIGHT_WRIST_POS][:, 2],
        )
        row["wrist_z"] = float((left + right).mean() / 2)
        row["box"], row["bin"] = scene.get(i * n_act, (None, None))
    outcome = {
        "success": result.success,
        "end_stage": result.end_stage,
        "subgoals": result.subgoals,
    }
    return outcome, recorder.rows


def fmt(xy) -> str:
    return "(" + ", ".join(f"{v:+.2f}" for v in xy) + ")" if xy is not None else "-"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("run", type=Path)
    ap.add_argument("episodes", type=int, nargs="+")
    ap.add_argument("--every", type=int, default=4, help="print every K-th chunk")
    ap.add_argument("--start", type=int, help="first step printed (default: 8 before the lift)")
    args = ap.parse_args()
    logged = {}
    log = args.run / "eval" / "id" / "episodes.jsonl"
    if log.exists():
        logged = {r["episode"]: r for r in map(json.loads, log.read_text().splitlines())}
    print(f"# replay.py {args.run}")
    for episode in args.episodes:
        outcome, rows = replay(args.run, episode)
        same = episode in logged and logged[episode]["end_stage"] == outcome["end_stage"]
        note = "as logged" if same else f"logged {logged.get(episode, {}).get('end_stage')}"
        print(
            f"## episode {episode}: {outcome['end_stage']} ({note}), subgoals {outcome['subgoals']}"
        )
        print(
            "step  withheld_flag passes executed_flags  goal_xy        pelvis_xy      box_xy         bin_xy         wrist_z"
        )
        start = args.start if args.start is not None else (outcome["subgoals"].get("sg2") or 8) - 8
        world = [row["step"] for row in rows if row["flags"][0] > 0.5]
        print(f"first chunk flagged world: step {world[0] if world else None}")
        for row in rows:
            if row["step"] < start or (row["step"] // 8) % args.every:
                continue
            flags = np.asarray(row["flags"])
            print(
                f"{row['step']:4d}  {row['withheld_flag']:+.2f}         {row['passes']}      "
                f"{flags.min():.2f}-{flags.max():.2f}     {fmt(row['goal'])}  {fmt(row['pelvis'])}  "
                f"{fmt(row['box'])}  {fmt(row['bin'])}  {row['wrist_z']:.3f}"
            )


if __name__ == "__main__":
    main()
