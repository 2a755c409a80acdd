# Beyond the paper: grid_pointnet.yaml (PointNet on the budget-10 subset stratified over the box's
# start x and y) at training seed 43; the subset is the same (it depends on the split
# seed, 42). ID only, 50 seeded episodes (evaluation seed 0).
name: task1-deep-strata-xy-pn-seed43
preset: cpu
tasks:
  loco_manip_deep:
    dataset: data/loco_manip_deep.zarr   # relative to --data-root (default: the current directory)
    generate: {recipe: loco_manip_deep, n: 40, sources: data/sources/loco_manip_deep.zarr, workers: 2}
encoders: [pointnet]
budgets: [10]
seeds: [43]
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
  budget_strata: scene.box_start.0,scene.box_start.1
