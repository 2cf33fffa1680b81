"""The recurrent student's network (torch): what ``il-sensors`` runs, and what trains it.

Imported only when a recurrent student is built or loaded
(:class:`hvff_gym.policies.learned.RecurrentStudentPolicy`), so importing
:mod:`hvff_gym.policies` never imports torch. The architecture is plain data
(:class:`RecurrentArch`, saved as ``architecture.json``) and the weights a ``state_dict``
(``model.pt``, read with ``torch.load(weights_only=True)``): loading runs no pickle.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, fields
from typing import Any

import torch
from torch import nn

AUX_CLASSES = 3
"""Auxiliary head's classes: the expert's mode (motion to goal, boundary following with
the obstacle on the left, on the right)."""


@dataclass(frozen=True)
class RecurrentArch:
    """The recurrent student's architecture (``architecture.json``).

    Attributes:
        obs_dim: Length of the observation vector (the env's; 29 with 24 rays).
        embed_dim: Width of the per-step encoder (``Linear`` + ``tanh``).
        hidden_dim: Width of the GRU state.
        head_dim: Width of the action head's hidden layer (it reads the GRU output and
            the encoder's, so reactive features need not pass through the memory).
        action_dim: Length of the action (2 wheel commands in ``[-1, 1]``).
        aux_classes: Classes of the auxiliary head (training only; 0: none).
    """

    obs_dim: int
    embed_dim: int = 128
    hidden_dim: int = 128
    head_dim: int = 128
    action_dim: int = 2
    aux_classes: int = AUX_CLASSES

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            least = 0 if f.name == "aux_classes" else 1
            if not (isinstance(value, int) and value >= least):
                raise ValueError(f"RecurrentArch.{f.name} must be an int >= {least}, got {value!r}")

    def to_dict(self) -> dict[str, Any]:
        """The architecture as JSON."""
        return {"kind": "gru", **asdict(self)}

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> RecurrentArch:
        """Inverse of :meth:`to_dict` (refuses an unknown kind or key)."""
        data = dict(data)
        kind = data.pop("kind", "gru")
        if kind != "gru":
            raise ValueError(f"RecurrentArch: unknown kind {kind!r}; this runtime knows 'gru'")
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(data) - known)
        if unknown:
            raise ValueError(
                f"RecurrentArch: unknown key(s) {unknown} in the architecture; known: "
                f"{sorted(known)}"
            )
        return cls(**data)


class RecurrentStudentNet(nn.Module):
    """Encoder, one GRU layer, a ``tanh`` action head and an auxiliary mode head.

    ``forward`` takes a batch of sequences ``(B, T, obs_dim)`` and a state ``(1, B,
    hidden_dim)`` (None: zeros, an episode's start) and returns the actions ``(B, T,
    action_dim)`` in ``(-1, 1)``, the auxiliary logits ``(B, T, aux_classes)`` and the
    final state.
    """

    def __init__(self, arch: RecurrentArch) -> None:
        super().__init__()
        self.arch = arch
        self.encoder = nn.Sequential(nn.Linear(arch.obs_dim, arch.embed_dim), nn.Tanh())
        self.gru = nn.GRU(arch.embed_dim, arch.hidden_dim, batch_first=True)
        self.head = nn.Sequential(
            nn.Linear(arch.hidden_dim + arch.embed_dim, arch.head_dim),
            nn.Tanh(),
            nn.Linear(arch.head_dim, arch.action_dim),
        )
        self.aux = nn.Linear(arch.hidden_dim, max(arch.aux_classes, 1))

    def forward(
        self, obs: torch.Tensor, state: torch.Tensor | None = None
    ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """Actions, auxiliary logits and the final GRU state of ``obs`` from ``state``."""
        z = self.encoder(obs)
        out, last = self.gru(z, state)
        action = torch.tanh(self.head(torch.cat([out, z], dim=-1)))
        return action, self.aux(out), last


def build_net(arch: RecurrentArch, state_dict: dict[str, torch.Tensor] | None = None) -> Any:
    """The network of ``arch`` (with ``state_dict``'s weights, if given), in eval mode."""
    net = RecurrentStudentNet(arch)
    if state_dict is not None:
        net.load_state_dict(state_dict)
    return net.eval()
