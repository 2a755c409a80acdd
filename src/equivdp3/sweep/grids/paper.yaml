# The paper's grid (Sec. IV): both tasks, the six encoders (the blind control on Task 1 too,
# which the paper lacked), the four demonstration budgets, 100 seeded episodes per cell
# under ID, OOD and the camera-extrinsics condition (every encoder), the paper preset.
# The paper trained each cell once with seed 42; as its first future-work item asks, the
# low-data budgets get three training seeds here.
name: paper
preset: paper
# Datasets: the paper's recipes (mimicgen/recipes.py: Task 1 200 episodes from 1 source,
# Task 2 360 from 5), recorded and generated first when missing (resumable).
tasks:
  loco_manip:
    dataset: data/loco_manip.zarr   # relative to --data-root (default: the current directory)
    generate: {recipe: loco_manip, sources: data/sources/loco_manip.zarr, workers: 2}
  pick_place:
    dataset: data/pick_place.zarr
    generate: {recipe: pick_place, sources: data/sources/pick_place.zarr, workers: 2}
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
