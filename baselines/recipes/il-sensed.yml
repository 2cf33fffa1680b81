# The recipe of baselines/models/il-sensed (its card's command, without --out/--seed):
#   python -m baselines.sweep --recipe baselines/recipes/il-sensed.yml --seeds 0,1,2 \
#       --out runs/sweeps/sensed [--backend ray]
name: il-sensed
trainer: imitation
description: >-
  DAgger of the sensed-map planner on hidden procedural maps, the student reading the
  cost-to-go window of the map it builds from its own ranges
  (baselines/models/il-sensed/README.md). Budgeted by rounds: rounds 0-10, where seed 0's
  run (--rounds 12 --max-wall-time-min 50) stopped; the wall time is a safety stop only, so
  a seed's result does not depend on the machine's load.
args:
  known-map: cost
  map-source: sensed
  hide-map: true
  expert: sensed-map
  turned-start-share: 0.5
  staggered-difficulties: "0.5"
  validation-staggered-difficulties: "0.5"
  rounds: 10
  bc-episodes: 50
  episodes-per-round: 20
  validation-episodes: 10
  max-wall-time-min: 85
