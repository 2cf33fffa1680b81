"""Imitation of the oracle: behaviour cloning and DAgger over Stable-Baselines3's PPO policy.

The student is an SB3 ``PPO`` model (an ``ActorCriticPolicy``), so it saves and loads with
``PPO.load``, can be fine-tuned with ``PPO.learn`` unchanged, and runs in ``hvff-bench`` as
``ppo:path/to/model.zip`` (on the env's own observation) or, when it also reads the
a-priori map, as the plugin ``baselines.imitation.student:ILStudent``.

- :mod:`baselines.imitation.expert`: the oracle as a labeller of any visited state
  (re-planning when the robot leaves its path).
- :mod:`baselines.imitation.student`: what the student observes (the env's observation,
  optionally the known-map windows of :mod:`hvff_gym.envs.observations` and a frame
  stack) and the student as a benchmark policy.
- :mod:`baselines.imitation.dagger`: the DAgger loop that writes a run folder, on
  :mod:`baselines.imitation.episodes` (the envs and seed splits),
  :mod:`baselines.imitation.collection` (data collection with a beta mixture),
  :mod:`baselines.imitation.fit` (the student model and the BC fit),
  :mod:`baselines.imitation.validation` (the procedural evaluation) and
  :mod:`baselines.imitation.progress` (the run's log).
- :mod:`baselines.imitation.sensors`: DAgger over sequences of a sensors-only expert
  (``tangent-bug``) into a recurrent student, ``hvff-bench``'s ``il-sensors``
  (``python -m baselines.imitation.sensors``); :mod:`baselines.imitation.sensors_card`
  ships it and writes its card.
- ``python -m baselines.imitation``: the command line (see ``--help``).

The ``imitation`` library is not used: it pins gymnasium ~0.29.
"""
