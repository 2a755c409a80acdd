# Beyond the paper: Task 2 whose box and bin swap sides in half the episodes, drawn per
# episode (pick_place_sides). The robot starts in the same pose either way, so a planner that
# does not look can at best guess the side. The blind control first (the number the variant
# is for), then EquivDP3 and PointNet, at budget 10, trained with the cpu recipe
# (docs/learning.md) cut to 2000 gradient steps, as the wide grid; 50 seeded episodes per
# condition. Each sighted planner is also evaluated with another scene's cloud (eval --probe
# swap), whose box and bin are on the other side in about half the episodes.
name: sides
preset: cpu
tasks:
  pick_place_sides:
    dataset: data/pick_place_sides.zarr   # relative to --data-root (default: the current directory)
    generate: {recipe: pick_place_sides, n: 60, sources: data/sources/pick_place_sides.zarr, workers: 2}
encoders: [blind, equivdp3, pointnet]
budgets: [10]
seeds: [42]
conditions: [id, ood, camera]
episodes: 50
eval_seed: 0
runner: sync
eval_workers: 1
experts: true
device: cpu
train:
  max_steps: 2000
  batch_size: 16
  lr: 0.001
  warmup_steps: 100
probes: [swap]
probe_conditions: [id]
