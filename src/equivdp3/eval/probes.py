"""Perception probes: does a planner use its point cloud? Evaluate it with the cloud doctored.

- ``zero``: every cloud is all zeros (the paper's definition of a blind planner).
- ``freeze``: every cloud is the episode's first one (the scene as it was at the start: the
  box never seen to move, the hands never seen to close on it).
- ``swap``: every cloud is captured in a *donor* scene: the same task and condition drawn
  from another seed (so the box stands elsewhere), with the robot mirrored into the pose it
  has in the episode. The robot's own points stay true; only the scene is someone else's.
- ``shuffle``: as ``swap``, with a new donor scene at every planner call (a cloud from a
  different episode each time).

A planner whose success does not drop under a probe did not need that information from the
cloud. The donor seeds derive from the episode's scene seed, so a probed episode is as
reproducible as a plain one. Donor clouds are captured at the planner call and stand in for
every observation of its history (the history spans one control step).
"""

from __future__ import annotations

import numpy as np

from equivdp3.spec import OBS_POINT_CLOUD

PROBES = ("none", "zero", "freeze", "swap", "shuffle")
DONOR_PROBES = ("swap", "shuffle")
_DONOR_KEY = 0x5EED  # spawn key that separates donor seeds from the episode's own streams


def donor_seed(scene_seed: int, call: int = 0) -> int:
    """The donor scene's seed for planner call ``call`` of the episode seeded ``scene_seed``
    (``swap`` uses call 0 throughout)."""
    seq = np.random.SeedSequence(int(scene_seed), spawn_key=(_DONOR_KEY, int(call)))
    return int(seq.generate_state(1, np.uint32)[0])


class ProbedPolicy:
    """``policy`` whose every observed cloud is replaced as ``probe`` says (a ``spec.Policy``). ``env`` is the episode's env (its seed and robot pose are read);
    ``donor`` a second env of the same task and condition, needed by ``swap``/``shuffle``."""

    def __init__(self, policy, probe: str, env, donor=None) -> None:
        if probe not in PROBES or probe == "none":
            raise ValueError(f"probe must be one of {PROBES[1:]}, got {probe!r}")
        if probe in DONOR_PROBES and donor is None:
            raise ValueError(f"probe {probe!r} needs a donor env of the same task")
        self.policy, self.probe, self.env, self.donor = policy, probe, env, donor
        self.n_obs_steps = policy.n_obs_steps
        self.n_action_steps = policy.n_action_steps
        self.precision = getattr(policy, "precision", None)
        self._episode_seed: int | None = None

    def reset(self, seed: int | None = None) -> None:
        if seed is None:
            self.policy.reset()
        else:
            self.policy.reset(seed=seed)
        self._episode_seed = None  # the env is reset after the policy: read it at the 1st call

    def predict_action_chunk(self, history):
        if self._episode_seed is None:  # the episode's first call
            self._episode_seed, self._calls, self._first = self.env.episode_meta["seed"], 0, None
            if self.probe == "swap":
                self.donor.reset(seed=donor_seed(self._episode_seed), capture_cloud=False)
        cloud = self._cloud(history)
        self._calls += 1
        return self.policy.predict_action_chunk(
            [{**obs, OBS_POINT_CLOUD: cloud} for obs in history]
        )

    def _cloud(self, history) -> np.ndarray:
        real = np.asarray(history[-1][OBS_POINT_CLOUD])
        if self.probe == "zero":
            return np.zeros_like(real)
        if self.probe == "freeze":
            if self._first is None:
                self._first = real.copy()
            return self._first
        if self.probe == "shuffle":
            self.donor.reset(seed=donor_seed(self._episode_seed, self._calls), capture_cloud=False)
        self.donor.mirror_robot(self.env)
        cloud, _ = self.donor.capture_cloud()
        return cloud
