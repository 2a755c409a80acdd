# A reduced grid for a 2-core machine without a GPU: the cpu preset, the two low-data
# budgets where the paper's claim lives, three encoders (ours, the PointNet it replaces and
# the blind control, on both tasks), one training seed, 10 seeded episodes per condition.
# Training is capped at 300 gradient steps of batch 16 (4800 windows), with a learning rate
# of 1e-3 (the paper's 1e-4 barely moves the weights in so few steps): a cell trains in a
# few minutes on 2 cores, where the paper's 100 epochs of its 50-100 episode budgets would
# take many hours. A smoke-scale grid, not a replication.
name: cpu_task1
preset: cpu
# Datasets: the paper's recipes cut to 40 generated episodes (enough for a 90% training
# split holding budget 10); generation is deterministic and resumable, so the paper grid
# later extends the same stores to the full recipe.
tasks:
  loco_manip:
    dataset: data/loco_manip.zarr
    generate: {recipe: loco_manip, n: 40, sources: data/sources/loco_manip.zarr, workers: 2}
encoders: [equivdp3, pointnet, blind]
budgets: [5, 10]
seeds: [42]
conditions: [id, ood, camera]
episodes: 10
eval_seed: 0
runner: sync
eval_workers: 1
experts: true
device: cpu
train:
  max_steps: 300
  batch_size: 16
  lr: 0.001
  warmup_steps: 20
