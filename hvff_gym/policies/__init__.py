"""Scripted policies that act from the observation, ``info`` and the a-priori map only."""

from hvff_gym.policies.base import Policy, ScriptedPolicy

__all__ = ["Policy", "ScriptedPolicy"]
