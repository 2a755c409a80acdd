name: task1-wide-rerun
preset: cpu
tasks:
  loco_manip_wide:
    dataset: data/loco_manip_wide.zarr
    generate:
      recipe: loco_manip_wide
      n: 40
      sources: data/sources/loco_manip_wide.zarr
      workers: 2
encoders:
- pointnet
- blind
- equivdp3
budgets:
- 10
seeds:
- 42
conditions:
- id
episodes: 50
eval_seed: 0
runner: sync
eval_workers: 2
experts: false
device: cpu
train:
  max_steps: 3000
  batch_size: 16
  lr: 0.001
  warmup_steps: 100
