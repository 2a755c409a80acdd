"""Canonical names, display labels and orderings used by every table and figure.

The order of encoders follows the paper's main table, so rows and columns line up with it.
"""

from __future__ import annotations

from equivdp3.spec import (
    CLOUDLESS_ENCODERS,
    CONDITIONS,
    ENCODERS,
    TASK_SPECS,
    TASKS,
)

TASK_LABELS: dict[str, str] = {name: t.label for name, t in TASK_SPECS.items()}
TASK_TITLES: dict[str, str] = {name: t.title for name, t in TASK_SPECS.items()}

CONDITION_LABELS: dict[str, str] = {"id": "ID", "ood": "OOD", "camera": "Camera"}

BLIND = "blind"
EXPERT = "expert"


def is_sighted(encoder: str) -> bool:
    """A learned planner that sees the cloud (not a cloudless control, not the expert)."""
    return encoder not in (*CLOUDLESS_ENCODERS, EXPERT)


ENCODER_LABELS: dict[str, str] = {
    "equivdp3": "EquivDP3 (ours)",
    "equivdp3_chiral": "EquivDP3, chiral",
    "equivdp3_centroid": "EquivDP3 + centroid",
    "equivdp3_keypoints": "EquivDP3 + keypoints",
    "equivdp3_attention": "EquivDP3 + attention keypoints",
    "pointnet": "PointNet",
    "pointnet_aug": "PointNet+Aug",
    "dgcnn": "DGCNN",
    "pct": "PCT",
    "blind": "Blind",
    "proprio": "Proprio-only",
    "expert": "Expert (scripted)",
}

BUDGETS: tuple[int, ...] = (5, 10, 50, 100)
LOW_DATA: tuple[int, ...] = (5, 10)
HIGH_DATA: tuple[int, ...] = (50, 100)

SUBGOALS: dict[str, tuple[str, ...]] = {name: t.subgoals for name, t in TASK_SPECS.items()}
SUBGOAL_LABELS: dict[str, str] = {
    "sg1": "SG1",
    "sg2": "SG2",
    "sg3": "SG3",
    "sg4": "SG4",
    "pick": "pick",
    "place": "place",
}

#: 8 executed steps per chunk at 50 Hz: a planner call must return within 160 ms.
LATENCY_BUDGET_MS = 160.0


def _ordered(names, canonical: tuple[str, ...]) -> list[str]:
    """Known names in canonical order, then unknown ones alphabetically."""
    names = set(names)
    return [n for n in canonical if n in names] + sorted(names - set(canonical))


def order_encoders(names) -> list[str]:
    return _ordered(names, (*ENCODERS, EXPERT))


def order_tasks(names) -> list[str]:
    return _ordered(names, TASKS)


def order_conditions(names) -> list[str]:
    return _ordered(names, CONDITIONS)


def encoder_label(name: str) -> str:
    return ENCODER_LABELS.get(name, name)


def task_label(name: str) -> str:
    return TASK_LABELS.get(name, name)


def condition_label(name: str) -> str:
    return CONDITION_LABELS.get(name, name)


def budgets_order(values) -> list[int]:
    """Budgets ascending, ignoring None (experts have no budget)."""
    return sorted(v for v in values if v is not None)


def task_title(name: str) -> str:
    return TASK_TITLES.get(name, name)
