"""Root attributes: what a store says its numbers mean."""

from __future__ import annotations

from equivdp3.data.schema import root_attrs


def test_a_stance_task_store_says_its_base_entries_are_a_goal():
    stance = root_attrs("loco_manip_stance", "id", "test", [])["frames"]["action"]
    velocity = root_attrs("loco_manip", "id", "test", [])["frames"]["action"]
    assert "pelvis goal" in stance and "pelvis goal" not in velocity
    assert stance.startswith(velocity)
