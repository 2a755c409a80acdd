# Beyond the paper: corrective demonstrations on pick_place_goal_tight. The goal-tight grid's
# task, sources, recipe (60 MimicGen demos from 6 sources) and training (cpu preset, 2000
# gradient steps of batch 16 at lr 1e-3), with the demonstrations made with
# `correction: 0.03` (EpisodeConfig.correction): over each approach and carry both wrists are
# sent a horizontal offset (std 3 cm per axis, a half sine over the subtask) that the stored
# actions do not hold, so the labels bring a displaced hand or box back. Budget 10, ID, 50
# seeded episodes. As run: EquivDP3 only (the blind control and PointNet cells, and the
# zeroed-cloud evaluation, were stopped unrun for the goal-oneside grid).
name: goal-tight-corrections
preset: cpu
tasks:
  pick_place_goal_tight:
    dataset: data/pick_place_goal_tight.zarr
    generate: {recipe: pick_place_goal_tight, n: 60, sources: data/sources/pick_place_goal_tight.zarr, workers: 2, correction: 0.03}
encoders: [equivdp3]
budgets: [10]
seeds: [42]
conditions: [id]
episodes: 50
eval_seed: 0
runner: sync
eval_workers: 1
experts: false
device: cpu
train:
  max_steps: 2000
  batch_size: 16
  lr: 0.001
  warmup_steps: 100
