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
    from equivdp3 import experts
    from equivdp3.analysis import labels
    from equivdp3.experts import EXPERTS
    from equivdp3.mimicgen.annotation import SUBTASKS
    from equivdp3.mimicgen.recipes import RECIPES
    from equivdp3.sim.tasks import FACTORIES, task_factory

    for registry in (FACTORIES, EXPERTS, SUBTASKS, labels.TASK_LABELS, labels.SUBGOALS):
        assert set(registry) == set(spec.TASKS), registry
    assert {r.task for r in RECIPES.values()} == set(spec.TASKS)
    for name, task in spec.TASK_SPECS.items():
        env = task_factory(name)()
        assert env.task == name and env.SUBGOALS == task.subgoals
        assert type(experts.make(name, env)).__name__ == task.expert.split(":")[1]
        assert SUBTASKS[name] == SUBTASKS[task.family]


def test_the_planner_the_experts_and_the_probe_wrapper_are_policies(tiny_planner):
    pytest.importorskip("mujoco")
    from equivdp3 import experts, sim
    from equivdp3.eval.probes import ProbedPolicy

    env = sim.make("pick_place")
    planner = tiny_planner()
    for policy in (planner, experts.make("pick_place", env), ProbedPolicy(planner, "zero", env)):
        assert isinstance(policy, spec.Policy), type(policy)
    assert not isinstance(object(), spec.Policy)
