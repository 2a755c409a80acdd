# Beyond the paper: the EquivDP3 cell of grid.yaml (training seed 43) evaluated again with
# its cloud frozen at each episode's first frame (eval --probe freeze), ID, the same 50
# seeded episodes: does the planner read the box from the clouds of its walk, or walk on
# from its first look? The sweep finds the trained cell and its ID log done and runs the
# probe only.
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
probes: [freeze]
device: cpu
train:
  max_steps: 6000
  batch_size: 16
  lr: 0.001
  warmup_steps: 100
  policy: {keypoint_goal_weight: 10.0, keypoint_target: grasp, encoder_kwargs: {attention_frame: sensor}}
