# The recipe of baselines/models/il-partial-map (its card's command, without --out/--seed):
#   python -m baselines.sweep --recipe baselines/recipes/il-partial-map.yml --seeds 0,1,2 \
#       --out runs/sweeps/partial [--backend ray]
name: il-partial-map
trainer: imitation
description: >-
  DAgger of the known+sensed-map planner on partially known maps, the student reading the
  cost-to-go window of the known map completed by what it senses
  (baselines/models/il-partial-map/README.md). Budgeted by rounds (0-12, all of which seed
  1's run finished within its 50 minutes); the wall time is a safety stop only.
args:
  known-map: cost
  map-source: known+sensed
  unknown-fraction-range: "0,1"
  unknown-zero-share: 0.25
  expert: known-sensed-map
  turned-start-share: 0.5
  staggered-difficulties: "0.5"
  validation-staggered-difficulties: "0.5"
  rounds: 12
  bc-episodes: 50
  episodes-per-round: 20
  validation-episodes: 10
  max-wall-time-min: 85
