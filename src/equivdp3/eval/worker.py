"""One process's evaluation machinery: its own environment and policy, built once, then
one call per episode.

Episode ``i`` resets the planner's noise generator to the episode's planner seed and the
environment to its scene seed (``eval.seeds``), so the record does not depend on which
worker ran it or on what ran before. Video episodes stream rendered frames (every
``VIDEO_STRIDE``-th control step) straight into an mp4 written beside the log, atomically.
"""

from __future__ import annotations

import contextlib
from dataclasses import dataclass
from pathlib import Path

from equivdp3.eval.policies import make_policy, seed_policy
from equivdp3.eval.seeds import episode_seeds
from equivdp3.eval.video import VIDEO_STRIDE, VideoWriter
from equivdp3.records import EpisodeRecord


def video_path(video_dir: Path, episode: int) -> Path:
    return Path(video_dir) / f"episode_{episode:04d}.mp4"


@dataclass(frozen=True)
class WorkerSpec:
    """Everything a worker needs to build its env and policy (picklable, for spawn)."""

    kind: str  # "expert" | "planner"
    task: str
    condition: str
    policy_dir: str | None
    policy_id: str
    seed: int
    runner: str = "sync"
    device: str = "cpu"
    precision: str = "auto"
    max_steps: int | None = None
    video: int = 0
    video_dir: str = "videos"
    threads: int | None = None  # torch intra-op threads in a parallel worker
    probe: str = "none"  # eval.probes: the cloud the planner is fed


class EpisodeWorker:
    def __init__(self, spec: WorkerSpec) -> None:
        if spec.video > 0:  # MUJOCO_GL must name a working headless backend before mujoco loads
            from equivdp3.sim.render import choose_gl_backend

            choose_gl_backend()
        from equivdp3 import sim

        self.spec = spec
        if spec.threads is not None:
            import torch

            torch.set_num_threads(spec.threads)
        self.env = sim.make(spec.task, spec.condition)
        self.policy = make_policy(
            spec.kind,
            spec.task,
            self.env,
            spec.policy_dir,
            device=spec.device,
            precision=spec.precision,
            probe=spec.probe,
        )

    def run(self, episode: int) -> EpisodeRecord:
        from equivdp3.sim.runners import run_episode

        spec = self.spec
        seeds = episode_seeds(spec.seed, episode)
        seed_policy(self.policy, seeds.planner)
        with contextlib.ExitStack() as stack:
            on_frame = None
            if episode < spec.video:
                video = stack.enter_context(VideoWriter(video_path(Path(spec.video_dir), episode)))

                def on_frame(step: int, env, obs) -> None:
                    if step % VIDEO_STRIDE == 0:
                        video.append(env.render())

            result = run_episode(
                self.env,
                self.policy,
                seed=seeds.scene,
                runner=spec.runner,
                max_steps=spec.max_steps,
                on_frame=on_frame,
            )
        return EpisodeRecord(
            episode=episode,
            seed=seeds.scene,
            task=spec.task,
            condition=spec.condition,
            policy_id=spec.policy_id,
            success=bool(result.success),
            failure_reason=result.failure_reason,
            length=int(result.length),
            subgoals={k: (None if v is None else int(v)) for k, v in result.subgoals.items()},
            chunk_latency_ms=[float(x) for x in result.chunk_latency_ms],
            stalls=int(result.stalls),
            clipped=int(result.clipped),
            num_envs=1,
            runner=result.runner,
            end_stage=result.end_stage,
            precision=getattr(self.policy, "precision", None),
            device=None if spec.kind == "expert" else spec.device,
            probe=None if spec.probe == "none" else spec.probe,
        )

    def close(self) -> None:
        close = getattr(self.env, "close", None)
        if close is not None:
            close()
