# Beyond the paper: Task 1 deep at budget 10 with three times the cpu recipe's gradient
# steps (9000 of batch 16): the blind control (its budget-10 cells are in ../task1-deep),
# training seed 42, 50 seeded ID episodes; grid.yaml is the attention planner's (6000
# steps), grid_pointnet.yaml PointNet's (9000).
name: task1-deep-long-blind
preset: cpu
tasks:
  loco_manip_deep:
    dataset: data/loco_manip_deep.zarr   # relative to --data-root (default: the current directory)
    generate: {recipe: loco_manip_deep, n: 40, sources: data/sources/loco_manip_deep.zarr, workers: 2}
encoders: [blind]
budgets: [10]
seeds: [42]
conditions: [id]
episodes: 50
eval_seed: 0
runner: sync
eval_workers: 1
experts: false
device: cpu
train:
  max_steps: 9000
  batch_size: 16
  lr: 0.001
  warmup_steps: 100
