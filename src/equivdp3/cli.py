"""The ``equivdp3`` command line. Thin: each command parses options and calls one library
function. Heavy imports (torch, mujoco, diffusers, ray) happen inside commands, so
``equivdp3 --help`` stays instant."""

from __future__ import annotations

from enum import StrEnum
from pathlib import Path  # noqa: F401  (used by commands' annotations)
from typing import Annotated

import typer

app = typer.Typer(
    name="equivdp3",
    help="EquivDP3: SIM(3)-invariant point-cloud diffusion planning for the Unitree G1 in MuJoCo.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)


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
    trials: Annotated[int, typer.Option(help="Random transforms per encoder and group.")] = 100,
    points: Annotated[int, typer.Option(help="Points per cloud.")] = 1024,
    seed: Annotated[int, typer.Option(help="Seed for clouds, transforms and encoder weights.")] = 0,
    device: Annotated[str, typer.Option(help="torch device, e.g. cpu or cuda.")] = "cpu",
    format: Annotated[
        TableFormat, typer.Option("--format", help="Output format.")
    ] = TableFormat.md,
) -> None:
    """Reproduce the paper's invariance table: mean ||f(gP) - f(P)|| / ||f(P)||."""
    from equivdp3.encoders.invariance import format_results, run_invariance_check

    results = run_invariance_check(trials=trials, num_points=points, seed=seed, device=device)
    typer.echo(format_results(results, format.value))


if __name__ == "__main__":  # pragma: no cover
    app()
