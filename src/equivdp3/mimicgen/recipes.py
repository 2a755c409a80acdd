"""Dataset recipes: the paper's two generated datasets (Sec. IV, "Demonstrations").

    Task 1 (loco_manip): 200 episodes from 1 source demonstration
    Task 2 (pick_place): 360 episodes from 5 source demonstrations

A recipe is two steps, both resumable (``steps`` prints them):

    equivdp3 record --task pick_place --episodes 5 --out sources_pick_place.zarr
    equivdp3 generate --task pick_place --sources sources_pick_place.zarr --n 360 \
        --out pick_place.zarr --seed 0 --workers 2

or one: ``equivdp3 generate --recipe pick_place --sources ... --out ...`` (records the
sources first when the source store holds fewer than the recipe's count).
"""

from __future__ import annotations

from dataclasses import dataclass, field

from equivdp3.mimicgen.config import EpisodeConfig
from equivdp3.mimicgen.exceptions import MimicGenError
from equivdp3.spec import TASK_SPECS, TASKS


@dataclass(frozen=True)
class Recipe:
    """A generated dataset: ``n_episodes`` of ``task`` from ``n_sources`` expert sources."""

    name: str
    task: str
    n_sources: int
    n_episodes: int
    condition: str = "id"
    seed: int = 0
    source_seed: int = 0  # first expert seed tried for the sources
    episode: EpisodeConfig = field(default_factory=EpisodeConfig)

    def __post_init__(self) -> None:
        if self.task not in TASKS:
            raise MimicGenError(f"recipe {self.name}: task must be one of {TASKS}")
        if self.n_sources < 1 or self.n_episodes < 1:
            raise MimicGenError(f"recipe {self.name}: n_sources and n_episodes must be >= 1")

    def steps(self, sources: str, out: str, workers: int = 2) -> list[str]:
        """The two shell commands that build this dataset."""
        return [
            f"equivdp3 record --task {self.task} --condition {self.condition} "
            f"--episodes {self.n_sources} --seed {self.source_seed} --out {sources}",
            f"equivdp3 generate --task {self.task} --condition {self.condition} "
            f"--sources {sources} --n {self.n_episodes} --out {out} --seed {self.seed} "
            f"--workers {workers} --resume",
        ]


# one recipe per task, its sizes registered with the task (``spec.TASK_SPECS``)
RECIPES: dict[str, Recipe] = {
    name: Recipe(name, name, n_sources=t.sources, n_episodes=t.episodes)
    for name, t in TASK_SPECS.items()
}


def get_recipe(name: str) -> Recipe:
    if name not in RECIPES:
        raise MimicGenError(f"no recipe {name!r}; recipes: {sorted(RECIPES)}")
    return RECIPES[name]
