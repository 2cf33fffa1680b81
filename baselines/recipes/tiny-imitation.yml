# A smoke recipe: seconds per seed (the tests sweep it; not a result).
#   python -m baselines.sweep --recipe baselines/recipes/tiny-imitation.yml --seeds 0,1 --out runs/sweeps/tiny
name: tiny-imitation
trainer: imitation
description: DAgger at toy sizes (one map, 1-episode rounds, an 8-unit network).
args:
  known-map: cost
  window-cells: 3
  rounds: 2
  bc-episodes: 1
  episodes-per-round: 1
  difficulties: "0.5"
  validation-episodes: 1
  validation-difficulties: "0.5"
  net-arch: "8"
  bc-epochs: 1
  epochs: 1
  max-steps: 60
  train-maps: 1
