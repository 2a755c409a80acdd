# Beyond the paper: is the goal-tight grid's 16 % for EquivDP3 at budget 10 one training
# seed? The goal-tight grid's task, store and recipe (cpu preset, 2000 gradient steps of
# batch 16 at lr 1e-3), ID only, 50 seeded episodes per cell, two more training seeds (43,
# 44) at budget 10 (the budget subset is the same: split seed 42). As run: EquivDP3's seeds
# first (code a79da38), PointNet's in a later session (code 886be0e, as a copy of this grid
# with encoders [pointnet] in the same folder).
name: goal-tight-seeds
preset: cpu
tasks:
  pick_place_goal_tight:
    dataset: data/pick_place_goal_tight.zarr
    generate: {recipe: pick_place_goal_tight, n: 60, sources: data/sources/pick_place_goal_tight.zarr, workers: 2}
encoders: [equivdp3, pointnet]
budgets: [10]
seeds: [42]
seeds_per_budget: {10: [43, 44]}
conditions: [id]
episodes: 50
eval_seed: 0
runner: sync
eval_workers: 1
experts: false
device: cpu
train:
  max_steps: 2000
  batch_size: 16
  lr: 0.001
  warmup_steps: 100
