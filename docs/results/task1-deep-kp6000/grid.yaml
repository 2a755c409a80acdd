# Beyond the paper: the control of ../task1-deep-withheld, the walk's goal planned from the
# grasp-point keypoint (goal_frame = "keypoint") on the 6000-step schedule with the full
# state (nothing withheld). Training seed 42, 50 seeded ID episodes (evaluation seed 0).
name: task1-deep-kp6000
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
  policy: {keypoint_goal_weight: 10.0, keypoint_target: grasp, encoder_kwargs: {attention_frame: sensor}, goal_frame: keypoint}
