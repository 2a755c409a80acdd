# Beyond the paper: the EquivDP3 cell of ../task1-deep-6000 (attention keypoints, keypoint 0
# taught the grasp point in the sensor's axes, training seed 42) on a 9000-step schedule (the
# cosine ending at 9000), ID only, 50 seeded episodes (evaluation seed 0: the same scenes).
# PointNet and the blind control were trained this long in ../task1-deep-long; EquivDP3
# went to 6000 steps only. The schedule's snapshot at 6000 steps is evaluated too.
name: task1-deep-9000
preset: cpu
tasks:
  loco_manip_deep:
    dataset: data/loco_manip_deep.zarr   # relative to --data-root (default: the current directory)
    generate: {recipe: loco_manip_deep, n: 40, sources: data/sources/loco_manip_deep.zarr, workers: 2}
encoders: [equivdp3_attention]
budgets: [10]
seeds: [42]
conditions: [id]
curve_steps: [6000]
episodes: 50
eval_seed: 0
runner: sync
eval_workers: 2
experts: false
device: cpu
train:
  max_steps: 9000
  batch_size: 16
  lr: 0.001
  warmup_steps: 100
  policy: {keypoint_goal_weight: 10.0, keypoint_target: grasp, encoder_kwargs: {attention_frame: sensor}}
