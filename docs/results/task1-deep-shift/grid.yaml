# Beyond the paper: the EquivDP3 cell of ../task1-deep-6000 (attention keypoints, keypoint 0
# taught the grasp point in the sensor's axes, 6000-step schedule, training seed 42, the same
# random budget-10 subset) trained with scene-shift augmentation: every training window of the
# walk to the box moved by a planar offset within +-10 cm per axis, its stance goal and grasp
# point with it (train.scene_shift, src/equivdp3/train/augment.py). ID, 50 seeded episodes
# (evaluation seed 0). grid_pointnet.yaml: the PointNet cell the same way.
name: task1-deep-shift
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
  scene_shift: 0.1
  policy: {keypoint_goal_weight: 10.0, keypoint_target: grasp, encoder_kwargs: {attention_frame: sensor}}
