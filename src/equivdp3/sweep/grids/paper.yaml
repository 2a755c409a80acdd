# The paper's grid (Sec. IV): both tasks, the six encoders (the blind control on Task 1 too,
# which the paper lacked), the four demonstration budgets, 100 seeded episodes per cell
# under ID, OOD and the camera-extrinsics condition (every encoder), the paper preset.
# The paper trained each cell once with seed 42; as its first future-work item asks, the
# low-data budgets get three training seeds here.
name: paper
preset: paper
tasks:
  loco_manip:
    dataset: data/loco_manip.zarr   # relative to --data-root (default: the current directory)
  pick_place:
    dataset: data/pick_place.zarr
encoders: [equivdp3, pointnet, pointnet_aug, dgcnn, pct, blind]
budgets: [5, 10, 50, 100]
seeds: [42]
seeds_per_budget:
  5: [42, 43, 44]
  10: [42, 43, 44]
conditions: [id, ood, camera]
episodes: 100
eval_seed: 0
runner: sync
eval_workers: 1
experts: true
device: cpu
train: {}
