"""Headless video of one episode and a picture of the point clouds the policy saw.

MuJoCo picks its OpenGL backend from ``MUJOCO_GL`` when it is first imported, so
:func:`choose_gl_backend` must run before anything imports mujoco. It probes each candidate
(EGL, which works with Mesa's llvmpipe and no GPU, then OSMesa) in a short subprocess that
creates an offscreen context, because a failed backend cannot be swapped out of a running
process.
"""

from __future__ import annotations

import inspect
import os
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from equivdp3.io import atomic_write, atomic_write_json
from equivdp3.sim.exceptions import PolicyNotFound, RenderBackendError, SimError
from equivdp3.spec import CONTROL_HZ, OBS_POINT_CLOUD

HEADLESS_BACKENDS = ("egl", "osmesa")
_PROBE = (
    "import mujoco; m = mujoco.MjModel.from_xml_string('<mujoco/>'); "
    "r = mujoco.Renderer(m, 8, 8); r.render(); r.close()"
)


def _probe(backend: str, timeout_s: float = 60.0) -> str | None:
    """None if ``backend`` renders in a fresh interpreter, else the reason it does not."""
    env = {**os.environ, "MUJOCO_GL": backend}
    env.pop("PYOPENGL_PLATFORM", None)  # mujoco sets it to match MUJOCO_GL
    try:
        proc = subprocess.run(
            [sys.executable, "-c", _PROBE],
            env=env,
            capture_output=True,
            text=True,
            timeout=timeout_s,
        )
    except subprocess.TimeoutExpired:
        return f"timed out after {timeout_s} s"
    if proc.returncode == 0:
        return None
    lines = (proc.stderr or proc.stdout).strip().splitlines()
    return lines[-1] if lines else f"exit code {proc.returncode}"


def choose_gl_backend() -> str:
    """Set ``MUJOCO_GL`` to a headless backend that works here and return its name.

    An explicit ``MUJOCO_GL`` is honoured (and checked); otherwise EGL, then OSMesa. If mujoco
    is already imported its backend is fixed: it is returned as is.
    """
    if "mujoco" in sys.modules:
        return os.environ.get("MUJOCO_GL", "")
    requested = os.environ.get("MUJOCO_GL")
    candidates = (requested,) if requested else HEADLESS_BACKENDS
    failures = []
    for backend in candidates:
        reason = _probe(backend)
        if reason is None:
            os.environ["MUJOCO_GL"] = backend
            return backend
        failures.append(f"{backend}: {reason}")
    raise RenderBackendError(
        "no OpenGL backend could render offscreen ("
        + "; ".join(failures)
        + "). Install Mesa's EGL (libegl1, libgl1-mesa-dri) or OSMesa (libosmesa6), or set "
        "MUJOCO_GL to a backend that works here"
    )


def load_policy(policy: str, task: str, env, device: str = "cpu"):
    """``expert`` -> the task's scripted expert; a directory -> the saved planner in it (a
    policy directory with model.safetensors, or a run directory with policy/)."""
    if policy == "expert":
        from equivdp3 import experts

        return experts.make(task, env)
    path = Path(policy)
    if (path / "policy" / "model.safetensors").is_file():
        path = path / "policy"
    if not (path / "model.safetensors").is_file():
        raise PolicyNotFound(
            f"--policy {policy!r}: expected `expert` or a directory holding model.safetensors "
            "(a saved planner) or policy/model.safetensors (a run directory)"
        )
    from equivdp3.policy.planner import DP3Planner

    return DP3Planner.from_pretrained(path, device=device)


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
    import imageio.v2 as imageio

    from equivdp3.sim.runners import run_episode

    if stride < 1:
        raise ValueError(f"stride must be >= 1, got {stride}")
    out_dir = Path(out_dir)
    video_path = out_dir / f"{stem}.mp4"
    clouds: list[tuple[int, np.ndarray]] = []
    outcome = {}

    def record(tmp: Path) -> None:
        # ffmpeg picks the container from the extension: encode to <tmp>.mp4, then move it
        # onto tmp, which atomic_write fsyncs and renames onto the final path
        encoding = tmp.with_name(tmp.name + ".mp4")
        writer = imageio.get_writer(
            encoding, fps=CONTROL_HZ / stride, codec="libx264", macro_block_size=1
        )

        def on_frame(step: int, env, obs: dict):
            if obs.get(OBS_POINT_CLOUD) is not None:
                clouds.append((step, np.array(obs[OBS_POINT_CLOUD])))
            if step % stride == 0:
                writer.append_data(env.render())
                return step
            return None

        try:
            outcome["result"] = run_episode(
                env, policy, seed=seed, runner=runner, max_steps=max_steps, on_frame=on_frame
            )
        finally:
            writer.close()
            if "result" not in outcome and encoding.exists():
                encoding.unlink()
        os.replace(encoding, tmp)

    atomic_write(video_path, record)
    result = outcome["result"]
    if not clouds:
        raise SimError("the episode produced no point cloud to plot: env.reset() returned none")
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
            "video_frames": len(result.frames or []),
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
        frames=len(result.frames or []),
    )


def render_episode(
    task: str,
    policy: str,
    seed: int,
    out_dir: str | os.PathLike,
    condition: str = "id",
    runner: str = "sync",
    max_steps: int | None = None,
    stride: int = 2,
    device: str = "cpu",
) -> RenderOutputs:
    """``equivdp3 render``: pick a headless GL backend, build the env and the policy
    (``expert`` or a saved planner directory), then :func:`record_episode`."""
    choose_gl_backend()
    from equivdp3 import sim

    env = sim.make(task, condition)
    try:
        agent = load_policy(policy, task, env, device)
        if "seed" in inspect.signature(agent.reset).parameters:
            agent.reset(seed=seed)  # the planner's DDIM noise; the runner's reset() keeps it
        name = "expert" if policy == "expert" else policy_label(policy)
        return record_episode(
            env,
            agent,
            seed,
            out_dir,
            stem=f"{task}_{condition}_{name}_seed{seed}",
            runner=runner,
            max_steps=max_steps,
            stride=stride,
            title=f"{task} / {condition} / {name} / seed {seed}",
        )
    finally:
        env.close()
