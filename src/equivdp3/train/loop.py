"""Behaviour-cloning training of the DP3 planner: ``train(cfg) -> run directory``.

Per step: AdamW on the x0-MSE diffusion loss, cosine LR schedule with linear warm-up, EMA
update (decay 1 - (1 + k)^-0.75, capped at 0.9999). Per epoch: validation loss with the EMA
weights on a fixed subset of held-out windows, one JSONL line, a checkpoint every few
epochs. At the end: the EMA policy in ``<out>/policy`` and a loss-curve PNG.

Determinism: weights are initialised after ``torch.manual_seed(seed)``; noise and diffusion
steps come from a generator seeded by ``seed``; the data order of epoch e is a permutation
from a generator seeded by (seed, e), so it needs no state to resume. Checkpoints restore
everything else (see ``checkpoint.py``).
"""

from __future__ import annotations

import contextlib
import json
import math
import shutil
import time
from dataclasses import MISSING, dataclass, field, fields
from pathlib import Path
from typing import Any

import numpy as np
import torch

from equivdp3 import geometry as tf
from equivdp3.data import DatasetError, make_split, strata_values, validate
from equivdp3.io import (
    append_jsonl,
    atomic_write_json,
    atomic_write_text,
    exclusive_lock,
    read_jsonl,
)
from equivdp3.layout import SNAPSHOTS, snapshot_dir
from equivdp3.machine import has_bf16_units
from equivdp3.policy import DP3Planner
from equivdp3.policy.goal_frame import pelvis_planar
from equivdp3.spec import (
    CLOUDLESS_ENCODERS,
    COMMAND_DIM,
    GRASP_SUBTASK,
    PLACE_GOAL_SUBTASK,
    SHIFT_SUBTASK,
    TASK_SPECS,
    Command,
)
from equivdp3.stamp import stamp
from equivdp3.train import parallel
from equivdp3.train.augment import SceneShift
from equivdp3.train.checkpoint import latest_checkpoint, load_checkpoint, save_checkpoint
from equivdp3.train.config import TrainConfig
from equivdp3.train.exceptions import ResumeMismatch, RunExists, RunLocked, TrainConfigError
from equivdp3.train.plot import plot_losses
from equivdp3.train.windows import WindowDataset

TRAIN_ARTEFACTS = (
    "config.json",
    "split.json",
    "train_log.jsonl",
    "loss_curve.png",
    "checkpoints",
    "policy",
    SNAPSHOTS,
)
# a run folder may move to another device, thread or process count, and checkpoint more or
# less often: none of these change the weights beyond float round-off
RESUME_IGNORES = (
    "device",
    "num_threads",
    "processes",
    "fused_optimizer",
    "out",
    "checkpoint_every",
    "checkpoint_every_steps",
)


# fields that have a plain default; a run's config.json from before a field existed
# resumes when the field is given at that default
_TRAIN_DEFAULTS = {f.name: f.default for f in fields(TrainConfig) if f.default is not MISSING}


def resolve_device(name: str) -> torch.device:
    if name == "auto":
        return torch.device("cuda" if torch.cuda.is_available() else "cpu")
    return torch.device(name)


def resolve_train_precision(precision: str, device: torch.device) -> str:
    """``auto``: bf16 where ``device`` multiplies bf16 itself, else fp32 (TrainConfig)."""
    if precision != "auto":
        return precision
    if device.type == "cuda":
        return "bf16" if torch.cuda.is_bf16_supported() else "fp32"
    return "bf16" if device.type == "cpu" and has_bf16_units() else "fp32"


def _epoch_order(n: int, seed: int, epoch: int) -> torch.Tensor:
    seq = np.random.SeedSequence([seed, epoch]).generate_state(2, np.uint32)
    gen = torch.Generator().manual_seed(int(seq[0]) << 31 | int(seq[1]) >> 1)
    return torch.randperm(n, generator=gen)


