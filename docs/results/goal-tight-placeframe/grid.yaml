# Beyond the paper: an equivariant action head for the carry. EquivDP3 with attention
# keypoints, the first taught the place goal (policy.keypoint_goal_weight = 10), and from
# the carry on both wrists' x, y planned relative to the place goal (policy.wrist_frame =
# place: the demo's goal in training, the first keypoint in sampling), on goal-tight at
# budget 10, the goal-tight grid's store, subset and recipe otherwise; ID, 50 seeded episodes.
name: goal-tight-placeframe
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
  policy: {keypoint_goal_weight: 10.0, wrist_frame: place}
