# Beyond the paper: the PointNet cell of ../task1-deep-6000 (6000-step schedule, training seed
# 42, the same random budget-10 subset) trained with scene-shift augmentation, +-10 cm per
# axis, as grid.yaml. ID, 50 seeded episodes (evaluation seed 0).
name: task1-deep-shift-pn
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
eval_workers: 1
experts: false
device: cpu
train:
  max_steps: 6000
  batch_size: 16
  lr: 0.001
  warmup_steps: 100
  scene_shift: 0.1
