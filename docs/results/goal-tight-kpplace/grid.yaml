# Beyond the paper: EquivDP3 with attention keypoints whose first keypoint is asked to lie
# on the place goal (policy.keypoint_goal_weight = 10 on a standing task: where the demo's
# wrists end the carry, over the bin) on goal-tight at budget 10, the goal-tight grid's
# store, subset and recipe otherwise; ID, 50 seeded episodes.
name: goal-tight-kpplace
preset: cpu
tasks:
  pick_place_goal_tight:
    dataset: data/pick_place_goal_tight.zarr
    generate: {recipe: pick_place_goal_tight, n: 60, sources: data/sources/pick_place_goal_tight.zarr, workers: 2}
encoders: [equivdp3_attention]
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
  max_steps: 2000
  batch_size: 16
  lr: 0.001
  warmup_steps: 100
  policy: {keypoint_goal_weight: 10.0}
