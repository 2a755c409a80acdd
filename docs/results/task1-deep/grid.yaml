# Beyond the paper: Task 1 deep (loco_manip_deep: the 1.3 m shelf of loco_manip_long standing
# 0.50-1.00 m ahead, drawn per episode with the box's x). EquivDP3 with attention keypoints
# (the best Task 1 long recipe on main) at budget 10, 50 seeded ID episodes, on 40 MimicGen
# demos from 1 expert source, the cpu recipe (3000 gradient steps of batch 16 at lr 1e-3).
name: task1-deep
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
  max_steps: 3000
  batch_size: 16
  lr: 0.001
  warmup_steps: 100
