# Beyond the paper: a second training seed (43) of the EquivDP3 cell of ../task1-deep-6000
# (attention keypoints, keypoint 0 taught the grasp point in the sensor's axes, 6000-step
# cosine schedule), ID only, 50 seeded episodes (evaluation seed 0: the same scenes).
# grid_pointnet.yaml: the PointNet cell on the same terms. Is EquivDP3 10 against
# PointNet 16 of 50 the encoders or the seed?
name: task1-deep-seeds
preset: cpu
tasks:
  loco_manip_deep:
    dataset: data/loco_manip_deep.zarr   # relative to --data-root (default: the current directory)
    generate: {recipe: loco_manip_deep, n: 40, sources: data/sources/loco_manip_deep.zarr, workers: 2}
encoders: [equivdp3_attention]
budgets: [10]
seeds: [43]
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
  policy: {keypoint_goal_weight: 10.0, keypoint_target: grasp, encoder_kwargs: {attention_frame: sensor}}
