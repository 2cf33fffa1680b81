"""Genetic-algorithm path planners of the paper's Table 2, rebuilt: Geisler and Manikas
(2002, :mod:`~hvff_gym.policies.ga.geisler`) and Sedighi et al. (2004,
:mod:`~hvff_gym.policies.ga.sedighi`), planning on the known map's grid
(:mod:`~hvff_gym.policies.ga.grid`) and driven by :mod:`~hvff_gym.policies.ga.policy`."""

from __future__ import annotations

from hvff_gym.policies.ga.geisler import GAResult, GeislerParams, monotone_path_exists, plan_geisler
from hvff_gym.policies.ga.grid import PlanningGrid, planning_grid
from hvff_gym.policies.ga.policy import GAPolicy, GeislerGAPolicy, SedighiGAPolicy
from hvff_gym.policies.ga.sedighi import SedighiParams, plan_sedighi

__all__ = ["GAPolicy", "GAResult", "GeislerGAPolicy", "GeislerParams", "PlanningGrid",
           "SedighiGAPolicy", "SedighiParams", "monotone_path_exists", "plan_geisler",
           "plan_sedighi", "planning_grid"]
