"""The paper's published numbers (the EquivDP3 paper), transcribed as data.

Used only to set our measured numbers beside the paper's; nothing here enters a computation of
our own results. Percentages; each main-table entry is (p, h) with h the 95% Wilson
half-width the paper prints.
"""

from __future__ import annotations

_ENCODERS = ("equivdp3", "pointnet", "pointnet_aug", "dgcnn", "pct")

# Table "main-results" (tab:main-results): per task and n_demo, for the five encoders in the
# order above, (ID p, ID h, OOD p, OOD h).
_MAIN_ROWS: dict[tuple[str, int], tuple[tuple[float, float, float, float], ...]] = {
    ("loco_manip", 5): (
        (79.00, 7.91, 47.00, 9.60),
        (43.00, 9.53, 49.00, 9.61),
        (73.00, 8.58, 40.00, 9.43),
        (17.00, 7.33, 20.00, 7.77),
        (4.00, 4.14, 2.00, 3.23),
    ),
    ("loco_manip", 10): (
        (89.00, 6.19, 60.00, 9.43),
        (53.00, 9.60, 37.50, 6.65),
        (81.00, 7.63, 59.00, 9.47),
        (4.00, 4.14, 12.00, 6.41),
        (89.00, 6.19, 66.00, 9.13),
    ),
    ("loco_manip", 50): (
        (97.00, 3.71, 65.00, 9.19),
        (94.00, 4.85, 61.50, 6.68),
        (98.00, 3.23, 78.00, 8.03),
        (94.00, 4.85, 64.00, 9.25),
        (75.00, 5.96, 46.00, 9.59),
    ),
    ("loco_manip", 100): (
        (98.00, 3.23, 86.00, 6.81),
        (97.00, 3.71, 70.00, 6.30),
        (99.00, 2.64, 84.00, 7.16),
        (100.00, 1.85, 71.00, 8.76),
        (100.00, 1.85, 78.00, 8.03),
    ),
    ("pick_place", 5): (
        (60.00, 9.43, 27.00, 8.58),
        (10.00, 4.19, 17.00, 7.33),
        (34.00, 6.51, 21.00, 7.91),
        (85.00, 6.99, 66.00, 9.13),
        (42.33, 5.56, 16.67, 5.95),
    ),
    ("pick_place", 10): (
        (99.00, 1.65, 76.00, 8.27),
        (81.00, 7.63, 49.00, 9.61),
        (82.00, 7.48, 29.00, 8.76),
        (62.00, 9.35, 40.00, 9.43),
        (52.67, 7.89, 43.33, 7.83),
    ),
    ("pick_place", 50): (
        (90.00, 5.96, 58.00, 9.50),
        (92.00, 5.44, 67.00, 9.07),
        (89.00, 6.19, 64.00, 9.25),
        (95.00, 4.51, 59.00, 9.47),
        (78.67, 6.51, 58.67, 7.78),
    ),
    ("pick_place", 100): (
        (96.00, 4.14, 71.00, 8.76),
        (100.00, 1.85, 68.00, 9.00),
        (98.00, 3.23, 72.00, 8.67),
        (99.00, 1.65, 67.50, 6.44),
        (92.00, 4.41, 66.33, 5.32),
    ),
}

#: {(task, encoder, n_demo, condition): (p, h)} from Table main-results.
MAIN_RESULTS: dict[tuple[str, str, int, str], tuple[float, float]] = {
    (task, enc, n, cond): (row[2 * i], row[2 * i + 1])
    for (task, n), rows in _MAIN_ROWS.items()
    for enc, row in zip(_ENCODERS, rows, strict=True)
    for i, cond in enumerate(("id", "ood"))
}

#: Episodes per main-table cell, as the caption states: 63 x 100, 6 x 150, 9 x 200, 2 x 300.
MAIN_RESULTS_EPISODE_COUNTS: dict[int, int] = {100: 63, 150: 6, 200: 9, 300: 2}

