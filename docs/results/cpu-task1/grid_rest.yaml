# What grid.yaml leaves after its EquivDP3 and expert cells (README.md, "The rest"): the same
# Task 1 half of the built-in `cpu` grid (src/equivdp3/sweep/grids/cpu.yaml), for PointNet
# and the blind control: the cpu preset, budgets 10 and 5, one training seed, 50 seeded
# episodes per condition, the cpu recipe (docs/learning.md).
name: cpu-task1-rest
preset: cpu
tasks:
  loco_manip:
    dataset: data/loco_manip.zarr
    generate: {recipe: loco_manip, n: 40, sources: data/sources/loco_manip.zarr, workers: 2}
encoders: [pointnet, blind]
budgets: [10, 5]
seeds: [42]
conditions: [id, ood, camera]
episodes: 50
eval_seed: 0
runner: sync
eval_workers: 1
experts: false
device: cpu
train:
  max_steps: 3000
  batch_size: 16
  lr: 0.001
  warmup_steps: 100
