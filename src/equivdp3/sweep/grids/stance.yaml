# Beyond the paper: Task 1 with stance commands (loco_manip_stance: command entries 16-18 are
# a pelvis goal in the world, walked to by the low level; docs/learning.md, "Stance
# commands"). EquivDP3, PointNet and the blind control at budget 10 with the cpu recipe
# (3000 gradient steps of batch 16 at lr 1e-3), 50 seeded episodes under ID and camera, on 40
# MimicGen demos from 1 expert source, as the task1 grid. About 45 minutes of training and 12
# of evaluation per condition for EquivDP3 on 2 cores.
name: stance
preset: cpu
tasks:
  loco_manip_stance:
    dataset: data/loco_manip_stance.zarr   # relative to --data-root (default: the current directory)
    generate: {recipe: loco_manip_stance, n: 40, sources: data/sources/loco_manip_stance.zarr, workers: 2}
encoders: [equivdp3, pointnet, blind]
budgets: [10]
seeds: [42]
conditions: [id, camera]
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
