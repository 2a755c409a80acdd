# Beyond the paper: Task 1 deep (docs/results/task1-deep) with EquivDP3 + attention keypoints
# whose first keypoint is asked to lie on the grasp point (policy.keypoint_target = "grasp",
# weight 10: where the demo's palms close on the box, seen from the current pelvis, on every
# step until the box is held). The cell of ../task1-deep/grid.yaml otherwise (its 40-demo
# store, split seed 42, the cpu recipe), two training seeds, 50 seeded ID episodes each.
name: task1-deep-grasp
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
  policy: {keypoint_goal_weight: 10.0, keypoint_target: grasp}
