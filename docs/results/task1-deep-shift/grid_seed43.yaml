# Beyond the paper: grid.yaml (EquivDP3 + attention keypoints, sensor-axes grasp keypoint,
# 6000 steps, scene shift +-10 cm) with training seed 43, the seed of ../task1-deep-seeds; the
# same split and budget-10 subset. ID, 50 seeded episodes (evaluation seed 0).
name: task1-deep-shift-s43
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
  scene_shift: 0.1
  policy: {keypoint_goal_weight: 10.0, keypoint_target: grasp, encoder_kwargs: {attention_frame: sensor}}
