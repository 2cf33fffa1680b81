"""Scripted policies that act from the observation, ``info`` and the a-priori map only.

- ``vff``: :class:`VFFPolicy`, sensors only (section 3.1);
- ``hvff``: :class:`HVFFPolicy`, sensors and the known obstacles (sections 4-5), Step II as
  a survey of the VFF field's minima on the known map and Step III re-checked on the way;
- ``hvff-literal``: :class:`HVFFLiteralPolicy`, the literal reading (trap tests once, at
  the start, from the pockets of obstacle groups), kept bit for bit;
- ``hvff+``: :class:`HVFFPlusPolicy`, as ``hvff-literal``, re-planning with sensed obstacles
  on a stall (beyond the paper);
- ``vgraph-vff``: :class:`VGraphVFFPolicy`, the known map's shortest visibility-graph
  path followed by VFF, with none of HVFF's trap handling: the baseline that isolates it;
- ``oracle``: :class:`PathFollowerPolicy`, every obstacle, known or not: an upper bound that
  cheats on knowledge;
- ``ga-geisler``, ``ga-hermanu``, ``ga-sedighi``: :class:`GeislerGAPolicy`,
  :class:`HermanuGAPolicy`, :class:`SedighiGAPolicy`, the paper's Table 2
  genetic-algorithm baselines rebuilt (plan on the known map, then track);
- ``dwa``: :class:`DWAPolicy`, Fox, Burgard and Thrun's Dynamic Window Approach (1997) on
  the drive's real limits, sensors only;
- ``dwa-global``: :class:`DWAGlobalPolicy`, the same with its heading term aimed at a carrot
  on the known map's path;
- ``dwa-vo``: :class:`DWAVOPolicy`, ``dwa`` with a velocity-obstacle test against the
  moving clusters it tracks in the ranges (Fiorini and Shiller 1998), sensors only;
- ``vfh+``: :class:`VFHPlusPolicy`, Ulrich and Borenstein's VFH+ (1998) on VFF's certainty
  grid, sensors only;
- ``bug2``, ``tangent-bug``: :class:`Bug2Policy`, :class:`TangentBugPolicy`, the classic
  sensor-based escapes (Lumelsky and Stepanov 1987; Kamon, Rivlin and Rimon 1998), sensors only.

Each follows :class:`~hvff_gym.policies.base.Policy` (``reset(obs, info, *, seed=None)``,
``act(obs, info)``); :func:`hvff_gym.policies.rollout.rollout` runs one for an episode.
Each class declares what it reads and how it plans (``information``, ``planner``:
:data:`~hvff_gym.policies.base.Information`, :data:`~hvff_gym.policies.base.Planner`).
"""

from __future__ import annotations

from hvff_gym.policies.base import Policy, ScriptedPolicy
from hvff_gym.policies.bug import Bug2Policy, TangentBugPolicy
from hvff_gym.policies.dwa import DWAGlobalPolicy, DWAPolicy, DWAVOPolicy
from hvff_gym.policies.ga import GeislerGAPolicy, HermanuGAPolicy, SedighiGAPolicy
from hvff_gym.policies.hvff import (
    HVFFExtensions,
    HVFFLiteralPolicy,
    HVFFParams,
    HVFFPlusPolicy,
    HVFFPolicy,
    StallParams,
)
from hvff_gym.policies.oracle import PathFollowerPolicy
from hvff_gym.policies.vff import VFFParams, VFFPolicy
from hvff_gym.policies.vfh import VFHPlusPolicy
from hvff_gym.policies.vgraph_vff import VGraphVFFParams, VGraphVFFPolicy

SCRIPTED_POLICIES: dict[str, type[ScriptedPolicy]] = {
    cls.name: cls
    for cls in (
        VFFPolicy,
        HVFFPolicy,
        HVFFLiteralPolicy,
        HVFFPlusPolicy,
        VGraphVFFPolicy,
        PathFollowerPolicy,
        GeislerGAPolicy,
        HermanuGAPolicy,
        SedighiGAPolicy,
        DWAPolicy,
        DWAGlobalPolicy,
        DWAVOPolicy,
        VFHPlusPolicy,
        Bug2Policy,
        TangentBugPolicy,
    )
}
"""Every shipped scripted policy by its short name; build one with ``cls.from_env(env)``."""

__all__ = [
    "SCRIPTED_POLICIES",
    "Bug2Policy",
    "DWAGlobalPolicy",
    "DWAPolicy",
    "DWAVOPolicy",
    "GeislerGAPolicy",
    "HVFFExtensions",
    "HVFFLiteralPolicy",
    "HVFFParams",
    "HVFFPlusPolicy",
    "HVFFPolicy",
    "HermanuGAPolicy",
    "PathFollowerPolicy",
    "Policy",
    "ScriptedPolicy",
    "SedighiGAPolicy",
    "StallParams",
    "TangentBugPolicy",
    "VFFParams",
    "VFFPolicy",
    "VFHPlusPolicy",
    "VGraphVFFParams",
    "VGraphVFFPolicy",
]
