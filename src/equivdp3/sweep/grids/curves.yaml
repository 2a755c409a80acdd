# Learning curves (docs/learning.md): Task 2 at budget 10, EquivDP3, PointNet and the blind
# control trained with the cpu recipe for 3000 gradient steps of batch 16; the EMA policy at
# 750, 1500 and 2250 steps and the final one each evaluated on 50 seeded ID and 50
# camera-perturbed episodes, plus the scripted expert. About 1.5 h of training and 1.5 h of
# evaluation on one core of the 2-core machine (docs/results/curves-task2 has the numbers).
name: curves
preset: cpu
tasks:
  pick_place:
    dataset: data/pick_place.zarr   # relative to --data-root (default: the current directory)
    generate: {recipe: pick_place, n: 60, sources: data/sources/pick_place.zarr, workers: 2}
encoders: [equivdp3, pointnet, blind]
budgets: [10]
seeds: [42]
conditions: [id, camera]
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
curve_steps: [750, 1500, 2250]
