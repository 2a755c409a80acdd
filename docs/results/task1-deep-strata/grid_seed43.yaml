# Beyond the paper: the EquivDP3 cell of ../task1-deep-strata-eq (attention keypoints,
# keypoint 0 taught the grasp point in the sensor's axes, 6000-step schedule) at training
# seed 43, on the budget-10 subset stratified by the box's start x of grid_pointnet.yaml
# (the subset depends on the split seed, 42, not the training seed); ID only, 50 seeded
# episodes (evaluation seed 0).
name: task1-deep-strata-seed43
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
eval_workers: 2
experts: false
device: cpu
train:
  max_steps: 6000
  batch_size: 16
  lr: 0.001
  warmup_steps: 100
  budget_strata: scene.box_start.0
  policy: {keypoint_goal_weight: 10.0, keypoint_target: grasp, encoder_kwargs: {attention_frame: sensor}}
