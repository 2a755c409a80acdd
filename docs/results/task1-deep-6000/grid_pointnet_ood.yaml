# A cut copy of grid_pointnet.yaml (the same name, run after it in its folder): the OOD evaluation
# (50 episodes, evaluation seed 0) of its trained planner.
name: task1-deep-6000-pn
preset: cpu
tasks:
  loco_manip_deep:
    dataset: data/loco_manip_deep.zarr   # relative to --data-root (default: the current directory)
    generate: {recipe: loco_manip_deep, n: 40, sources: data/sources/loco_manip_deep.zarr, workers: 2}
encoders: [pointnet]
budgets: [10]
seeds: [42]
conditions: [ood]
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
