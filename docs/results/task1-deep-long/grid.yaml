# Beyond the paper: Task 1 deep at budget 10 with twice the cpu recipe's gradient steps
# (6000 of batch 16), the learning curve's snapshot at 3000 steps evaluated too (on this
# run's 6000-step schedule). EquivDP3 + attention keypoints, keypoint 0 taught the grasp
# point, attention in the sensor's axes (the cell of ../task1-deep-grasp-sensor), training
# seed 42, 50 seeded ID episodes. grid_pointnet.yaml: PointNet (the cell of ../task1-deep)
# with 9000 steps and a snapshot at 6000.
name: task1-deep-long
preset: cpu
tasks:
  loco_manip_deep:
    dataset: data/loco_manip_deep.zarr   # relative to --data-root (default: the current directory)
    generate: {recipe: loco_manip_deep, n: 40, sources: data/sources/loco_manip_deep.zarr, workers: 2}
encoders: [equivdp3_attention]
budgets: [10]
seeds: [42]
conditions: [id]
curve_steps: [3000]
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
  policy: {keypoint_goal_weight: 10.0, keypoint_target: grasp, encoder_kwargs: {attention_frame: sensor}}
