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
