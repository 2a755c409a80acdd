# Beyond the paper: a Task 1 that proprioception alone cannot solve. loco_manip_wide is the
# stance variant (command entries 16-18 a pelvis goal) with the box anywhere along the shelf
# (y within +-24 cm of the robot's line, x within +-4 cm), so where to stand and where to put
# the hands is visible only in the cloud. EquivDP3, PointNet and the blind control at budget
# 10 with the cpu recipe (3000 gradient steps of batch 16 at lr 1e-3), 50 seeded episodes
# under ID, OOD and camera, on 40 MimicGen demos from 1 expert source.
name: task1-wide
preset: cpu
tasks:
  loco_manip_wide:
    dataset: data/loco_manip_wide.zarr   # relative to --data-root (default: the current directory)
    generate: {recipe: loco_manip_wide, n: 40, sources: data/sources/loco_manip_wide.zarr, workers: 2}
encoders: [equivdp3, blind, pointnet]
budgets: [10]
seeds: [42]
conditions: [id, ood, camera]
episodes: 50
eval_seed: 0
runner: sync
eval_workers: 2
experts: true
device: cpu
train:
  max_steps: 3000
  batch_size: 16
  lr: 0.001
  warmup_steps: 100
