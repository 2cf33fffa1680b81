# Stage 2 of baselines/models/il-sensors (its card's command): starts from stage 1's run of
# the same seed (il-sensors-r1.yml, swept into the same --out first):
#   python -m baselines.sweep --recipe baselines/recipes/il-sensors-r1.yml --seeds 0,1,2 --out runs/sweeps/sensors
#   python -m baselines.sweep --recipe baselines/recipes/il-sensors.yml --seeds 0,1,2 --out runs/sweeps/sensors
name: il-sensors
trainer: imitation.sensors
description: >-
  DAgger over sequences of a GRU student, map hidden (stage 2: takeover range 0.4 m, learning
  rate 3e-4, from stage 1's rounds).
args:
  init-from: "{out}/il-sensors-r1/s{seed}"
  takeover-range-m: 0.4
  learning-rate: 3.0e-4
  time-budget-s: 5500
