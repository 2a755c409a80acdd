# Beyond the paper: the grasp-point keypoint planner of ../task1-deep-grasp-keypoint with
# every goal planned as the world frame plans it and the walk's x, y relative to the grasp
# point beside it (policy.goal_frame = "keypoint_world": two more entries and the flag;
# sampling reads the approach's and the grasp's goal x, y off keypoint 0 plus those
# entries, the rest off the world entries), training seed 42, 50 seeded ID episodes.
name: task1-deep-grasp-keypoint-world
preset: cpu
tasks:
  loco_manip_deep:
    dataset: data/loco_manip_deep.zarr   # relative to --data-root (default: the current directory)
    generate: {recipe: loco_manip_deep, n: 40, sources: data/sources/loco_manip_deep.zarr, workers: 2}
encoders: [equivdp3_attention]
budgets: [10]
seeds: [42]
conditions: [id]
episodes: 50
eval_seed: 0
runner: sync
eval_workers: 2
experts: false
device: cpu
train:
  max_steps: 3000
  batch_size: 16
  lr: 0.001
  warmup_steps: 100
  policy: {keypoint_goal_weight: 10.0, keypoint_target: grasp, encoder_kwargs: {attention_frame: sensor}, goal_frame: keypoint_world}
