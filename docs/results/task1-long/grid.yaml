# Beyond the paper: Task 1 on a 1.3 m shelf. loco_manip_long is the stance variant with the
# box's centre anywhere within +-45 cm of the robot's line (x within +-4 cm), about four times
# what the grasp and an averaged stance tolerate, so where to stand and where to put the hands
# is in the cloud. The stance goal is predicted in the world frame (the default; the
# per-subtask frame, goal_frame: subtask, stalled short of the box: docs/learning.md).
# EquivDP3, the blind control and PointNet at budget 10 with the cpu recipe (3000 gradient
# steps of batch 16 at lr 1e-3), 50 seeded episodes under ID, OOD and camera, on 40 MimicGen
# demos from 1 expert source.
name: task1-long-world
preset: cpu
tasks:
  loco_manip_long:
    dataset: data/loco_manip_long.zarr   # relative to --data-root (default: the current directory)
    generate: {recipe: loco_manip_long, n: 40, sources: data/sources/loco_manip_long.zarr, workers: 2}
encoders: [blind, equivdp3, pointnet]
budgets: [10]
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
