# Beyond the paper: PointNet of ../task1-deep-6000 with training seed 44, 50 seeded episodes
# under each of id, ood and camera; see grid.yaml.
name: task1-deep-seed44-pn
preset: cpu
tasks:
  loco_manip_deep:
    dataset: data/loco_manip_deep.zarr   # relative to --data-root (default: the current directory)
    generate: {recipe: loco_manip_deep, n: 40, sources: data/sources/loco_manip_deep.zarr, workers: 2}
encoders: [pointnet]
budgets: [10]
seeds: [44]
conditions: [id, ood, camera]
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
