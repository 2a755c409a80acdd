# Beyond the paper: the walk's goal planned from the grasp-point keypoint (goal_frame =
# "keypoint", the cell of ../task1-deep-grasp-keypoint) on the 6000-step schedule of
# ../task1-deep-6000, with the pelvis's world position withheld from the planner's state
# (policy.state_withheld: [base_pos]): the state no longer shows where the robot has walked,
# so the walk's goal can only come from the cloud. ../task1-deep-kp6000: the same cell with
# the full state. Training seed 42, 50 seeded ID episodes (evaluation seed 0).
name: task1-deep-withheld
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
eval_workers: 1
experts: false
device: cpu
train:
  max_steps: 6000
  batch_size: 16
  lr: 0.001
  warmup_steps: 100
  policy: {keypoint_goal_weight: 10.0, keypoint_target: grasp, encoder_kwargs: {attention_frame: sensor}, goal_frame: keypoint, state_withheld: [base_pos]}
