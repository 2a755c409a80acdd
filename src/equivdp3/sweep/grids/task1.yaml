# Task 1 (loco-manipulation) at budget 10: EquivDP3 with the cpu recipe (docs/learning.md),
# 3000 gradient steps of batch 16 (about 4.4 epochs of Task 1's ~10,900 windows), 50 seeded
# episodes per condition; the EMA policy at 1500 steps also evaluated in distribution. The
# cpu grid's Task 1 dataset (40 generated episodes from 1 expert source); Task 1 episodes
# run up to 1800 control steps, so each condition's evaluation costs about 4 Task 2 ones.
name: task1
preset: cpu
tasks:
  loco_manip:
    dataset: data/loco_manip.zarr   # relative to --data-root (default: the current directory)
    generate: {recipe: loco_manip, n: 40, sources: data/sources/loco_manip.zarr, workers: 2}
encoders: [equivdp3]
budgets: [10]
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
curve_steps: [1500]
curve_conditions: [id]
