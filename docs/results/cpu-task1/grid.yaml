# The Task 1 half of the built-in `cpu` grid (src/equivdp3/sweep/grids/cpu.yaml), run as its
# own sweep: the cpu preset, budgets 10 and 5 (10 first, so its cells finish first), EquivDP3,
# PointNet and the blind control, one training seed, 50 seeded episodes per condition.
# Training follows the cpu recipe (docs/learning.md): 3000 gradient steps of batch 16 at a
# learning rate of 1e-3 and 100 warm-up steps.
name: cpu-task1
preset: cpu
tasks:
  loco_manip:
    dataset: data/loco_manip.zarr
    generate: {recipe: loco_manip, n: 40, sources: data/sources/loco_manip.zarr, workers: 2}
encoders: [equivdp3, pointnet, blind]
budgets: [10, 5]
seeds: [42]
conditions: [id, ood, camera]
episodes: 50
eval_seed: 0
runner: sync
eval_workers: 1
experts: true
device: cpu
train:
  max_steps: 3000
  batch_size: 16
  lr: 0.001
  warmup_steps: 100
