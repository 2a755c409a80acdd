# The README's quick start: the whole pipeline at toy scale on 2 CPU cores in about 15
# minutes. Five scripted Task 2 source demos, 20 MimicGen episodes, the cpu preset trained
# with the cpu recipe (docs/learning.md) for 750 gradient steps of batch 16 at budget 10 for
# EquivDP3, PointNet and the blind control, each evaluated on 20 seeded ID and 20
# camera-perturbed episodes, plus the scripted expert as the upper reference. Run with
# `--jobs 2`: the EquivDP3 chain on one core, the others on the second.
name: quickstart
preset: cpu
tasks:
  pick_place:
    dataset: data/pick_place.zarr   # relative to --data-root (default: the current directory)
    generate: {recipe: pick_place, n: 20, sources: data/sources/pick_place.zarr, workers: 2}
encoders: [equivdp3, pointnet, blind]
budgets: [10]
seeds: [42]
conditions: [id, camera]
episodes: 20
eval_seed: 0
runner: sync
eval_workers: 1
experts: true
device: cpu
train:
  max_steps: 750
  batch_size: 16
  lr: 0.001
  warmup_steps: 50
