"""Task and condition names live in spec; every registry keyed by task covers all of them."""

import pytest

from equivdp3 import spec


def test_every_layer_validates_against_the_one_list_of_names():
    from equivdp3.eval import config as eval_config
    from equivdp3.mimicgen import config as mimicgen_config
    from equivdp3.sim import conditions
    from equivdp3.sweep import grid

    for module in (eval_config, mimicgen_config, grid):
        assert module.TASKS is spec.TASKS
    for module in (eval_config, mimicgen_config, grid, conditions):
        assert module.CONDITIONS is spec.CONDITIONS
    assert set(spec.PAPER_TASKS) < set(spec.TASKS)


def test_every_task_has_an_env_an_expert_subtasks_and_labels():
    pytest.importorskip("mujoco")
    from equivdp3.analysis import labels
    from equivdp3.experts import EXPERTS
    from equivdp3.mimicgen.annotation import SUBTASKS
    from equivdp3.mimicgen.recipes import RECIPES
    from equivdp3.sim.tasks import FACTORIES, task_factory

    for registry in (FACTORIES, EXPERTS, SUBTASKS, labels.TASK_LABELS, labels.SUBGOALS):
        assert set(registry) == set(spec.TASKS), registry
    assert {r.task for r in RECIPES.values()} == set(spec.TASKS)
    for task in spec.TASKS:
        assert callable(task_factory(task))
