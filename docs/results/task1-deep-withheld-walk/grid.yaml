# Beyond the paper: ../task1-deep-withheld with the pelvis's world position withheld only
# while the goal is planned relative to the grasp point (policy.state_withheld_while =
# "relative_goal": the walk to the box and the grasp; the carry to the bin, whose goal is in
# the world, sees it), training seeds 42 and 43, 50 seeded ID episodes each (evaluation seed 0).
name: task1-deep-withheld-walk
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
  max_steps: 6000
  batch_size: 16
  lr: 0.001
  warmup_steps: 100
  policy: {keypoint_goal_weight: 10.0, keypoint_target: grasp, encoder_kwargs: {attention_frame: sensor}, goal_frame: keypoint, state_withheld: [base_pos], state_withheld_while: relative_goal}
