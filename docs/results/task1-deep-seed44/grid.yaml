# Beyond the paper: a third training seed (44) of ../task1-deep-withheld-walk (attention
# keypoints, the walk's goal from keypoint 0, the pelvis's world position withheld while the
# goal is relative, 6000 steps), 50 seeded episodes under each of id, ood and camera
# (evaluation seed 0). grid_blind.yaml and grid_pointnet.yaml: the 6000-step blind control and
# PointNet of ../task1-deep-6000 with the same seed, so all three cells have seeds 42-44.
name: task1-deep-seed44
preset: cpu
tasks:
  loco_manip_deep:
    dataset: data/loco_manip_deep.zarr   # relative to --data-root (default: the current directory)
    generate: {recipe: loco_manip_deep, n: 40, sources: data/sources/loco_manip_deep.zarr, workers: 2}
encoders: [equivdp3_attention]
budgets: [10]
seeds: [44]
conditions: [id, ood, camera]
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
  policy: {keypoint_goal_weight: 10.0, keypoint_target: grasp, encoder_kwargs: {attention_frame: sensor}, goal_frame: keypoint, state_withheld: [base_pos], state_withheld_while: relative_goal}
