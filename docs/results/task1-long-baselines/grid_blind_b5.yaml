# The blind control on loco_manip_long at budget 5, training seed 42: the cell of ../task1-long's
# grid (the same 40 demos, split seed 42, the cpu recipe), 50 seeded ID episodes.
name: task1-long-blind-b5
preset: cpu
tasks:
  loco_manip_long:
    dataset: data/loco_manip_long.zarr   # relative to --data-root (default: the current directory)
    generate: {recipe: loco_manip_long, n: 40, sources: data/sources/loco_manip_long.zarr, workers: 2}
encoders: [blind]
budgets: [5]
seeds: [42]
conditions: [id]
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
