"""The one small training every fault test runs (and kills, starves, damages)."""

from synthetic import TINY_PLANNER

TINY = TINY_PLANNER
FIELDS = dict(
    encoder="pointnet",
    preset="cpu",
    epochs=6,
    batch_size=8,
    warmup_steps=2,
    n_demo=6,
    checkpoint_every=1,
    checkpoint_every_steps=3,  # kills land inside mid-epoch checkpoints too
    deterministic=True,
    num_threads=1,
)
