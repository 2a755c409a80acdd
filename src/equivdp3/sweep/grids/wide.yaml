# Beyond the paper: Task 2 with wide box poses (pick_place_wide: 6 x 11 cm and +-40 deg,
# against the paper's 2.5 x 3 cm and +-15 deg). Measured (docs/results/wide-task2): still
# largely solvable without the cloud, as the squeeze grasp centres the box. EquivDP3, the blind control and PointNet at budget 10 (in that order: the
# sweep runs cells as listed), trained with the cpu recipe (docs/learning.md) cut to 2000
# gradient steps (on Task 2 EquivDP3 had flattened by 750), each evaluated on 50 seeded
# episodes per condition; the EMA policy at 1000 steps is also evaluated in distribution.
name: wide
preset: cpu
tasks:
  pick_place_wide:
    dataset: data/pick_place_wide.zarr   # relative to --data-root (default: the current directory)
    generate: {recipe: pick_place_wide, n: 60, sources: data/sources/pick_place_wide.zarr, workers: 2}
encoders: [equivdp3, blind, pointnet]
budgets: [10]
seeds: [42]
conditions: [id, ood, camera]
episodes: 50
eval_seed: 0
runner: sync
eval_workers: 1
experts: true
device: cpu
train:
  max_steps: 2000
  batch_size: 16
  lr: 0.001
  warmup_steps: 100
curve_steps: [1000]
curve_conditions: [id]
# does the planner look? each final policy also evaluated with its cloud zeroed and swapped
# for another scene's (eval --probe), 50 ID episodes each
probes: [zero, swap]
probe_conditions: [id]
