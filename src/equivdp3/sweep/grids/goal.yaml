# Beyond the paper: Task 2 whose bin is drawn per episode (pick_place_goal: box and bin swap
# sides in half the episodes, the bin's centre anywhere the arms reach on its side, and the
# box must end upright on the bin floor). A planner that does not see the bin can at best
# guess its side and carry to where it lies on average, which the scripted expert, made to
# do just that, turns into 9 successes in 40 (22 %) even with the side right. The blind
# control first (the number the variant is for), then EquivDP3 and PointNet, at budgets
# 10 and 25, trained with the cpu recipe (docs/learning.md) cut to 2000 gradient steps, as
# the sides grid; 50 seeded episodes per condition. Each sighted planner is also evaluated
# with its cloud zeroed (eval --probe zero).
name: goal
preset: cpu
tasks:
  pick_place_goal:
    dataset: data/pick_place_goal.zarr   # relative to --data-root (default: the current directory)
    generate: {recipe: pick_place_goal, n: 60, sources: data/sources/pick_place_goal.zarr, workers: 2}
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
