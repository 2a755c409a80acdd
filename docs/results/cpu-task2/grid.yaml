# A reduced grid for a 2-core machine without a GPU: the cpu preset, the two low-data
# budgets where the paper's claim lives, three encoders (ours, the PointNet it replaces and
# the blind control, on both tasks), one training seed, 50 seeded episodes per condition.
# Training follows the cpu recipe (docs/learning.md): 3000 gradient steps of batch 16 at a
# learning rate of 1e-3 (the paper's 1e-4 barely moves the weights in a few thousand steps),
# about 1 h for EquivDP3, 30 min for PointNet and 5 min for the blind control per cell on one
# core. Evaluation dominates on Task 1 (episodes of up to 1800 steps): many hours in all.
name: cpu-task2
preset: cpu
# Datasets: the paper's recipes cut to 40 generated episodes (enough for a 90% training
# split holding budget 10); generation is deterministic and resumable, so the paper grid
# later extends the same stores to the full recipe.
tasks:
  pick_place:
    dataset: data/pick_place.zarr
    generate: {recipe: pick_place, n: 40, sources: data/sources/pick_place.zarr, workers: 2}
encoders: [equivdp3, pointnet, blind]
budgets: [5, 10]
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
