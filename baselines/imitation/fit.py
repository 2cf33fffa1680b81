"""The student model and its fit: an SB3 ``PPO`` model configured as ``ppo.yml``'s
generalist, and the behaviour-cloning fit of its Gaussian policy's mean.

The fit minimises the squared error between the Gaussian policy's mean and the expert's
action (in ``[-1, 1]^2``, as the oracle's wheel commands always are); afterwards the
state-independent ``log_std`` is set to the log of the residual's RMS, per wheel (clipped
to ``[LOG_STD_MIN, LOG_STD_MAX]``), so that the saved model is a sensible starting point
for PPO.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from baselines.imitation.episodes import make_env
from baselines.imitation.student import StudentObservation

LOG_STD_MIN = -2.5
"""Least ``log_std`` set after a fit (std 0.08)."""

LOG_STD_MAX = -0.5
"""Largest ``log_std`` set after a fit (std 0.61, the PPO generalist's initial value)."""

PPO_ENTRY = "HVFF-Random-v0"
"""The ``baselines/hyperparams/ppo.yml`` entry whose network and PPO settings the student
uses, so that it fine-tunes exactly as the PPO generalist trains."""


def new_student(
    observe: StudentObservation, seed: int = 0, net_arch: Sequence[int] | None = None
) -> Any:
    """A fresh SB3 ``PPO`` model whose observation space is ``observe``'s.

    Network and PPO settings come from ``ppo.yml``'s :data:`PPO_ENTRY` entry; ``net_arch``
    replaces the hidden layers (e.g. ``[16]`` for tests). The model's env is a one-env
    ``DummyVecEnv`` (with ``VecFrameStack`` when stacking) of the student's observation.
    """
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import DummyVecEnv, VecFrameStack

    from baselines.hyperparams import parse_kwargs_string, schedule
    from baselines.train import load_hyperparams

    params = load_hyperparams(PPO_ENTRY)
    policy_kwargs = parse_kwargs_string(params.get("policy_kwargs"), "policy_kwargs")
    if net_arch is not None:
        policy_kwargs["net_arch"] = {"pi": list(net_arch), "vf": list(net_arch)}
    venv: Any = DummyVecEnv([lambda: observe.wrap(make_env())])
    if observe.frame_stack > 1:
        venv = VecFrameStack(venv, observe.frame_stack)
    ppo_keys = (
        "n_steps",
        "batch_size",
        "n_epochs",
        "gamma",
        "gae_lambda",
        "ent_coef",
        "vf_coef",
        "max_grad_norm",
    )
    kwargs = {k: params[k] for k in ppo_keys if k in params}
    for k in ("learning_rate", "clip_range"):
        if k in params:
            kwargs[k] = schedule(params[k], k)
    return PPO(
        params.get("policy", "MlpPolicy"),
        venv,
        policy_kwargs=policy_kwargs,
        seed=seed,
        device="cpu",
        verbose=0,
        **kwargs,
    )


def policy_mean(model: Any, observations: Any) -> Any:
    """The Gaussian policy's mean action for a batch (a torch tensor, with gradients)."""
    policy = model.policy
    features = policy.extract_features(observations, policy.pi_features_extractor)
    return policy.action_net(policy.mlp_extractor.forward_actor(features))


def imitation_loss(
    model: Any, observations: np.ndarray, actions: np.ndarray, batch_size: int = 4096
) -> float:
    """Mean squared error of the policy's mean against ``actions`` (no gradients)."""
    import torch

    if len(observations) == 0:
        return math.nan
    total = 0.0
    with torch.no_grad():
        for i in range(0, len(observations), batch_size):
            obs = torch.as_tensor(observations[i : i + batch_size])
            act = torch.as_tensor(actions[i : i + batch_size])
            total += float(((policy_mean(model, obs) - act) ** 2).sum())
    return total / (len(observations) * actions.shape[1])


def bc_fit(
    model: Any,
    observations: np.ndarray,
    actions: np.ndarray,
    *,
    epochs: int,
    batch_size: int = 256,
    learning_rate: float = 1e-3,
    seed: int = 0,
) -> list[float]:
    """Fit the policy's mean to ``actions`` (MSE, Adam), then set ``log_std``.

    Only the actor (features, policy MLP, action head) is trained; the value head is left
    as it is. Returns the mean training loss of each epoch.
    """
    import torch

    if len(observations) != len(actions) or len(observations) == 0:
        raise ValueError(
            f"bc_fit: need as many observations as actions (> 0), got "
            f"{len(observations)} and {len(actions)}"
        )
    policy = model.policy
    params = (
        list(policy.pi_features_extractor.parameters())
        + list(policy.mlp_extractor.policy_net.parameters())
        + list(policy.action_net.parameters())
    )
    optimizer = torch.optim.Adam(params, lr=learning_rate)
    obs_t = torch.as_tensor(observations, dtype=torch.float32)
    act_t = torch.as_tensor(actions, dtype=torch.float32)
    rng = np.random.default_rng(seed)
    losses = []
    policy.set_training_mode(True)
    for _ in range(epochs):
        order = torch.as_tensor(rng.permutation(len(obs_t)))
        total, batches = 0.0, 0
        for i in range(0, len(order), batch_size):
            idx = order[i : i + batch_size]
            loss = ((policy_mean(model, obs_t[idx]) - act_t[idx]) ** 2).mean()
            optimizer.zero_grad()
            loss.backward()
            optimizer.step()
            total += loss.item()
            batches += 1
        losses.append(total / batches)
    policy.set_training_mode(False)
    with torch.no_grad():
        residual = policy_mean(model, obs_t[:100_000]) - act_t[:100_000]
        rms = residual.pow(2).mean(0).sqrt().clamp_min(1e-6)
        policy.log_std.copy_(rms.log().clamp(LOG_STD_MIN, LOG_STD_MAX))
    return losses