# The regime table after Table main-results (and docs/reference.md, "Paper headline numbers"):
# unweighted mean of each encoder's 8 cells (2 tasks x ID/OOD x 2 budgets).
LOW_DATA_AGGREGATE: dict[str, float] = {
    "equivdp3": 67.1,
    "pointnet_aug": 52.4,
    "pointnet": 42.4,
    "pct": 39.5,
    "dgcnn": 38.2,
}
HIGH_DATA_AGGREGATE: dict[str, float] = {
    "equivdp3": 82.6,
    "pointnet_aug": 85.2,
    "pointnet": 81.2,
    "pct": 74.3,
    "dgcnn": 81.2,
}

# Table "blind" (tab:blind): Task 2, proprioception-only control vs EquivDP3, 100 episodes
# each; bold (Fisher p < 0.05) gaps at ID n = 5, 10 and OOD n = 10. Text: ID p < 1e-4 at
# n = 5 and 10, p = 0.81 at 50, p = 0.75 at 100; OOD n = 10 p = 0.046.
BLIND_TASK2: dict[tuple[str, int], float] = {
    ("id", 5): 31.0,
    ("id", 10): 78.0,
    ("id", 50): 92.0,
    ("id", 100): 94.0,
    ("ood", 5): 21.0,
    ("ood", 10): 62.0,
    ("ood", 50): 65.0,
    ("ood", 100): 64.0,
}
BLIND_SIGNIFICANT_TASK2: dict[tuple[str, int], bool] = {
    ("id", 5): True,
    ("id", 10): True,
    ("id", 50): False,
    ("id", 100): False,
    ("ood", 5): False,
    ("ood", 10): True,
    ("ood", 50): False,
    ("ood", 100): False,
}

# Table "subgoals" (tab:subgoals): Task 1, ID, {encoder: {n_demo: (SG1, SG2, SG3, SG4)}}.
SUBGOALS_TASK1_ID: dict[str, dict[int, tuple[float, float, float, float]]] = {
    "equivdp3": {5: (100, 90, 87, 79), 10: (100, 98, 97, 89)},
    "pointnet": {5: (100, 32, 27, 43), 10: (100, 79, 53, 53)},
    "pointnet_aug": {5: (100, 77, 76, 73), 10: (100, 99, 98, 81)},
    "dgcnn": {5: (100, 42, 29, 17), 10: (100, 100, 100, 4)},
    "pct": {5: (100, 18, 17, 4), 10: (100, 99, 96, 89)},
}

# Section "Computational Cost" and Fig. latency: median per-chunk latency (GPU, single-env
# runs), budget 160 ms; EquivDP3 costs 0.8 ms more than PointNet.
LATENCY_MS: dict[str, float] = {
    "equivdp3": 52.2,
    "pointnet": 51.4,
    "pointnet_aug": 51.4,
    "dgcnn": 53.1,
    "pct": 75.0,
}
LATENCY_OVERHEAD_MS = 0.8

# Same section: Task 1, n = 100, ID (97-100% success), mean episode length 891-963 steps,
# EquivDP3 953. The paper did not log episode length conditioned on success.
MATCHED_LENGTH_RANGE_TASK1_N100_ID: tuple[int, int] = (891, 963)

# Section "Out-of-Distribution Robustness": Task 1, n = 100, ID -> OOD drop (points).
OOD_DROP_TASK1_N100: dict[str, float] = {
    "equivdp3": 12.0,
    "pointnet_aug": 15.0,
    "pct": 22.0,
    "pointnet": 27.0,
    "dgcnn": 29.0,
}

# Table I (empirical invariance check): mean relative latent error ||f(gP) - f(P)|| / ||f(P)||
# per group (rotation, translation, scale), keyed by (encoder, LayerNorm on). The last row is
# EquivDP3 with its LayerNorms disabled: scale invariance goes, R and t stay.
INVARIANCE_TABLE_I: dict[tuple[str, bool], tuple[float, float, float]] = {
    ("equivdp3", True): (3.9e-7, 2.7e-7, 3.8e-7),
    ("pointnet", True): (2.3e-1, 5.3e-1, 1.5e-1),
    ("equivdp3", False): (4.1e-7, 6.0e-7, 5.2),
}
