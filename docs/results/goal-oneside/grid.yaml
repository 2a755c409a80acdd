# Beyond the paper: pick_place_goal_oneside, the snug goal bin (pick_place_goal_tight) drawn
# per episode over the same region, always on the paper's side, so every demonstration
# informs the one bin region. The blind control first, then EquivDP3 and PointNet, at budgets
# 10 and 25, the goal grids' recipe (cpu preset cut to 2000 gradient steps); 50 seeded
# episodes per condition. Each sighted planner is also evaluated with its cloud zeroed
# (eval --probe zero).
name: goal-oneside
preset: cpu
tasks:
  pick_place_goal_oneside:
    dataset: data/pick_place_goal_oneside.zarr   # relative to --data-root (default: the current directory)
    generate: {recipe: pick_place_goal_oneside, n: 60, sources: data/sources/pick_place_goal_oneside.zarr, workers: 2}
encoders: [blind, equivdp3, pointnet]
budgets: [10, 25]
seeds: [42]
conditions: [id, ood, camera]
episodes: 50
eval_seed: 0
runner: sync
eval_workers: 1
experts: true
device: cpu
train:
  max_steps: 2000
  batch_size: 16
  lr: 0.001
  warmup_steps: 100
probes: [zero]
probe_conditions: [id]
