"""The loss-curve figure of a run (matplotlib, Agg backend: no display needed)."""

from __future__ import annotations

from pathlib import Path

from equivdp3.io import atomic_write


def plot_losses(log: list[dict], path: Path, title: str = "") -> None:
    """Training and validation loss per epoch, log scale."""
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    fig = Figure(figsize=(6, 4))
    ax = fig.subplots()
    epochs = [r["epoch"] for r in log]
    ax.plot(epochs, [r["train_loss"] for r in log], label="train")
    val = [(r["epoch"], r["val_loss"]) for r in log if r.get("val_loss") is not None]
    if val:
        ax.plot(*zip(*val, strict=True), label="validation (EMA)")
    ax.set_xlabel("epoch")
    ax.set_ylabel("x0 MSE (normalised)")
    if all(v > 0 for v in [r["train_loss"] for r in log]):
        ax.set_yscale("log")
    ax.set_title(title)
    ax.legend()
    fig.tight_layout()
    atomic_write(path, lambda p: fig.savefig(p, format="png", dpi=100))
