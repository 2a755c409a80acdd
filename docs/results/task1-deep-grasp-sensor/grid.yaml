# Beyond the paper: the cell of grid.yaml (EquivDP3 + attention keypoints, keypoint 0 taught
# the grasp point, weight 10, Task 1 deep at budget 10) with the attention scored in the
# sensor's own axes (encoder_kwargs attention_frame = "sensor": the keypoints move with a
# translation and a uniform scale of the cloud, not with a rotation), training seeds 42
# (code 3941b79) and 43 (code 7b1b1fd, run later with `seeds: [43]`), 50 seeded ID episodes
# each. Its own name and folder (a different planner than grid.yaml's).
name: task1-deep-grasp-sensor
preset: cpu
tasks:
  loco_manip_deep:
    dataset: data/loco_manip_deep.zarr   # relative to --data-root (default: the current directory)
    generate: {recipe: loco_manip_deep, n: 40, sources: data/sources/loco_manip_deep.zarr, workers: 2}
encoders: [equivdp3_attention]
budgets: [10]
seeds: [42, 43]
conditions: [id]
episodes: 50
eval_seed: 0
runner: sync
eval_workers: 1
experts: false
device: cpu
train:
  max_steps: 3000
  batch_size: 16
  lr: 0.001
  warmup_steps: 100
  policy: {keypoint_goal_weight: 10.0, keypoint_target: grasp, encoder_kwargs: {attention_frame: sensor}}