@contextlib.contextmanager
def _torch_settings(deterministic: bool, num_threads: int | None):
    """Deterministic algorithms and the CPU thread count for the run, restored after."""
    before = torch.are_deterministic_algorithms_enabled(), torch.get_num_threads()
    if deterministic:
        torch.use_deterministic_algorithms(True)
    if num_threads is not None:
        torch.set_num_threads(num_threads)
    try:
        yield
    finally:
        torch.use_deterministic_algorithms(before[0])
        torch.set_num_threads(before[1])


def _threads(cfg: TrainConfig) -> int | None:
    """Torch threads per process: the config's, else with several processes this process's
    threads shared out (a sweep's chain has its share of the cores already), else
    unchanged (None)."""
    if cfg.num_threads is not None or cfg.processes == 1:
        return cfg.num_threads
    return max(1, torch.get_num_threads() // cfg.processes)


def _prepare_directory(out: Path, run_config: dict, resume: bool, force: bool) -> bool:
    """Returns True when the run there is already finished (and --resume was given)."""
    cfg_path = out / "config.json"
    if not cfg_path.exists() and not (out / "checkpoints").exists():
        return False
    if force:  # before reading anything: --force is also the remedy for a damaged run
        for name in TRAIN_ARTEFACTS:
            path = out / name
            if path.is_dir():
                shutil.rmtree(path)
            elif path.exists():
                path.unlink()
        return False
    latest = latest_checkpoint(out / "checkpoints")
    finished = bool(latest and latest.get("finished"))
    state = "a finished" if finished else "an unfinished"
    if not resume:
        raise RunExists(
            f"{out} holds {state} run; pass --resume to continue it, --force to start over, "
            "or choose another --out"
        )
    if cfg_path.exists():
        stored = json.loads(cfg_path.read_text())
        diffs = _config_diff(stored.get("train", {}), run_config["train"])
        if diffs:
            raise ResumeMismatch(
                f"{out} was started with another config; differing fields: " + "; ".join(diffs)
            )
    return finished


def _config_diff(old: dict, new: dict, prefix: str = "") -> list[str]:
    diffs = []
    for key in sorted(set(old) | set(new)):
        if not prefix and key in RESUME_IGNORES:
            continue
        if not prefix and key not in old and key in _TRAIN_DEFAULTS:
            if new[key] == _TRAIN_DEFAULTS[key]:
                continue  # added since the run started, at its default: trains the same
        a, b = old.get(key, "<absent>"), new.get(key, "<absent>")
        if isinstance(a, dict) and isinstance(b, dict):
            diffs += _config_diff(a, b, f"{prefix}{key}.")
        elif a != b:
            diffs.append(f"{prefix}{key}: run has {a!r}, given {b!r}")
    return diffs


@torch.no_grad()
def _validation_loss(model, data: WindowDataset | None, ids, batch_size, seed, device):
    if data is None or len(ids) == 0:
        return None
    gen = torch.Generator(device=device).manual_seed(seed + 1)
    model.eval()
    total, count = 0.0, 0
    for i in range(0, len(ids), batch_size):
        chunk = ids[i : i + batch_size]
        loss = model.compute_loss(data.batch(chunk, device), generator=gen)
        total += float(loss) * len(chunk)
        count += len(chunk)
    model.train()
    return total / count


@dataclass
class _Run:
    """What set-up hands the epoch loop: the run directory, data and model."""

    cfg: TrainConfig
    out: Path
    task: str
    title: str
    device: torch.device
    model: DP3Planner
    train_data: WindowDataset
    val_data: WindowDataset | None
    val_ids: np.ndarray
    precision: str  # the resolved TrainConfig.precision
    shift: SceneShift | None = None  # TrainConfig.scene_shift


@dataclass
class _Optimisation:
    """Everything a checkpoint restores besides the weights."""

    optimizer: torch.optim.Optimizer
    lr_scheduler: Any
    ema: Any
    generator: torch.Generator
    total_steps: int
    steps_per_epoch: int


@contextlib.contextmanager
def ema_weights(ema, model):
    """The model holds the EMA weights inside the block, its own again after."""
    ema.store(model.parameters())
    ema.copy_to(model.parameters())
    try:
        yield
    finally:
        ema.restore(model.parameters())


def _place_subtask(task: str) -> str | None:
    """The subtask ending over the place goal of a task that stands (``PLACE_GOAL_SUBTASK``)."""
    return PLACE_GOAL_SUBTASK.get(TASK_SPECS[task].family) if task in TASK_SPECS else None


def _wrists_at_last(ds, arrays, episodes, ends, subtask: str, option: str):
    """Per episode: its bounds in ``arrays``, the indices there of its first and last
    ``subtask`` step, and the mean of the two commanded wrist positions at the last (x, y,
    pelvis frame)."""
    start = 0
    for i, end in zip(episodes, ends, strict=True):
        steps = np.flatnonzero(ds.step_subtasks(i) == subtask)
        if not len(steps):
            raise DatasetError(
                f"episode {i} has no {subtask!r} step, where {option} reads its goal",
                array="episode_meta",
            )
        last = start + steps[-1]
        wrists = arrays["action"][last, Command.LEFT_WRIST_POS]
        wrists = (wrists + arrays["action"][last, Command.RIGHT_WRIST_POS])[:2] / 2
        yield start, int(end), start + steps[0], last, wrists
        start = int(end)


def _grasp_points(ds, arrays, episodes, ends) -> tuple[np.ndarray, np.ndarray]:
    """``keypoint_target="grasp"``: each step's grasp point (x, y) seen from its pelvis, and
    1 on the steps up to its episode's last ``GRASP_SUBTASK`` step (where the box still
    lies where it was grasped)."""
    subtask = GRASP_SUBTASK[TASK_SPECS[ds.task].family]
    points, held = [], []
    option = "policy.keypoint_target='grasp'"
    for start, end, _, last, wrists in _wrists_at_last(ds, arrays, episodes, ends, subtask, option):
        world = tf.planar_from_frame([*wrists, 0.0], pelvis_planar(arrays["state"][last]))
        points.append(tf.planar_in_frame(world, pelvis_planar(arrays["state"][start:end]))[:, :2])
        held.append(np.arange(start, end) <= last)
    return np.concatenate(points), np.concatenate(held)


def _load(
    ds, episodes, policy_cfg, shift: bool = False
) -> tuple[dict[str, np.ndarray], np.ndarray]:
    """The episodes' arrays, with each step's ``world_goal`` flag for ``goal_frame`` "subtask",
    "keypoint" or "keypoint_world" and a stance task's ``keypoint_goal_weight`` (1 in the task's
    ``world_goal_subtasks``), or its ``grasp_point`` and ``before_lift`` flag for
    ``keypoint_target="grasp"``, or a standing task's ``place_goal`` (x, y; every step of an
    episode holds the mean of the wrist commands at the last step of its
    ``PLACE_GOAL_SUBTASK``) and, for ``wrist_frame="place"``, each step's ``place_frame``
    flag (1 from that subtask on); with ``shift``, each step's ``shiftable`` flag (1 in the
    task's ``SHIFT_SUBTASK``, where ``TrainConfig.scene_shift`` may move the scene)."""
    arrays, ends = ds.load(episodes)
    if shift:
        walk = SHIFT_SUBTASK[TASK_SPECS[ds.task].family]
        arrays["shiftable"] = np.concatenate(
            [ds.step_subtasks(i) == walk for i in episodes]
        ).astype(np.float32)
    place = _place_subtask(ds.task)
    if policy_cfg.keypoint_target == "grasp":
        arrays["grasp_point"], arrays["before_lift"] = _grasp_points(ds, arrays, episodes, ends)
    if policy_cfg.keypoint_goal_weight and place:
        goals, frames = [], []
        option = "policy.keypoint_goal_weight (spec.PLACE_GOAL_SUBTASK)"
        for start, end, first, _, wrists in _wrists_at_last(
            ds, arrays, episodes, ends, place, option
        ):
            goals.append(np.broadcast_to(wrists, (end - start, 2)))
            frames.append(np.arange(start, end) >= first)
        arrays["place_goal"] = np.concatenate(goals).astype(np.float32)
        if policy_cfg.wrist_frame == "place":
            arrays["place_frame"] = np.concatenate(frames).astype(np.float32)
    elif policy_cfg.flags_world_goal or (
        policy_cfg.keypoint_goal_weight and policy_cfg.keypoint_target == "goal"
    ):
        world = TASK_SPECS[ds.task].world_goal_subtasks
        arrays["world_goal"] = np.concatenate(
            [np.isin(ds.step_subtasks(i), world) for i in episodes]
        ).astype(np.float32)
    return arrays, ends


def _windows(arrays, ends, policy_cfg) -> WindowDataset:
    return WindowDataset(
        arrays, ends, policy_cfg.horizon, policy_cfg.n_obs_steps, policy_cfg.n_action_steps
    )


def _set_up(cfg: TrainConfig, resume: bool, force: bool, held: contextlib.ExitStack) -> _Run | None:
    """Build the run (``_build``), then lock (into ``held``) and prepare the run directory;
    None when ``resume`` finds the run already finished. Bad input fails before anything is
    written."""
    run, run_config, split = _build(cfg)
    _lock_run(run.out, held)
    if _prepare_directory(run.out, run_config, resume, force):
        return None
    run.out.mkdir(parents=True, exist_ok=True)
    atomic_write_json(run.out / "config.json", run_config)
    atomic_write_json(run.out / "split.json", split.to_dict())
    return run


def _build(cfg: TrainConfig, validation: bool = True) -> tuple[_Run, dict, Any]:
    """Validate the dataset, draw the split, build the model and fit its normalisers; the
    run, its config.json and the split. Writes nothing, so every process of a data-parallel
    run builds its own (``validation=False``: without the held-out windows)."""
    out = Path(cfg.out)
    device = resolve_device(cfg.device)
    if cfg.processes > 1 and device.type != "cpu":
        raise TrainConfigError(
            f"processes={cfg.processes} shares a batch over CPU cores; on {device} train in "
            "one process (processes=1)"
        )
    ds = validate(cfg.dataset, check_values=False)
    strata = None
    if cfg.budget_strata is not None:
        try:
            strata = strata_values(ds.episode_meta, cfg.budget_strata)
        except KeyError as e:
            raise TrainConfigError(f"budget_strata: {cfg.dataset}: {e.args[0]}") from None
    split = make_split(
        ds.n_episodes, cfg.n_demo, cfg.val_fraction, cfg.split_seed, strata, cfg.budget_strata
    )
    policy_cfg = cfg.policy.replace(
        state_dim=ds.state_dim, action_dim=ds.action_dim, num_points=ds.num_points
    )
    base_command = TASK_SPECS[ds.task].base_command if ds.task in TASK_SPECS else None
    if cfg.stand_deadband:
        if ds.action_dim != COMMAND_DIM:
            raise TrainConfigError(
                f"stand_deadband needs the {COMMAND_DIM}-d command; {cfg.dataset} holds "
                f"{ds.action_dim}-d actions"
            )
        if base_command not in (None, "velocity"):
            raise TrainConfigError(
                f"stand_deadband zeroes small base velocities; {ds.task}'s command entries "
                f"16-18 are a {base_command} goal, not velocities"
            )
        policy_cfg = policy_cfg.replace(action_deadband=Command.deadband())
    if policy_cfg.goal_frame != "world" and base_command != "stance":
        raise TrainConfigError(
            f"policy.goal_frame={policy_cfg.goal_frame!r} re-frames a stance task's pelvis "
            f"goal (command entries 16-18); {ds.task}'s commands hold none"
        )
    if policy_cfg.keypoint_goal_weight and base_command != "stance":
        if not _place_subtask(ds.task):
            raise TrainConfigError(
                f"policy.keypoint_goal_weight ties a keypoint to a stance task's pelvis goal "
                f"(command entries 16-18) or a standing task's place goal "
                f"(spec.PLACE_GOAL_SUBTASK); {ds.task} has neither"
            )
        if ds.action_dim != COMMAND_DIM:
            raise TrainConfigError(
                f"policy.keypoint_goal_weight reads the place goal off the {COMMAND_DIM}-d "
                f"command's wrists; {cfg.dataset} holds {ds.action_dim}-d actions"
            )
    if policy_cfg.keypoint_target == "grasp" and (
        base_command != "stance" or TASK_SPECS[ds.task].family not in GRASP_SUBTASK
    ):
        raise TrainConfigError(
            f"policy.keypoint_target='grasp' ties a keypoint to where a stance task's box is "
            f"grasped (spec.GRASP_SUBTASK); {ds.task} is not one"
        )
    if policy_cfg.keypoint_target == "grasp" and ds.action_dim != COMMAND_DIM:
        raise TrainConfigError(
            f"policy.keypoint_target='grasp' reads the grasp point off the {COMMAND_DIM}-d "
            f"command's wrists; {cfg.dataset} holds {ds.action_dim}-d actions"
        )
    if policy_cfg.wrist_frame == "place" and (
        base_command == "stance" or not _place_subtask(ds.task)
    ):
        raise TrainConfigError(
            f"policy.wrist_frame='place' plans the wrists relative to a standing task's place "
            f"goal (spec.PLACE_GOAL_SUBTASK); {ds.task} is not one"
        )
    if policy_cfg.flags_world_goal and not TASK_SPECS[ds.task].world_goal_subtasks:
        raise TrainConfigError(
            f"policy.goal_frame={policy_cfg.goal_frame!r} keeps the goal in the world in the task's "
            f"world_goal_subtasks; {ds.task} names none (spec.TASK_SPECS)"
        )
    if cfg.scene_shift and (
        base_command != "stance" or TASK_SPECS[ds.task].family not in SHIFT_SUBTASK
    ):
        raise TrainConfigError(
            f"scene_shift moves the scene and the pelvis goal of a stance task's walk to the box "
            f"(spec.SHIFT_SUBTASK); {ds.task} is not one"
        )
    if cfg.scene_shift and cfg.encoder in CLOUDLESS_ENCODERS:
        raise TrainConfigError(
            f"scene_shift moves what the cloud shows; {cfg.encoder!r} reads no cloud, so its "
            "goals would only be noise"
        )
    precision = resolve_train_precision(cfg.precision, device)
    train_cfg = TrainConfig.from_dict(
        {**cfg.to_dict(), "policy": policy_cfg.to_dict(), "precision": precision}
    )

    torch.manual_seed(cfg.seed)
    model = DP3Planner(policy_cfg, device=device, seed=cfg.seed)
    run_config = {
        "task": ds.task,
        "encoder": cfg.encoder,
        "n_demo": split.n_demo,
        "seed": cfg.seed,
        "preset": cfg.preset,
        "encoder_parameters": model.num_parameters(model.encoder),
        "unet_parameters": model.num_parameters(model.unet),
        "dataset": {
            "path": str(cfg.dataset),
            "n_episodes": ds.n_episodes,
            "num_points": ds.num_points,
            "state_dim": ds.state_dim,
            "action_dim": ds.action_dim,
            "condition": ds.attrs.get("condition"),
        },
        "policy": policy_cfg.to_dict(),
        "train": train_cfg.to_dict(),
        "stamp": stamp(
            ds.task,
            device=str(device),
            threads=_threads(cfg) or torch.get_num_threads(),
            precision=precision,
        ),
    }
    arrays, ends = _load(ds, split.budget, policy_cfg, shift=bool(cfg.scene_shift))
    train_data = _windows(arrays, ends, policy_cfg)
    if len(train_data) == 0:
        raise DatasetError(
            f"the {split.n_demo} budget episodes yield no training windows: episodes need at "
            f"least horizon - (n_obs_steps - 1) - (n_action_steps - 1) = "
            f"{policy_cfg.horizon - policy_cfg.n_obs_steps - policy_cfg.n_action_steps + 2} "
            "frames",
            array="meta/episode_ends",
        )
    val_data, val_ids = None, np.zeros(0, dtype=np.int64)
    if split.val and validation:
        val_data = _windows(*_load(ds, split.val, policy_cfg), policy_cfg)
        rng = np.random.default_rng(cfg.seed)
        n_val = min(len(val_data), cfg.max_val_windows)
        val_ids = np.sort(rng.choice(len(val_data), size=n_val, replace=False))
    shift, transform = None, model.planner_actions
    if cfg.scene_shift:
        walks = train_data.count_wholly("shiftable")
        if not walks:
            raise TrainConfigError(
                f"scene_shift: no training window lies wholly in the "
                f"{SHIFT_SUBTASK[TASK_SPECS[ds.task].family]!r} subtask of {cfg.dataset}"
            )
        run_config["scene_shift_windows"] = {"moved": walks, "of": len(train_data)}
        shift = SceneShift.fit(cfg.scene_shift, arrays["point_cloud"])
        transform = shift.widened(transform)
    actions = train_data.action_extremes(transform)
    model.fit_normalizers(actions, arrays["state"], arrays["point_cloud"])
    title = f"{ds.task} / {cfg.encoder} / n={split.n_demo} / seed {cfg.seed}"
    run = _Run(
        cfg, out, ds.task, title, device, model, train_data, val_data, val_ids, precision, shift
    )
    return run, run_config, split


def _optimisation(run: _Run) -> _Optimisation:
    from diffusers.optimization import get_cosine_schedule_with_warmup
    from diffusers.training_utils import EMAModel

    cfg, model = run.cfg, run.model
    steps_per_epoch = math.ceil(len(run.train_data) / cfg.batch_size)
    total_steps = cfg.epochs * steps_per_epoch
    if cfg.max_steps is not None:
        total_steps = min(total_steps, cfg.max_steps)
    optimizer = torch.optim.AdamW(
        model.parameters(),
        lr=cfg.lr,
        betas=cfg.betas,
        weight_decay=cfg.weight_decay,
        fused=cfg.fused_optimizer,
    )
    lr_scheduler = get_cosine_schedule_with_warmup(
        optimizer, min(cfg.warmup_steps, total_steps), total_steps
    )
    ema = EMAModel(
        model.parameters(),
        decay=cfg.ema_max_decay,
        use_ema_warmup=True,
        power=cfg.ema_power,
        inv_gamma=1.0,
        min_decay=0.0,
    )
    generator = torch.Generator(device=run.device).manual_seed(cfg.seed)
    return _Optimisation(optimizer, lr_scheduler, ema, generator, total_steps, steps_per_epoch)


def _checkpoint_state(opt: _Optimisation, model) -> dict:
    return dict(
        model=model,
        optimizer=opt.optimizer,
        lr_scheduler=opt.lr_scheduler,
        ema=opt.ema,
        generator=opt.generator,
    )


def train(
    cfg: TrainConfig,
    *,
    resume: bool = False,
    force: bool = False,
    progress: bool = True,
    stop_after_epochs: int | None = None,
    stop_after_steps: int | None = None,
) -> Path:
    """Train (or resume) the run in ``cfg.out``; returns the run directory. The dataset is
    validated first (structure; values of the loaded episodes), so a bad store fails before
    any training. ``stop_after_epochs`` / ``stop_after_steps`` end the call early with a
    checkpoint (at an epoch's end / inside one), leaving an unfinished run that
    ``resume=True`` continues (used to test exact resume)."""
    with contextlib.ExitStack() as held:  # the run's lock, taken once the inputs are valid
        run = _set_up(cfg, resume, force, held)
        if run is None:
            return Path(cfg.out)
        return _train(run, cfg, resume, progress, _Stop(stop_after_epochs, stop_after_steps))


def _lock_run(out: Path, held: contextlib.ExitStack) -> None:
    def busy() -> RunLocked:
        return RunLocked(
            f"{out} is being trained by another process right now (lock {out / '.lock'}); "
            "wait for it to finish, or stop it and pass --resume"
        )

    held.enter_context(exclusive_lock(out / ".lock", busy))


@dataclass(frozen=True)
class _Stop:
    """Where a test ends a call early (None: never)."""

    epochs: int | None = None
    steps: int | None = None


@dataclass
class _EpochSoFar:
    """The part of an epoch done before a mid-epoch checkpoint (empty at an epoch's start)."""

    batches: int = 0
    losses: list[float] = field(default_factory=list)
    samples: int = 0
    time_s: float = 0.0

    @classmethod
    def from_checkpoint(cls, meta: dict) -> _EpochSoFar:
        part = meta.get("epoch_so_far")
        return cls(**part) if part else cls()


@dataclass(frozen=True)
class _Start:
    """Where the steps begin: epochs and steps done, and the part of the next epoch done
    before a mid-epoch checkpoint."""

    epoch: int = 0
    step: int = 0
    so_far: _EpochSoFar = field(default_factory=_EpochSoFar)


def _restore(run: _Run, opt: _Optimisation, resume: bool) -> _Start:
    """With ``resume``, restore the latest checkpoint (if any) into the model and ``opt``."""
    ckpt_dir = run.out / "checkpoints"
    if not resume or latest_checkpoint(ckpt_dir) is None:
        return _Start()
    meta = load_checkpoint(ckpt_dir, **_checkpoint_state(opt, run.model))
    return _Start(int(meta["epoch"]), int(meta["step"]), _EpochSoFar.from_checkpoint(meta))


def _train(run: _Run, cfg, resume, progress, stop: _Stop) -> Path:
    opt = _optimisation(run)
    start = _restore(run, opt, resume)
    log_path = run.out / "train_log.jsonl"
    # drop log lines of epochs after the checkpoint (a crash after logging, before saving)
    log = (
        [r for r in read_jsonl(log_path) if r["epoch"] <= start.epoch] if log_path.exists() else []
    )
    atomic_write_text(log_path, "".join(json.dumps(r, sort_keys=True) + "\n" for r in log))
    threads = _threads(cfg)
    with (
        _torch_settings(cfg.deterministic, threads),
        parallel.start(
            cfg.processes, run.model.num_parameters(), _follow, cfg, resume, threads
        ) as team,
    ):
        team.check_same_model(run.model)
        _epochs(run, opt, team, log, start, progress, stop)
    return run.out


def _follow(team: parallel.Team, cfg: TrainConfig, resume: bool, threads: int | None) -> None:
    """A data-parallel process other than the first: the same steps on its share of each
    batch, writing nothing (process 0 logs, validates, keeps the EMA and checkpoints)."""
    with _torch_settings(cfg.deterministic, threads):
        run, _, _ = _build(cfg, validation=False)
        opt = _optimisation(run)
        start = _restore(run, opt, resume)
        team.check_same_model(run.model)
        run.model.train()
        step = start.step
        for epoch in range(start.epoch, cfg.epochs):
            order = _epoch_order(len(run.train_data), cfg.seed, epoch)
            first = start.so_far.batches if epoch == start.epoch else 0
            for b in range(first, opt.steps_per_epoch):
                if step >= opt.total_steps:
                    return
                _step(run, opt, team, order[b * cfg.batch_size : (b + 1) * cfg.batch_size], step)
                step += 1


def _step(run: _Run, opt: _Optimisation, team: parallel.Team, ids, step: int) -> float:
    """One AdamW step on the batch ``ids`` (this process's share of it, gradients summed
    over the team) and the schedule's; returns the batch's loss. The EMA is the caller's."""
    batch = run.train_data.batch(ids, run.device)
    if run.shift is not None:  # the same offsets in every process, and after a resume
        seed = np.random.SeedSequence([run.cfg.seed, step]).generate_state(1, np.uint32)[0]
        batch = run.shift(batch, torch.Generator().manual_seed(int(seed)))
    autocast = torch.autocast(run.device.type, torch.bfloat16, enabled=run.precision == "bf16")
    opt.optimizer.zero_grad(set_to_none=True)
    with autocast, team.step_rng(run.cfg.seed, step):
        loss = run.model.compute_loss(batch, generator=opt.generator, rows=team.rows(len(ids)))
    if loss.requires_grad:
        loss.backward()
    total = team.sum_gradients(run.model.parameters(), loss)
    opt.optimizer.step()
    opt.lr_scheduler.step()
    return total


def _epochs(
    run: _Run,
    opt: _Optimisation,
    team: parallel.Team,
    log: list[dict],
    start: _Start,
    progress: bool,
    stop: _Stop,
) -> None:
    """The epoch loop: steps, snapshots, per-epoch validation and log line, checkpoints (at
    epoch ends, and every ``checkpoint_every_steps`` inside an epoch), and the final EMA
    policy. ``start.so_far`` is the first epoch's part done before a mid-epoch checkpoint."""
    from tqdm.auto import tqdm

    cfg, model, out = run.cfg, run.model, run.out
    snapshots = set(cfg.snapshot_steps)
    train_s = sum(r.get("time_s", 0.0) for r in log)
    step, so_far = start.step, start.so_far

    def save_ema_policy(directory: Path, **extra) -> None:
        with ema_weights(opt.ema, model):
            model.save_pretrained(directory, extra={"task": run.task, "step": step, **extra})

    def checkpoint(epochs_done: int, mid_epoch: bool = False, **extra) -> None:
        save_checkpoint(
            out / "checkpoints",
            epoch=epochs_done,
            step=step,
            extra=extra,
            mid_epoch=mid_epoch,
            **_checkpoint_state(opt, model),
        )

    model.train()
    epochs_run = 0
    every = cfg.checkpoint_every_steps
    for epoch in range(start.epoch, cfg.epochs):
        if step >= opt.total_steps:
            break
        part, so_far = so_far, _EpochSoFar()
        t0 = time.perf_counter() - part.time_s
        order = _epoch_order(len(run.train_data), cfg.seed, epoch)
        bar = tqdm(
            range(part.batches, opt.steps_per_epoch),
            desc=f"epoch {epoch + 1}/{cfg.epochs}",
            disable=not progress,
        )
        losses, samples = part.losses, part.samples
        for b in bar:
            ids = order[b * cfg.batch_size : (b + 1) * cfg.batch_size]
            losses.append(_step(run, opt, team, ids, step))
            opt.ema.step(model.parameters())
            step += 1
            samples += len(ids)
            bar.set_postfix(loss=f"{losses[-1]:.4f}")
            if step in snapshots:
                elapsed = train_s + time.perf_counter() - t0
                save_ema_policy(snapshot_dir(out, step), epoch=epoch + 1, train_s=elapsed)
            if step >= opt.total_steps or b + 1 == opt.steps_per_epoch:
                break  # the epoch's end checkpoints below
            stopping = stop.steps is not None and step >= stop.steps
            if stopping or (every is not None and step % every == 0):
                seconds = time.perf_counter() - t0
                now = _EpochSoFar(b + 1, losses, samples, seconds)
                checkpoint(epoch, mid_epoch=True, epoch_so_far=vars(now))
            if stopping:
                bar.close()
                return
        bar.close()
        train_time = time.perf_counter() - t0
        train_s += train_time
        with ema_weights(opt.ema, model):
            val_loss = _validation_loss(
                model, run.val_data, run.val_ids, cfg.batch_size, cfg.seed, run.device
            )
        record = {
            "epoch": epoch + 1,
            "step": step,
            "train_loss": float(np.mean(losses)),
            "val_loss": val_loss,
            "lr": float(opt.lr_scheduler.get_last_lr()[0]),
            "ema_decay": float(opt.ema.cur_decay_value or 0.0),
            "time_s": train_time,
            "samples_per_s": samples / train_time if train_time > 0 else None,
        }
        append_jsonl(out / "train_log.jsonl", record)
        log.append(record)
        epochs_run += 1
        done = epoch + 1 == cfg.epochs or step >= opt.total_steps
        stopping = (stop.epochs is not None and epochs_run >= stop.epochs) or (
            stop.steps is not None and step >= stop.steps
        )
        if done:
            save_ema_policy(out / "policy", epoch=epoch + 1, train_s=train_s)
        if done or stopping or (epoch + 1) % cfg.checkpoint_every == 0:
            checkpoint(epoch + 1, finished=done)
            plot_losses(log, out / "loss_curve.png", run.title)
        if done or stopping:
            break
