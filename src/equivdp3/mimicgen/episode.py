"""One generation attempt: a new scene, re-targeted source segments, execution, success check.

Per subtask (annotation.py), at its first step:

1. read the reference object's pose ``world_T_obj_new`` from the env's privileged state;
2. pick the source whose object pose at that subtask's start is nearest (``select.py``);
3. arm subtask: re-target the source's world wrist targets (retarget.py), interpolate from the
   last commanded targets into the first one over ``interpolation_steps``, then follow them,
   each step commanding ``inv(world_T_pelvis_now) @ world_T_wrist_new[t]`` with the source's
   hands, torso and base entries, plus Gaussian noise on the wrist entries (and, with
   ``correction``, a smooth offset that is sent but not stored: config.py);
   navigate subtask: walk to the re-targeted stance (navigation.py);
4. after the last subtask hold the last command until the success check passes, for at
   most ``tail_steps`` (with ``whole_task`` the env does not end at success, so the episode
   holds the whole source plan, release and retreat included).

The attempt runs without clouds (they are most of a step's cost, and only successes are
kept); a success is then replayed from the same scene seed with its exact commands, capturing
the cloud at every step (``record``). MuJoCo is deterministic, and ``record`` checks that the
replayed states equal the first pass.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from equivdp3.mimicgen import retarget as rt
from equivdp3.mimicgen.annotation import SubtaskSpec
from equivdp3.mimicgen.config import EpisodeConfig
from equivdp3.mimicgen.exceptions import ReplayMismatch
from equivdp3.mimicgen.select import select_source
from equivdp3.mimicgen.sources import SourceDemo
from equivdp3.spec import Command

C = Command


def attempt_seeds(seed: int, attempt: int) -> tuple[int, np.random.Generator]:
    """(scene seed for ``env.reset``, generator for source choice and noise) of an attempt:
    both from ``SeedSequence([seed, attempt])``, independent of workers and resumption."""
    scene, rest = np.random.SeedSequence([seed, attempt]).spawn(2)
    return int(scene.generate_state(1)[0]), np.random.default_rng(rest)


@dataclass
class Attempt:
    """The outcome of one attempt (first pass, no clouds)."""

    attempt: int
    scene_seed: int
    success: bool
    failure_reason: str | None
    commands: np.ndarray  # (T, 23) what was sent, noise included
    labels: np.ndarray  # (T, 23) what the store keeps: the commands less any correction
    states: np.ndarray  # (T, 28) float32, the observation before each command
    subtasks: list[dict[str, Any]] = field(default_factory=list)  # name, source, start, stop
    env_meta: dict[str, Any] = field(default_factory=dict)
    env_subgoals: dict[str, Any] = field(default_factory=dict)

    @property
    def n_steps(self) -> int:
        return len(self.commands)

    def meta(self) -> dict[str, Any]:
        """The episode_meta entry of a kept attempt."""
        return {
            "attempt": self.attempt,
            "seed": self.scene_seed,
            "subtasks": self.subtasks,
            "sources": sorted({s["source"] for s in self.subtasks}),
            "subgoals": self.env_subgoals,
            "scene": self.env_meta,
        }


class _Execution:
    """Steps the env, keeping the commands, the pre-command states and the latest info."""

    def __init__(self, env, obs) -> None:
        self.env = env
        self.obs = obs
        self.commands: list[np.ndarray] = []
        self.labels: list[np.ndarray] = []
        self.states: list[np.ndarray] = []
        self.info: dict[str, Any] = {}
        self.done = False

    def step(self, command: np.ndarray, label: np.ndarray | None = None) -> None:
        self.states.append(np.asarray(self.obs["state"], dtype=np.float32))
        self.commands.append(np.asarray(command, dtype=np.float64))
        self.labels.append(np.asarray(command if label is None else label, dtype=np.float64))
        self.obs, _, terminated, truncated, self.info = self.env.step(command, capture_cloud=False)
        self.done = bool(terminated or truncated)

    @property
    def t(self) -> int:
        return len(self.commands)


class AttemptRunner:
    """Builds and executes attempts on one env (one per worker process)."""

    def __init__(
        self,
        env,
        sources: list[SourceDemo],
        specs: tuple[SubtaskSpec, ...],
        config: EpisodeConfig | None = None,
        seed: int = 0,
    ) -> None:
        self.env = env
        self.sources = sources
        self.specs = specs
        self.config = config or EpisodeConfig()
        self.seed = seed
        self._navigator = None  # built on the first navigation subtask (Task 1)
        self._last_world: tuple[np.ndarray, np.ndarray] = (np.eye(4), np.eye(4))
        self._last_command = np.zeros(23)

    # ---- one attempt ------------------------------------------------------------------
    def run(self, attempt: int) -> Attempt:
        """Attempt ``attempt``: its scene and random stream come from ``(seed, attempt)``."""
        scene_seed, rng = attempt_seeds(self.seed, attempt)
        return self.execute(scene_seed, rng, attempt=attempt)

    def execute(self, scene_seed: int, rng: np.random.Generator, attempt: int = -1) -> Attempt:
        """Stitch and execute one episode in the scene of ``scene_seed``."""
        obs, _ = self.env.reset(seed=scene_seed, capture_cloud=False)
        ex = _Execution(self.env, obs)
        priv = self.env.privileged()
        hold = self.env.hold_command()
        last = rt.command_wrists_world(hold[None], priv["world_T_pelvis"][None])
        self._last_world = (last[0][0], last[1][0])
        self._last_command = hold
        subtasks = []
        for spec in self.specs:
            if ex.done:
                break
            start = ex.t
            priv = self.env.privileged()
            world_T_obj_new = priv[f"world_T_{spec.frame}"]
            src = select_source(
                self.sources, spec.name, spec.frame, world_T_obj_new, rng, self.config
            )
            drawn = {}
            if spec.kind == "arm":
                drawn = self._run_arm(ex, spec, src, world_T_obj_new, rng)
            else:
                self._run_navigation(ex, spec, src, world_T_obj_new, rng)
            subtasks.append(
                {"name": spec.name, "source": src.name, "start": start, "stop": ex.t, **drawn}
            )
        for _ in range(self.config.tail_steps):
            if ex.done or ex.info.get("success"):
                break
            ex.step(self._noisy(self._last_command, rng, apply=True))
        success = bool(ex.info.get("success", False))
        reason = ex.info.get("failure_reason") or (None if success else "incomplete")
        return Attempt(
            attempt=attempt,
            scene_seed=scene_seed,
            success=success,
            failure_reason=reason,
            commands=np.stack(ex.commands) if ex.commands else np.zeros((0, 23)),
            labels=np.stack(ex.labels) if ex.labels else np.zeros((0, 23)),
            states=np.stack(ex.states) if ex.states else np.zeros((0, 28), np.float32),
            subtasks=subtasks,
            env_meta=dict(self.env.episode_meta),
            env_subgoals=dict(ex.info.get("subgoals", {})),
        )

    def _run_arm(self, ex: _Execution, spec, src: SourceDemo, world_T_obj_new, rng) -> dict:
        """Interpolate into, then follow, the re-targeted source segment. Returns what was
        drawn for the episode meta: the correction offset, where one applies."""
        span = src.span(spec.name)
        cmds = src.commands[span.start : span.stop]
        left_src, right_src = rt.command_wrists_world(
            cmds, src.world_T_pelvis[span.start : span.stop]
        )
        world_T_obj_src = src.frame_pose(spec.frame, span.start)
        left = rt.retarget(world_T_obj_new, world_T_obj_src, left_src)
        right = rt.retarget(world_T_obj_new, world_T_obj_src, right_src)
        n = self.config.interpolation_steps
        if n:
            fractions = np.arange(1, n + 1) / (n + 1)
            left_i = rt.interpolate_T(self._last_world[0], left[0], fractions)
            right_i = rt.interpolate_T(self._last_world[1], right[0], fractions)
            template = cmds[0].copy()
            template[C.HANDS] = self._last_command[C.HANDS]
            for k in range(n):
                if ex.done:
                    return {}
                cmd = self._command(template, left_i[k], right_i[k])
                noisy = self._noisy(cmd, rng, apply=self.config.noise_during_interpolation)
                ex.step(noisy)
        offset = self._correction(spec.name, rng)
        offsets = None
        if offset is not None:  # a half sine over the steps: zero before and after them
            weight = np.sin(np.pi * np.arange(1, len(cmds) + 1) / (len(cmds) + 1))
            offsets = weight[:, None] * offset
        for t in range(len(cmds)):
            if ex.done:
                break
            label = self._noisy(self._command(cmds[t], left[t], right[t]), rng, apply=True)
            sent = label
            if offsets is not None:
                sent = label.copy()
                sent[C.LEFT_WRIST_POS] += offsets[t]
                sent[C.RIGHT_WRIST_POS] += offsets[t]
            ex.step(sent, label)
            self._last_world = (left[t], right[t])
        return {} if offset is None else {"correction": offset.round(6).tolist()}

    def _correction(self, subtask: str, rng: np.random.Generator) -> np.ndarray | None:
        """The horizontal offset (pelvis frame) of both wrists at the middle of this
        subtask, or None. Drawn only where it applies, so without corrections the random
        stream is the one from before the option."""
        cfg = self.config
        if not cfg.correction or subtask not in cfg.correction_subtasks:
            return None
        return np.array([*rng.normal(0.0, cfg.correction, size=2), 0.0])

    def _command(self, template: np.ndarray, world_T_left, world_T_right) -> np.ndarray:
        """The source's command with re-targeted wrists, holding the base as the episode
        holds it now: the source's base entries are its own scene's (a stance goal in its
        world; zero velocities otherwise, which holding reproduces)."""
        world_T_pelvis = self.env.privileged()["world_T_pelvis"]
        cmd = rt.wrists_in_pelvis(template, world_T_left, world_T_right, world_T_pelvis)
        cmd[C.BASE_VEL] = self._last_command[C.BASE_VEL]
        self._last_command = cmd
        return cmd

    def _noisy(self, cmd: np.ndarray, rng: np.random.Generator, apply: bool) -> np.ndarray:
        """The command with N(0, noise) on wrist positions and quaternion entries (quaternions
        renormalised and made canonical). Drawn every step so the random stream does not
        depend on where noise is switched off."""
        sigma = self.config.noise
        draws = rng.normal(0.0, 1.0, size=14)
        if sigma == 0 or not apply:
            return cmd
        out = cmd.copy()
        out[C.LEFT_WRIST] += sigma * draws[:7]
        out[C.RIGHT_WRIST] += sigma * draws[7:]
        for sl in (C.LEFT_WRIST_QUAT, C.RIGHT_WRIST_QUAT):
            q = out[sl] / np.linalg.norm(out[sl])
            out[sl] = -q if q[0] < 0 else q
        return out

    def _run_navigation(self, ex: _Execution, spec, src: SourceDemo, world_T_obj_new, rng) -> None:
        """Walk through the source's stances of this subtask, one per expert segment, each
        re-targeted with the reference object's pose at the subtask's start (navigation.py).
        The frozen ``pelvis`` frame and the live object frames are the new scene's."""
        from equivdp3.mimicgen.navigation import StanceWalker

        if self._navigator is None:
            self._navigator = StanceWalker(self.env)
        span = src.span(spec.name)
        world_T_obj_src = src.frame_pose(spec.frame, span.start)
        hold = self._last_command.copy()
        for name, _start, stop in span.segments:
            if ex.done:
                return
            nav = self._navigator.retargeted(name, spec.frame, src, world_T_obj_src, stop)
            hold[C.BASE_VEL] = self._navigator.walk(
                ex, nav, hold, lambda cmd: self._noisy(cmd, rng, apply=True)
            )
        self._last_command = hold
        priv = self.env.privileged()
        last = rt.command_wrists_world(hold[None], priv["world_T_pelvis"][None])
        self._last_world = (last[0][0], last[1][0])

    # ---- replay with clouds -----------------------------------------------------------
    def record(self, attempt: Attempt) -> tuple[np.ndarray, np.ndarray]:
        """Replay a successful attempt capturing clouds: (clouds (T, N, 3), states (T, 28))."""
        obs, _ = self.env.reset(seed=attempt.scene_seed, capture_cloud=True)
        clouds, states = [], []
        info: dict[str, Any] = {}
        for t, cmd in enumerate(attempt.commands):
            clouds.append(obs["point_cloud"])
            states.append(np.asarray(obs["state"], dtype=np.float32))
            last = t == len(attempt.commands) - 1
            obs, _, terminated, truncated, info = self.env.step(cmd, capture_cloud=not last)
            if (terminated or truncated) and not last:
                raise ReplayMismatch(
                    f"attempt {attempt.attempt}: the replay ended at step {t + 1} of "
                    f"{attempt.n_steps}; the simulation is not deterministic"
                )
        states_arr = np.stack(states)
        if not np.array_equal(states_arr, attempt.states) or not info.get("success"):
            diff = float(np.max(np.abs(states_arr - attempt.states)))
            raise ReplayMismatch(
                f"attempt {attempt.attempt}: replaying its commands gave other states (max "
                f"difference {diff:.3g}, success {info.get('success')}); the simulation is "
                "not deterministic for this scene seed"
            )
        return np.stack(clouds).astype(np.float32), states_arr
