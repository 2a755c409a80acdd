import json
import re

import pytest

from equivdp3.io import CorruptLog, append_jsonl, atomic_write_json, read_jsonl


def test_atomic_json_roundtrip(tmp_path):
    p = tmp_path / "a" / "x.json"
    atomic_write_json(p, {"b": 1})
    assert json.loads(p.read_text()) == {"b": 1}
    assert [q.name for q in p.parent.iterdir()] == ["x.json"]


@pytest.mark.fault("files", "torn log", "resumed")
def test_jsonl_torn_tail_is_dropped_and_repaired(tmp_path):
    p = tmp_path / "e.jsonl"
    append_jsonl(p, {"i": 0})
    with open(p, "a") as f:
        f.write('{"i": 1, "trunc')  # a crash mid-append
    assert read_jsonl(p) == [{"i": 0}]
    append_jsonl(p, {"i": 2})
    assert read_jsonl(p) == [{"i": 0}, {"i": 2}]


@pytest.mark.fault("files", "damaged log", "named error")
def test_jsonl_torn_middle_is_an_error(tmp_path):
    p = tmp_path / "e.jsonl"
    p.write_text('{"i": 0}\n{"bad\n{"i": 2}\n')
    with pytest.raises(CorruptLog, match=re.escape(f"{p}: line 2 ")):
        read_jsonl(p)
