# Stage 1 (rounds 0-4) of baselines/models/il-sensors: its card's
# "python -m baselines.imitation.sensors --out runs/r1 --time-budget-s 4200".
# Then stage 2 (il-sensors.yml) into the same --out.
name: il-sensors-r1
trainer: imitation.sensors
description: DAgger over sequences of a GRU student, map hidden, tangent-bug expert (stage 1).
args:
  time-budget-s: 4200
