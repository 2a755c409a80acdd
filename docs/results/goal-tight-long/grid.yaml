# Beyond the paper: does a longer schedule make EquivDP3 read the bin on goal-tight at
# budget 10? The goal-tight grid's task, store, subset and recipe, but 6000 gradient steps
# (cosine over 6000) with snapshots at 2000 and 4000, ID only, 50 seeded episodes each.
name: goal-tight-long
preset: cpu
tasks:
  pick_place_goal_tight:
    dataset: data/pick_place_goal_tight.zarr
    generate: {recipe: pick_place_goal_tight, n: 60, sources: data/sources/pick_place_goal_tight.zarr, workers: 2}
encoders: [equivdp3]
budgets: [10]
seeds: [42]
conditions: [id]
curve_steps: [2000, 4000]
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
