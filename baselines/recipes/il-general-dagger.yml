# The DAgger stage of baselines/models/il/HVFF-Random-v0 (il-general; its card's "Start"
# command, without --out/--seed). The PPO fine-tuning that follows
# (python -m baselines.imitation finetune <run>/model.zip ...) is not a sweep trainer.
name: il-general-dagger
trainer: imitation
description: >-
  DAgger of the oracle on procedural and staggered-wall maps, the student reading the known
  map's cost-to-go window (the start of il-general).
args:
  known-map: cost
  turned-start-share: 0.5
  staggered-difficulties: "0.5"
  validation-staggered-difficulties: "0.5"
  rounds: 9
  bc-episodes: 80
  episodes-per-round: 25
  validation-episodes: 15
  max-wall-time-min: 17
