# Beyond the paper: the task1-long-b25 cell of EquivDP3 again (loco_manip_long, budget 25,
# the cpu recipe: 3000 gradient steps of batch 16 at lr 1e-3, world-frame stance goal, the
# same 40 MimicGen demos and split), with the encoder given 4 learned SIM(3)-equivariant
# points beside its invariant descriptor (equivdp3_keypoints), 50 seeded ID and 50 camera
# episodes: does the box's place in the cloud's frame, which the invariant scalars drop,
# explain EquivDP3's gap to PointNet there?
name: task1-long-keypoints
preset: cpu
tasks:
  loco_manip_long:
    dataset: data/loco_manip_long.zarr   # relative to --data-root (default: the current directory)
    generate: {recipe: loco_manip_long, n: 40, sources: data/sources/loco_manip_long.zarr, workers: 2}
encoders: [equivdp3_keypoints]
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
