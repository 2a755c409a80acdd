# Beyond the paper: Task 1 deep. loco_manip_deep is loco_manip_long (the box anywhere along a
# 1.3 m shelf) with the shelf's distance drawn too (the box's x from 0.50 to 1.00 m), so a
# planner that cannot see the box must guess how far to walk as well as where along the
# shelf. The blind control first (the number the variant is for), then EquivDP3 with
# attention keypoints (the best Task 1 long planner) and PointNet, at budgets 5 and 10 with
# the cpu recipe (3000 gradient steps of batch 16 at lr 1e-3), 50 seeded episodes under ID,
# OOD and camera, on 40 MimicGen demos from 1 expert source. docs/results/task1-deep ran the
# ID cells of it.
name: task1-deep
preset: cpu
tasks:
  loco_manip_deep:
    dataset: data/loco_manip_deep.zarr   # relative to --data-root (default: the current directory)
    generate: {recipe: loco_manip_deep, n: 40, sources: data/sources/loco_manip_deep.zarr, workers: 2}
encoders: [blind, equivdp3_attention, pointnet]
budgets: [5, 10]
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
