# Beyond the paper: equivdp3_attention (EquivDP3 whose 4 SIM(3)-equivariant keypoints are
# attention-weighted means of its own points) on loco_manip_long at budget 10, the cell of ../task1-long's
# grid (the same 40 demos, split seed 42, the cpu recipe), 50 seeded ID and 50 camera episodes.
# A second training seed (43: another 10 of the 40 demos), ID only.
name: task1-long-attention-b10-seed43
preset: cpu
tasks:
  loco_manip_long:
    dataset: data/loco_manip_long.zarr   # relative to --data-root (default: the current directory)
    generate: {recipe: loco_manip_long, n: 40, sources: data/sources/loco_manip_long.zarr, workers: 2}
encoders: [equivdp3_attention]
budgets: [10]
seeds: [43]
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
