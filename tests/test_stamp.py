"""The stamp on every result: code commit, simulation hash, machine, packages."""

from __future__ import annotations

import json

import pytest

from equivdp3 import stamp as stamp_mod


def test_stamp_names_code_simulation_machine_and_packages():
    s = stamp_mod.stamp(precision="fp32", threads=1, device=None)
    assert s["code"]["version"] and s["sim"].startswith("sha256:")
    assert s["machine"]["cpu"] and isinstance(s["machine"]["flags"], list)
    assert s["packages"]["numpy"] and s["precision"] == "fp32" and "device" not in s
    if s["code"]["commit"] is not None:  # a git checkout
        assert len(s["code"]["commit"]) == 40 and isinstance(s["code"]["dirty"], bool)


def test_sim_hash_follows_the_simulation_sources(tmp_path, monkeypatch):
    for name in stamp_mod.SIM_DEFINITION:
        (tmp_path / name).mkdir()
        (tmp_path / name / "a.py").write_text(f"# {name}\n")
    (tmp_path / "analysis").mkdir()
    monkeypatch.setattr(stamp_mod, "PACKAGE", tmp_path)
    stamp_mod.sim_hash.cache_clear()
    try:
        before = stamp_mod.sim_hash()
        (tmp_path / "analysis" / "b.py").write_text("x = 1\n")  # not the simulation
        stamp_mod.sim_hash.cache_clear()
        assert stamp_mod.sim_hash() == before
        (tmp_path / "sim" / "a.py").write_text('"""A reworded docstring."""\n\n# sim\n')
        stamp_mod.sim_hash.cache_clear()
        assert stamp_mod.sim_hash() == before  # no code changed
        (tmp_path / "sim" / "a.py").write_text("FRICTION = 0.8\n")
        stamp_mod.sim_hash.cache_clear()
        assert stamp_mod.sim_hash() != before
    finally:
        stamp_mod.sim_hash.cache_clear()


def test_definition_tokens_keep_code_and_drop_what_does_not_run():
    plain = "def f(x):\n    return x + 1\n"
    documented = 'def f(x):\n    """Why."""\n    # how\n\n    return x + 1  # the step\n'
    assert stamp_mod.definition_tokens(plain) == stamp_mod.definition_tokens(documented)
    assert stamp_mod.definition_tokens(plain) != stamp_mod.definition_tokens(
        plain.replace("1", "2")
    )
    one_line = 'def f(x): """Why."""; return x + 1\n'  # the code beside a docstring stays
    assert b"return" in stamp_mod.definition_tokens(one_line)
    # a name no simulation reads may change; the others may not
    spec = 'TASKS = ("a",)\nENCODERS = ("e",)\n'
    more_encoders = spec.replace('("e",)', '("e", "f")')
    skip = stamp_mod.NOT_SIMULATION
    assert stamp_mod.definition_tokens(spec, skip) == stamp_mod.definition_tokens(
        more_encoders, skip
    )
    more_tasks = spec.replace('("a",)', '("a", "b")')
    assert stamp_mod.definition_tokens(spec, skip) != stamp_mod.definition_tokens(more_tasks, skip)
    # an f-string is one token whatever the Python version tokenizes it into
    assert b'STRING f"a{b!r:>3}c"' in stamp_mod.definition_tokens('x = f"a{b!r:>3}c"\n')


def test_the_names_spec_py_keeps_out_of_the_simulation_hash_exist():
    from equivdp3 import spec

    assert all(hasattr(spec, name) for name in stamp_mod.NOT_SIMULATION)


def test_an_episode_log_of_another_simulation_is_not_resumed(tmp_path):
    from equivdp3.eval import RecordMismatch
    from equivdp3.eval.log import EpisodeLog, LogIdentity

    log = tmp_path / "episodes.jsonl"
    log.write_text("")
    (tmp_path / "log_spec.json").write_text(json.dumps({"max_steps": None, "sim": "sha256:0"}))
    with pytest.raises(RecordMismatch, match="simulation version"):
        EpisodeLog(log, LogIdentity("pick_place", "id", "p", 0)).load()


def test_a_benchmark_record_carries_its_command_and_stamp(monkeypatch):
    monkeypatch.setattr("sys.argv", ["benchmarks/sim.py", "--task", "loco_manip"])
    record = stamp_mod.benchmark_record({"rtf": 12.4}, threads=1)
    assert record["command"] == "python benchmarks/sim.py --task loco_manip"
    assert record["results"] == {"rtf": 12.4} and record["stamp"]["threads"] == 1
    assert record["stamp"]["sim"] == stamp_mod.sim_hash()


