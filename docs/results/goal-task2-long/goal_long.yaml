# Task 2 goal, budget 10, EquivDP3 trained twice as long as the goal grid (4000
# gradient steps, the cpu recipe otherwise), its EMA policy at 2000 steps evaluated
# too: do the planners that carry the box over the bin but never set it down (the goal
# grid's 2000-step cells) learn the release with more steps?
name: goal-long
preset: cpu
tasks:
  pick_place_goal:
    dataset: data/pick_place_goal.zarr   # relative to --data-root: the goal grid's dataset
encoders: [equivdp3]
budgets: [10]
seeds: [42]
conditions: [id]
episodes: 50
eval_seed: 0
runner: sync
eval_workers: 1
experts: false
device: cpu
train:
  max_steps: 4000
  batch_size: 16
  lr: 0.001
  warmup_steps: 100
curve_steps: [2000]
