# Beyond the paper: Task 1 on a 1.3 m shelf (loco_manip_long) at budget 25. The box's centre
# lies anywhere within +-45 cm of the robot's line (x within +-4 cm), so where to stand and
# where to put the hands is in the cloud. EquivDP3, the blind control and PointNet with the
# cpu recipe (3000 gradient steps of batch 16 at lr 1e-3, the world-frame stance goal), 50
# seeded ID episodes each, on the 40 MimicGen demos of docs/results/task1-long.
name: task1-long-b25
preset: cpu
tasks:
  loco_manip_long:
    dataset: data/loco_manip_long.zarr   # relative to --data-root (default: the current directory)
    generate: {recipe: loco_manip_long, n: 40, sources: data/sources/loco_manip_long.zarr, workers: 2}
encoders: [equivdp3, blind, pointnet]
budgets: [25]
seeds: [42]
conditions: [id]
episodes: 50
eval_seed: 0
runner: sync
eval_workers: 2
experts: false
device: cpu
train:
  max_steps: 3000
  batch_size: 16
  lr: 0.001
  warmup_steps: 100