SPEC = """
from dataclasses import dataclass


@dataclass(frozen=True)
class TaskSpec:
    name: str
    env: str
    expert: str


def _variant(name):
    return TaskSpec(name, f"equivdp3.sim.tasks.{name}:make", "equivdp3.experts.shared:Expert")


TASK_SPECS = {
    t.name: t
    for t in (
        TaskSpec("a", "equivdp3.sim.tasks.a:make", "equivdp3.experts.shared:Expert"),
        _variant("b"),
    )
}
"""


def _package(root):
    for name in stamp_mod.SIM_DEFINITION:
        if not name.endswith(".py"):
            (root / name).mkdir(parents=True)
    (root / "sim" / "tasks").mkdir()
    (root / "spec.py").write_text(SPEC)
    (root / "geometry.py").write_text("EPS = 1e-9\n")
    (root / "sim" / "env.py").write_text("DT = 0.02\n")
    (root / "sim" / "tasks" / "a.py").write_text("def make():\n    return 'a'\n")
    (root / "sim" / "tasks" / "b.py").write_text("def make():\n    return 'b'\n")
    (root / "experts" / "shared.py").write_text("class Expert:\n    pass\n")
    return root


def test_a_task_hash_is_untouched_by_other_tasks_and_follows_its_own(tmp_path):
    pkg = _package(tmp_path / "equivdp3")
    assert stamp_mod.task_modules(pkg / "spec.py") == {
        "a": {"sim/tasks/a.py", "experts/shared.py"},
        "b": {"sim/tasks/b.py", "experts/shared.py"},
    }
    a, b, whole = (stamp_mod.definition_hash(pkg, t) for t in ("a", "b", None))
    assert len({a, b, whole}) == 3
    # a new variant, in a module and a TaskSpec entry of its own, and an edit of another
    # task's module leave task a's hash as it was, not the whole simulation's
    spec = pkg / "spec.py"
    spec.write_text(spec.read_text().replace('_variant("b"),', '_variant("b"),\n_variant("c"),'))
    (pkg / "sim" / "tasks" / "c.py").write_text("def make():\n    return 'c'\n")
    (pkg / "sim" / "tasks" / "b.py").write_text("def make():\n    return 'B'\n")
    assert stamp_mod.definition_hash(pkg, "a") == a
    assert stamp_mod.definition_hash(pkg, None) != whole
    assert stamp_mod.definition_hash(pkg, "b") != b
    # its own module, a module shared with others and its own entry each change it
    for path, old, new in (
        (pkg / "sim" / "tasks" / "a.py", "'a'", "'A'"),
        (pkg / "experts" / "shared.py", "pass", "x = 1"),
        (pkg / "sim" / "env.py", "0.02", "0.01"),
        (spec, '"equivdp3.sim.tasks.a:make"', '"equivdp3.sim.tasks.a:make2"'),
    ):
        before = stamp_mod.definition_hash(pkg, "a")
        path.write_text(path.read_text().replace(old, new))
        assert stamp_mod.definition_hash(pkg, "a") != before, path
    with pytest.raises(KeyError, match="no task 'z'"):
        stamp_mod.definition_hash(pkg, "z")


def test_a_task_module_that_imports_another_tasks_keeps_it_in_its_hash(tmp_path):
    pkg = _package(tmp_path / "equivdp3")
    (pkg / "sim" / "tasks" / "a.py").write_text(
        "def make():\n    from equivdp3.sim.tasks.b import make as b\n    return b()\n"
    )
    before = stamp_mod.definition_hash(pkg, "a")
    (pkg / "sim" / "tasks" / "b.py").write_text("def make():\n    return 'B'\n")
    assert stamp_mod.definition_hash(pkg, "a") != before


def test_a_stamp_of_one_task_carries_that_tasks_hash():
    s = stamp_mod.stamp("pick_place", threads=1)
    assert s["sim_task"] == "pick_place" and s["sim"] == stamp_mod.sim_hash("pick_place")
    assert stamp_mod.sim_hash("pick_place") != stamp_mod.sim_hash("loco_manip")
    assert "sim_task" not in stamp_mod.stamp() and stamp_mod.stamp()["sim"] == stamp_mod.sim_hash()
    real_robot = stamp_mod.stamp("my_g1_recordings")  # a dataset of no simulated task
    assert "sim_task" not in real_robot and real_robot["sim"] == stamp_mod.sim_hash()


def test_an_episode_log_under_this_codes_whole_simulation_hash_is_resumed(tmp_path):
    from equivdp3.eval.log import EpisodeLog, LogIdentity

    log = tmp_path / "episodes.jsonl"
    log.write_text("")
    spec = {"max_steps": None, "sim": stamp_mod.sim_hash()}  # written before per-task hashes
    (tmp_path / "log_spec.json").write_text(json.dumps(spec))
    assert EpisodeLog(log, LogIdentity("pick_place", "id", "p", 0)).load() == {}
