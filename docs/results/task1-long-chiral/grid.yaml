# Beyond the paper: the task1-long-b25 cell of EquivDP3 again (loco_manip_long, budget 25,
# the cpu recipe: 3000 gradient steps of batch 16 at lr 1e-3, world-frame stance goal, the
# same 40 MimicGen demos and split), with the chiral encoder (equivdp3_chiral), 50 seeded ID
# and 50 camera episodes. The hypothesis tested: on the 1.3 m shelf, centred on the robot's
# line, a scene with the box at +d is nearly the mirror image of one at -d, and the EquivDP3
# latent is mirror invariant, so it cannot say which way to walk.
name: task1-long-chiral
preset: cpu
tasks:
  loco_manip_long:
    dataset: data/loco_manip_long.zarr   # relative to --data-root (default: the current directory)
    generate: {recipe: loco_manip_long, n: 40, sources: data/sources/loco_manip_long.zarr, workers: 2}
encoders: [equivdp3_chiral]
budgets: [25]
seeds: [42]
conditions: [id, camera]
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
