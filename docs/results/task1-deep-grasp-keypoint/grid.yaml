# Beyond the paper: the sensor-axes grasp-point keypoint planner of ../task1-deep-grasp-sensor
# with the walk's stance goal planned from keypoint 0 (policy.goal_frame = "keypoint": in the
# approach and the grasp, the goal's x, y relative to the grasp point seen from the pelvis,
# which sampling reads off keypoint 0; the carry's and the place's in the world), training
# seeds 42, 43 and 44 (43 and 44 added later, on code whose planner and training are this
# code's), 50 seeded ID episodes each.
name: task1-deep-grasp-keypoint
preset: cpu
tasks:
  loco_manip_deep:
    dataset: data/loco_manip_deep.zarr   # relative to --data-root (default: the current directory)
    generate: {recipe: loco_manip_deep, n: 40, sources: data/sources/loco_manip_deep.zarr, workers: 2}
encoders: [equivdp3_attention]
budgets: [10]
seeds: [42, 43, 44]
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
  policy: {keypoint_goal_weight: 10.0, keypoint_target: grasp, encoder_kwargs: {attention_frame: sensor}, goal_frame: keypoint}
