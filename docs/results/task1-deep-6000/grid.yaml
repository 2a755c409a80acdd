# Beyond the paper: Task 1 deep at budget 10 on a 6000-step schedule (twice the cpu
# recipe's gradient steps, the cosine ending at 6000), ID and under the camera
# perturbation: does EquivDP3's invariance keep what PointNet loses when the camera moves?
# EquivDP3 + attention keypoints, keypoint 0 taught the grasp point, attention in the
# sensor's axes (the cell of ../task1-deep-long), training seed 42, 50 seeded episodes per
# condition. grid_pointnet.yaml: PointNet (the cell of ../task1-deep); grid_blind.yaml: the
# blind control, ID only.
name: task1-deep-6000
preset: cpu
tasks:
  loco_manip_deep:
    dataset: data/loco_manip_deep.zarr   # relative to --data-root (default: the current directory)
    generate: {recipe: loco_manip_deep, n: 40, sources: data/sources/loco_manip_deep.zarr, workers: 2}
encoders: [equivdp3_attention]
budgets: [10]
seeds: [42]
conditions: [id, camera]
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
