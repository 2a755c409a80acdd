# Beyond the paper: equivdp3_attention (EquivDP3 whose 4 SIM(3)-equivariant keypoints are
# attention-weighted means of its own points) on pick_place_goal, the cells of ../goal-task2's
# grid (the same 60 demos, split seed 42, the cpu recipe cut to 2000 steps), 50 seeded episodes
# per condition, the cloud zeroed on ID.
name: goal-attention
preset: cpu
tasks:
  pick_place_goal:
    dataset: data/pick_place_goal.zarr   # relative to --data-root (default: the current directory)
    generate: {recipe: pick_place_goal, n: 60, sources: data/sources/pick_place_goal.zarr, workers: 2}
encoders: [equivdp3_attention]
budgets: [10, 25]
seeds: [42]
conditions: [id, ood, camera]
episodes: 50
eval_seed: 0
runner: sync
eval_workers: 1
experts: false
device: cpu
train:
  max_steps: 2000
  batch_size: 16
  lr: 0.001
  warmup_steps: 100
probes: [zero]
probe_conditions: [id]
