"""The ``equivdp3`` command line. Thin: each command parses options and calls one library
function. Heavy imports (torch, mujoco, diffusers, ray) happen inside commands, so
``equivdp3 --help`` stays instant."""

from __future__ import annotations

import os
from enum import StrEnum
from pathlib import Path  # noqa: F401  (used by commands' annotations)
from typing import Annotated

import typer

from equivdp3.spec import TASKS
from equivdp3.sweep.grid import BUILTIN_GRIDS

TASK_HELP = "Task: " + ", ".join(TASKS) + "."
app = typer.Typer(
    name="equivdp3",
    help="EquivDP3: SIM(3)-invariant point-cloud diffusion planning for the Unitree G1 in MuJoCo.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)


def run() -> None:
    """The console entry point. The package's named errors (bad input, damaged files, locks,
    mismatches) print as one line on stderr with exit status 2; EQUIVDP3_TRACEBACK=1 shows
    the traceback instead. Anything else is a bug and keeps its traceback."""
    try:
        app()
    except Exception as err:
        if not type(err).__module__.startswith("equivdp3.") or os.environ.get("EQUIVDP3_TRACEBACK"):
            raise
        typer.echo(f"error: {type(err).__name__}: {err}", err=True)
        raise SystemExit(2) from None


def _version(value: bool) -> None:
    if value:
        from equivdp3 import __version__

        typer.echo(f"equivdp3 {__version__}")
        raise typer.Exit()


@app.callback()
def main(
    version: Annotated[
        bool,
        typer.Option(
            "--version", callback=_version, is_eager=True, help="Print the version and exit."
        ),
    ] = False,
) -> None:
    """EquivDP3 command line."""


class TableFormat(StrEnum):
    md = "md"
    json = "json"


@app.command("encoders")
def encoders_cmd() -> None:
    """List the encoders: parameters, latent width, invariances by construction."""
    from equivdp3.encoders.invariance import encoder_table

    typer.echo(encoder_table())


@app.command("check-invariance")
def check_invariance_cmd(
    trials: Annotated[
        int, typer.Option(min=1, help="Random transforms per encoder and group.")
    ] = 100,
    points: Annotated[int, typer.Option(min=1, help="Points per cloud.")] = 1024,
    seed: Annotated[int, typer.Option(help="Seed for clouds, transforms and encoder weights.")] = 0,
    device: Annotated[str, typer.Option(help="torch device, e.g. cpu or cuda.")] = "cpu",
    format: Annotated[
        TableFormat, typer.Option("--format", help="Output format.")
    ] = TableFormat.md,
    out: Annotated[
        str | None,
        typer.Option(
            help="Also write the stamped results as JSON here (RUNS/invariance.json puts "
            "them in RUNS' report, beside the paper's Table I)."
        ),
    ] = None,
    all_encoders: Annotated[
        bool,
        typer.Option(
            help="Add DGCNN, PCT and the beyond-the-paper EquivDP3 variants (several times the cost)."
        ),
    ] = False,
) -> None:
    """Reproduce the paper's invariance table: mean ||f(gP) - f(P)|| / ||f(P)||."""
    import shlex

    from equivdp3.encoders.invariance import (
        ALL_ROWS,
        DEFAULT_ROWS,
        format_results,
        run_invariance_check,
        save_results,
    )

    rows = ALL_ROWS if all_encoders else DEFAULT_ROWS
    results = run_invariance_check(
        trials=trials, num_points=points, seed=seed, device=device, rows=rows
    )
    if out is not None:
        command = (
            f"equivdp3 check-invariance --trials {trials} --points {points} --seed {seed} "
            f"--device {device}{' --all-encoders' if all_encoders else ''} "
            f"--out {shlex.quote(str(out))}"
        )
        save_results(results, out, command)
    typer.echo(format_results(results, format.value))


@app.command("eval")
def eval_cmd(
    policy: Annotated[
        str, typer.Option(help="`expert`, a run directory from `train`, or its policy/ subdir.")
    ],
    condition: Annotated[str, typer.Option(help="id, ood or camera.")] = "id",
    task: Annotated[
        str | None, typer.Option(help="pick_place or loco_manip (a run dir names its own).")
    ] = None,
    episodes: Annotated[int, typer.Option(help="Episodes 0..N-1 to evaluate.")] = 100,
    seed: Annotated[int, typer.Option(help="Evaluation seed; episode i uses its own child.")] = 0,
    out: Annotated[
        str | None, typer.Option(help="Output folder (default <run>/eval/<condition>/).")
    ] = None,
    runner: Annotated[str, typer.Option(help="sync or threaded.")] = "sync",
    workers: Annotated[int, typer.Option(help="Episodes in parallel processes.")] = 1,
    video: Annotated[int, typer.Option(help="Record videos of the first K episodes.")] = 0,
    device: Annotated[str, typer.Option(help="torch device for the planner.")] = "cpu",
    precision: Annotated[
        str,
        typer.Option(
            help="Planner inference path: fp32, bf16, int8 or auto (the fastest, timed once "
            "per machine, for U-Nets of 20M+ parameters)."
        ),
    ] = "auto",
    max_steps: Annotated[
        int | None, typer.Option(help="Cap episodes below the task limit (smoke runs).")
    ] = None,
    progress: Annotated[bool, typer.Option(help="Show a progress bar.")] = True,
    allow_mixed_precision: Annotated[
        bool,
        typer.Option(help="Resume a log written with another precision or device anyway."),
    ] = False,
    probe: Annotated[
        str,
        typer.Option(
            help="Perception probe: none, or feed the planner a doctored cloud: zero, freeze "
            "(the first frame), swap (another scene, the robot as it is), shuffle (another "
            "scene at every call). Logged under <run>/probes/<probe>/eval/<condition>/."
        ),
    ] = "none",
) -> None:
    """Evaluate a policy on seeded episodes (resumable): episodes.jsonl + eval_info.json."""
    from equivdp3.eval import EvalConfig, evaluate

    cfg = EvalConfig(
        policy=policy,
        condition=condition,
        task=task,
        episodes=episodes,
        seed=seed,
        out=out,
        runner=runner,
        workers=workers,
        video=video,
        device=device,
        precision=precision,
        max_steps=max_steps,
        progress=progress,
        allow_mixed_precision=allow_mixed_precision,
        probe=probe,
    )
    agg = evaluate(cfg)["aggregated"]
    lo, hi = agg["success_ci95"]
    typer.echo(
        f"success {agg['pc_success']:.1f}% ({agg['n_success']}/{agg['n_episodes']}, "
        f"95% Wilson [{100 * lo:.1f}, {100 * hi:.1f}])"
    )


@app.command("sweep")
def sweep_cmd(
    grid: Annotated[str, typer.Option(help=", ".join(BUILTIN_GRIDS) + ", or a grid YAML file.")],
    out: Annotated[str, typer.Option(help="Sweep folder: runs/ and sweep/ land here.")],
    launcher: Annotated[str, typer.Option(help="local, ray or slurm.")] = "local",
    dry_run: Annotated[bool, typer.Option(help="Print the job plan; run nothing.")] = False,
    status: Annotated[
        bool, typer.Option(help="Print done/running/failed counts; run nothing.")
    ] = False,
    data_root: Annotated[
        str | None, typer.Option(help="Base of relative dataset paths (default: cwd).")
    ] = None,
    jobs: Annotated[int, typer.Option(help="local: chains at once.")] = 1,
    address: Annotated[str | None, typer.Option(help="ray: cluster address (e.g. auto).")] = None,
    cpus: Annotated[float, typer.Option(help="ray/slurm: CPUs per chain.")] = 1.0,
    gpus: Annotated[float, typer.Option(help="ray/slurm: GPUs per chain.")] = 0.0,
    partition: Annotated[str | None, typer.Option(help="slurm: partition.")] = None,
    time_min: Annotated[int, typer.Option("--time", help="slurm: minutes per array task.")] = 1440,
    array_parallelism: Annotated[int, typer.Option(help="slurm: array tasks at once.")] = 64,
    slurm_cluster: Annotated[
        str, typer.Option(help="slurm: submitit cluster (slurm, local or debug).")
    ] = "slurm",
    wait: Annotated[bool, typer.Option(help="slurm: wait for the array to finish.")] = False,
    device: Annotated[
        str | None, typer.Option(help="torch device for train and eval (default: the grid's).")
    ] = None,
) -> None:
    """Run a grid (train cells, then their evaluations) on a launcher; idempotent."""
    from equivdp3.sweep.command import sweep_main

    code = sweep_main(
        grid=grid,
        out=out,
        launcher=launcher,
        dry_run=dry_run,
        status=status,
        data_root=data_root,
        options=dict(
            jobs=jobs,
            address=address,
            cpus=cpus,
            gpus=gpus,
            partition=partition,
            time_min=time_min,
            array_parallelism=array_parallelism,
            slurm_cluster=slurm_cluster,
            wait=wait,
        ),
        echo=typer.echo,
        device=device,
    )
    raise typer.Exit(code)


@app.command("report")
def report_cmd(
    runs: Annotated[str, typer.Option(help="Tree of run directories (eval/*/episodes.jsonl).")],
    out: Annotated[str, typer.Option(help="Folder for report.md, tables/, figures/.")],
    strict: Annotated[
        bool, typer.Option(help="Fail on a malformed run instead of skipping it.")
    ] = False,
    figures: Annotated[bool, typer.Option(help="Draw the PNG/PDF figures.")] = True,
    match_tolerance: Annotated[
        float, typer.Option(help="Points within which success counts as matched.")
    ] = 5.0,
    allow_mixed_sim: Annotated[
        bool, typer.Option(help="Report logs of several simulation versions, marked.")
    ] = False,
) -> None:
    """Rebuild tables, figures and the paper comparison from per-episode logs only."""
    from equivdp3.analysis.report import build_report

    path = build_report(
        runs,
        out,
        strict=strict,
        figures=figures,
        match_tolerance=match_tolerance,
        allow_mixed_sim=allow_mixed_sim,
    )
    typer.echo(str(path))


@app.command("render")
def render_cmd(
    out: Annotated[str, typer.Option(help="Folder for the MP4, the cloud PNG and a JSON summary.")],
    task: Annotated[
        str | None, typer.Option(help=TASK_HELP + " Default: the run's (expert: pick_place).")
    ] = None,
    policy: Annotated[
        str, typer.Option(help="`expert`, a saved planner directory, or a run directory.")
    ] = "expert",
    seed: Annotated[int, typer.Option(help="Episode seed (scene and planner noise).")] = 0,
    condition: Annotated[str, typer.Option(help="id, ood or camera.")] = "id",
    runner: Annotated[str, typer.Option(help="sync or threaded.")] = "sync",
    max_steps: Annotated[
        int | None, typer.Option(help="Cap the episode below the task limit.")
    ] = None,
    stride: Annotated[int, typer.Option(help="Render every k-th control step (2: 25 fps).")] = 2,
    device: Annotated[str, typer.Option(help="torch device for a planner.")] = "cpu",
) -> None:
    """Render one episode headless (EGL, else OSMesa) to MP4, plus the clouds the policy saw."""
    from equivdp3.eval.render import render_episode  # picks MUJOCO_GL before mujoco loads

    result = render_episode(
        task or ("pick_place" if policy == "expert" else None),
        policy,
        seed,
        out,
        condition=condition,
        runner=runner,
        max_steps=max_steps,
        stride=stride,
        device=device,
    )
    verdict = "success" if result.success else f"failure ({result.failure_reason})"
    typer.echo(f"{verdict} after {result.length} steps\n{result.video}\n{result.clouds}")


@app.command("expert-rate")
def expert_rate_cmd(
    task: Annotated[str, typer.Option(help=TASK_HELP)] = "pick_place",
    condition: Annotated[str, typer.Option(help="Condition: id, ood or camera.")] = "id",
    episodes: Annotated[int, typer.Option(help="Number of seeded episodes.")] = 100,
    seed: Annotated[int, typer.Option(help="First seed; episodes use seed, seed+1, ...")] = 0,
    ik: Annotated[
        str, typer.Option(help="IK backend: pink, or direct (same QP, faster).")
    ] = "pink",
    json_out: Annotated[
        Path | None,
        typer.Option("--json", help="Also write the tallies with the run's stamp here (atomic)."),
    ] = None,
) -> None:
    """Run the scripted expert over seeded episodes; print success rate, failure reasons and
    the real-time factor (clouds at the planner rate)."""
    import shlex

    from equivdp3.experts.rate import expert_rate
    from equivdp3.io import atomic_write_json
    from equivdp3.stamp import benchmark_record

    options = {} if ik == "pink" else {"ik": ik}  # pink is every task's default
    result = expert_rate(task, condition, range(seed, seed + episodes), **options)
    typer.echo("\n".join(result.lines()))
    if json_out is not None:
        command = (
            f"equivdp3 expert-rate --task {task} --condition {condition} --episodes {episodes} "
            f"--seed {seed} --ik {ik} --json {shlex.quote(str(json_out))}"
        )
        atomic_write_json(json_out, benchmark_record(result.to_dict(), command, task=task))


@app.command("record")
def record_cmd(
    out: Annotated[Path, typer.Option(help="Zarr store to create or extend (resumes).")],
    task: Annotated[str, typer.Option(help=TASK_HELP)] = "pick_place",
    condition: Annotated[str, typer.Option(help="Condition: id, ood or camera.")] = "id",
    episodes: Annotated[int, typer.Option(help="Successful episodes to record.")] = 5,
    seed: Annotated[int, typer.Option(help="First seed to try.")] = 0,
    max_attempts: Annotated[int, typer.Option(help="Seeds to try at most.")] = 200,
    keep_failures: Annotated[bool, typer.Option(help="Also record failed episodes.")] = False,
) -> None:
    """Record scripted-expert episodes (clouds, state, commands, MimicGen extras, subtask
    boundaries) into a DP3-layout zarr store."""
    from equivdp3 import experts

    summary = experts.record(
        task,
        out,
        episodes,
        condition=condition,
        seed=seed,
        max_attempts=max_attempts,
        keep_failures=keep_failures,
    )
    typer.echo("\n".join(summary.lines()))


@app.command("train")
def train_cmd(
    dataset: Annotated[str, typer.Option(help="DP3-layout zarr store (format 2 or 3).")],
    encoder: Annotated[str, typer.Option(help="Encoder name (see `equivdp3 encoders`).")],
    out: Annotated[str, typer.Option(help="The run directory itself.")],
    n_demo: Annotated[
        int | None, typer.Option(help="Budget: demos drawn from the 90% training split.")
    ] = None,
    preset: Annotated[str, typer.Option(help="paper or cpu (planner and optimiser).")] = "cpu",
    epochs: Annotated[int, typer.Option(help="Training epochs (the paper's unit).")] = 100,
    seed: Annotated[int, typer.Option(help="Seed for weights, noise and data order.")] = 42,
    device: Annotated[str, typer.Option(help="auto, cpu, cuda, cuda:1, ...")] = "auto",
    max_steps: Annotated[
        int | None, typer.Option(help="Optional cap on gradient steps (schedule follows it).")
    ] = None,
    threads: Annotated[int | None, typer.Option(help="torch CPU threads for the run.")] = None,
    set_: Annotated[
        list[str] | None,
        typer.Option(
            "--set",
            help="Override any field: policy.<field>=JSON or <train field>=JSON, repeatable, "
            "e.g. --set policy.down_dims=[64,128,256] --set batch_size=32.",
        ),
    ] = None,
    resume: Annotated[bool, typer.Option(help="Continue the run in --out.")] = False,
    force: Annotated[bool, typer.Option(help="Start over, replacing a run in --out.")] = False,
    progress: Annotated[bool, typer.Option(help="Show a progress bar per epoch.")] = True,
) -> None:
    """Train the DP3 planner by behaviour cloning (EMA, exact --resume): run dir + policy/."""
    from equivdp3.train import make_config, parse_overrides, train

    policy_overrides, overrides = parse_overrides(set_ or [])
    fields = dict(n_demo=n_demo, epochs=epochs, seed=seed, device=device, max_steps=max_steps)
    fields.update(num_threads=threads, **overrides)
    cfg = make_config(
        dataset,
        out,
        encoder=encoder,
        preset=preset,
        policy_overrides=policy_overrides,
        **fields,
    )
    run = train(cfg, resume=resume, force=force, progress=progress)
    typer.echo(f"policy: {run / 'policy'}")


@app.command("sensitivity")
def sensitivity_cmd(
    run: Annotated[str, typer.Option(help="A trained run directory (config, split, policy/).")],
    dataset: Annotated[
        str | None, typer.Option(help="Its dataset, where it moved (default: as trained).")
    ] = None,
    windows: Annotated[int, typer.Option(help="Observation windows measured.")] = 64,
    directions: Annotated[int, typer.Option(help="Random directions per window.")] = 4,
    epsilon: Annotated[float, typer.Option(help="Step in units of each dim's spread.")] = 0.1,
    seed: Annotated[int, typer.Option(help="Seed for windows, directions and noise.")] = 0,
    device: Annotated[str, typer.Option(help="cpu, cuda, ...")] = "cpu",
) -> None:
    """How far the planned chunk moves per typical change of the cloud latent vs of the state
    features, on the run's held-out observations: writes <run>/sensitivity.json."""
    from equivdp3.train.sensitivity import SensitivityConfig, run_sensitivity

    config = SensitivityConfig(windows=windows, directions=directions, epsilon=epsilon, seed=seed)
    r = run_sensitivity(run, config, dataset=dataset, device=device)

    def show(name):
        v = r[name]
        return "none (no cloud latent)" if v is None else f"{v:.4f} +- {r[name + '_se']:.4f}"

    typer.echo(f"{r['encoder']}: chunk change per unit of input spread, {r['episodes']} windows")
    typer.echo(f"  cloud latent   {show('cloud')}")
    typer.echo(f"  state features {show('state')}")
    if r["ratio"] is not None:
        typer.echo(f"  cloud / state  {r['ratio']:.3f}")


@app.command("generate")
def generate_cmd(
    sources: Annotated[Path, typer.Option(help="Source store (recorded expert episodes).")],
    out: Annotated[Path, typer.Option(help="Zarr store to write (DP3 layout).")],
    task: Annotated[str | None, typer.Option(help=TASK_HELP)] = None,
    n: Annotated[int | None, typer.Option(help="Successful episodes to generate.")] = None,
    recipe: Annotated[
        str | None,
        typer.Option(
            help="Dataset recipe, one per task (the paper's: pick_place, 360 episodes from 5 "
            "sources; loco_manip, 200 from 1); sets task, n and --make-sources."
        ),
    ] = None,
    condition: Annotated[str, typer.Option(help="id, ood or camera.")] = "id",
    seed: Annotated[int, typer.Option(help="Seed: attempt a draws its seeds from (seed, a).")] = 0,
    workers: Annotated[int, typer.Option(help="Parallel worker processes.")] = 1,
    resume: Annotated[bool, typer.Option(help="Continue an interrupted --out.")] = False,
    make_sources: Annotated[
        int | None, typer.Option(help="Record this many expert sources into --sources first.")
    ] = None,
    source_seed: Annotated[int | None, typer.Option(help="First expert seed for sources.")] = None,
    max_attempts: Annotated[
        int | None, typer.Option(help="Attempt budget over the whole run (default 4 n + 20).")
    ] = None,
    noise: Annotated[float, typer.Option(help="Std of the wrist command noise.")] = 0.003,
    correction: Annotated[
        float,
        typer.Option(
            help="Corrective demonstrations: std (m) of a horizontal wrist offset per approach "
            "and carry, sent but not stored (0: none)."
        ),
    ] = 0.0,
    progress: Annotated[bool, typer.Option(help="Show a progress bar.")] = True,
) -> None:
    """MimicGen-style demonstrations: re-target annotated expert sources to new scenes,
    execute, keep the successes (resumable, identical for any --workers)."""
    from equivdp3.mimicgen.config import EpisodeConfig
    from equivdp3.mimicgen.generate import run_command

    report = run_command(
        sources=sources,
        out=out,
        task=task,
        n=n,
        recipe=recipe,
        make_sources=make_sources,
        source_seed=source_seed,
        condition=condition,
        seed=seed,
        workers=workers,
        resume=resume,
        max_attempts=max_attempts,
        episode=EpisodeConfig(noise=noise, correction=correction),
        progress=progress,
    )
    typer.echo(report.summary())
    if not report.complete:
        raise typer.Exit(code=1)


if __name__ == "__main__":  # pragma: no cover
    run()
