"""``equivdp3 render``: headless video of one episode and a picture of the point clouds the
policy saw (the GL backend is chosen by ``sim.render.choose_gl_backend`` before mujoco
loads)."""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from equivdp3.eval.config import EvalConfig
from equivdp3.eval.exceptions import EvalError
from equivdp3.eval.policies import make_policy, seed_policy
from equivdp3.eval.target import resolve
from equivdp3.eval.video import VideoWriter
from equivdp3.io import atomic_write, atomic_write_json
from equivdp3.sim.render import choose_gl_backend
from equivdp3.spec import OBS_POINT_CLOUD


def policy_label(policy: str) -> str:
    """A file-name label for a planner directory: its last three path parts without a
    trailing ``policy`` (``runs/pick_place/equivdp3/n5/seed42/policy`` -> ``equivdp3-n5-seed42``)."""
    parts = list(Path(policy).resolve().parts)
    if parts and parts[-1] == "policy":
        parts.pop()
    return "-".join(parts[-3:]) or "planner"


@dataclass(frozen=True)
class RenderOutputs:
    video: Path
    clouds: Path
    summary: Path
    success: bool
    failure_reason: str | None
    length: int
    frames: int


def plot_clouds(path: Path, clouds: list[tuple[int, np.ndarray]], title: str) -> None:
    """3-D scatter panels (Agg), one per (step, cloud), coloured by height, equal axes."""
    import matplotlib

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    fig = plt.figure(figsize=(5 * len(clouds), 5.2))
    lo = np.min([c.min(axis=0) for _, c in clouds], axis=0)
    hi = np.max([c.max(axis=0) for _, c in clouds], axis=0)
    centre, half = (lo + hi) / 2, max(float((hi - lo).max()) / 2, 1e-3)
    for i, (step, cloud) in enumerate(clouds):
        ax = fig.add_subplot(1, len(clouds), i + 1, projection="3d")
        ax.scatter(cloud[:, 0], cloud[:, 1], cloud[:, 2], c=cloud[:, 2], s=2, cmap="viridis")
        for axis, c in zip("xyz", centre, strict=True):
            getattr(ax, f"set_{axis}lim")(c - half, c + half)
            getattr(ax, f"set_{axis}label")(f"{axis} (m)")
        ax.set_box_aspect((1, 1, 1))
        ax.view_init(elev=25, azim=-160)  # from behind and above the robot
        ax.set_title(f"step {step} ({len(np.unique(cloud, axis=0))} distinct points)")
    fig.suptitle(title)
    fig.tight_layout(rect=(0, 0, 1, 0.92))
    atomic_write(path, lambda p: fig.savefig(p, format="png", dpi=110))
    plt.close(fig)


def record_episode(
    env,
    policy,
    seed: int,
    out_dir: str | os.PathLike,
    stem: str,
    runner: str = "sync",
    max_steps: int | None = None,
    stride: int = 2,
    title: str = "",
) -> RenderOutputs:
    """Run one seeded episode of ``env`` under a policy object, streaming every
    ``stride``-th rendered frame into ``<stem>.mp4`` (atomically), plot the first, middle and
    last clouds the policy observed into ``<stem>_clouds.png`` (in the policy's own input
    frame: the pelvis frame, or the perturbed camera frame under the ``camera`` condition),
    and write ``<stem>.json`` with the episode's outcome."""
    from equivdp3.sim.runners import run_episode

    out_dir = Path(out_dir)
    video_path = out_dir / f"{stem}.mp4"
    clouds: list[tuple[int, np.ndarray]] = []
    with VideoWriter(video_path, stride) as video:

        def on_frame(step: int, env, obs: dict) -> None:
            if obs.get(OBS_POINT_CLOUD) is not None:
                clouds.append((step, np.array(obs[OBS_POINT_CLOUD])))
            if step % stride == 0:
                video.append(env.render())

        result = run_episode(
            env, policy, seed=seed, runner=runner, max_steps=max_steps, on_frame=on_frame
        )
    if not clouds:
        raise EvalError("the episode produced no point cloud to plot: env.reset() returned none")
    picks = sorted({0, len(clouds) // 2, len(clouds) - 1})
    cloud_path = out_dir / f"{stem}_clouds.png"
    verdict = "success" if result.success else f"failure ({result.failure_reason})"
    plot_clouds(
        cloud_path, [clouds[i] for i in picks], f"{title or stem}: {verdict}, {result.length} steps"
    )
    summary_path = out_dir / f"{stem}.json"
    atomic_write_json(
        summary_path,
        {
            "seed": seed,
            "runner": runner,
            "success": result.success,
            "failure_reason": result.failure_reason,
            "subgoals": result.subgoals,
            "length": result.length,
            "chunk_latency_ms": result.chunk_latency_ms,
            "stalls": result.stalls,
            "clipped": result.clipped,
            "warnings": result.warnings,
            "video": video_path.name,
            "video_frames": video.frames,
            "clouds": cloud_path.name,
            "cloud_steps": [clouds[i][0] for i in picks],
        },
    )
    return RenderOutputs(
        video=video_path,
        clouds=cloud_path,
        summary=summary_path,
        success=result.success,
        failure_reason=result.failure_reason,
        length=result.length,
        frames=video.frames,
    )


def render_episode(
    task: str | None,
    policy: str,
    seed: int,
    out_dir: str | os.PathLike,
    condition: str = "id",
    runner: str = "sync",
    max_steps: int | None = None,
    stride: int = 2,
    device: str = "cpu",
) -> RenderOutputs:
    """Pick a headless GL backend, build the env and the policy (``expert``, a run, snapshot
    or policy directory, found as ``equivdp3 eval`` finds it), then :func:`record_episode`."""
    choose_gl_backend()
    from equivdp3 import sim

    target = resolve(EvalConfig(policy=policy, task=task, condition=condition, out=str(out_dir)))
    env = sim.make(target.task, condition)
    try:
        agent = make_policy(target.kind, target.task, env, target.policy_dir, device=device)
        seed_policy(agent, seed)
        name = "expert" if target.kind == "expert" else policy_label(policy)
        return record_episode(
            env,
            agent,
            seed,
            out_dir,
            stem=f"{target.task}_{condition}_{name}_seed{seed}",
            runner=runner,
            max_steps=max_steps,
            stride=stride,
            title=f"{target.task} / {condition} / {name} / seed {seed}",
        )
    finally:
        env.close()
