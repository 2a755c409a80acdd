# The OOD and camera cells of grid.yaml and grid_pointnet.yaml (EquivDP3 + attention keypoints
# and PointNet on Task 1 deep at budget 10): the same name, store, split and recipe, run after
# them in the same folder, so the trained runs and their ID evaluations are reused and only
# the 50 OOD and 50 camera-perturbed episodes of each are new.
name: task1-deep
preset: cpu
tasks:
  loco_manip_deep:
    dataset: data/loco_manip_deep.zarr   # relative to --data-root (default: the current directory)
    generate: {recipe: loco_manip_deep, n: 40, sources: data/sources/loco_manip_deep.zarr, workers: 2}
encoders: [equivdp3_attention, pointnet]
budgets: [10]
seeds: [42]
conditions: [id, ood, camera]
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
