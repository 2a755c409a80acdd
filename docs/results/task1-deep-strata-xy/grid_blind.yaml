# Beyond the paper: the blind control of ../task1-deep-6000 (grid_blind.yaml) on the budget-10
# subset of grid.yaml (stratified over the box's start x and y), training seed 42, ID only,
# 50 seeded episodes: does covering the range let a planner that cannot see succeed?
name: task1-deep-strata-xy-blind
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
  max_steps: 6000
  batch_size: 16
  lr: 0.001
  warmup_steps: 100
  budget_strata: scene.box_start.0,scene.box_start.1
