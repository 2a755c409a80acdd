# Beyond the paper: pick_place_goal_tight, Task 2 whose bin is drawn per episode (as
# pick_place_goal) and snug around the box (0.21 x 0.26 m inside, 2.5 and 3 cm of clearance),
# so that carrying the box to where the bin lies on average seldom places it. The blind
# control first (the number the variant is for), then EquivDP3 and PointNet, at budgets 10
# and 25, the goal grid's recipe (cpu preset cut to 2000 gradient steps); 50 seeded episodes
# per condition. Each sighted planner is also evaluated with its cloud zeroed (eval --probe
# zero).
name: goal-tight
preset: cpu
tasks:
  pick_place_goal_tight:
    dataset: data/pick_place_goal_tight.zarr   # relative to --data-root (default: the current directory)
    generate: {recipe: pick_place_goal_tight, n: 60, sources: data/sources/pick_place_goal_tight.zarr, workers: 2}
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
