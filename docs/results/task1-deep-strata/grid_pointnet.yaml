# Beyond the paper: the PointNet cell of ../task1-deep-6000 (6000-step schedule, training
# seed 42) with its budget-10 subset drawn stratified by the box's start x (one demo from
# each tenth of the training split ordered by it; train.budget_strata), ID only, 50 seeded
# episodes (evaluation seed 0: the same scenes). ../task1-deep-seeds found no planner
# placing a box beyond 0.83 m, where the random subset holds one demo; this subset holds 4.
name: task1-deep-strata-pn
preset: cpu
tasks:
  loco_manip_deep:
    dataset: data/loco_manip_deep.zarr   # relative to --data-root (default: the current directory)
    generate: {recipe: loco_manip_deep, n: 40, sources: data/sources/loco_manip_deep.zarr, workers: 2}
encoders: [pointnet]
budgets: [10]
seeds: [42]
conditions: [id]
episodes: 50
eval_seed: 0
runner: sync
eval_workers: 2
experts: false
device: cpu
train:
  max_steps: 6000
  batch_size: 16
  lr: 0.001
  warmup_steps: 100
  budget_strata: scene.box_start.0
