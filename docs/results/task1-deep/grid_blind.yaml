# The blind control on Task 1 deep (loco_manip_deep: the 1.3 m shelf of loco_manip_long
# standing 0.50-1.00 m ahead, drawn per episode with the box's x) at budgets 5 and 10,
# training seeds 42 and 43, 50 seeded ID episodes each, on the store and recipe of grid.yaml.
name: task1-deep-blind
preset: cpu
tasks:
  loco_manip_deep:
    dataset: data/loco_manip_deep.zarr   # relative to --data-root (default: the current directory)
    generate: {recipe: loco_manip_deep, n: 40, sources: data/sources/loco_manip_deep.zarr, workers: 2}
encoders: [blind]
budgets: [5, 10]
seeds: [42, 43]
conditions: [id]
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
