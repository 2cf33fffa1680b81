"""Genetic-algorithm path planners of the paper's Table 2, rebuilt: Geisler and Manikas
(2002, :mod:`~hvff_gym.policies.ga.geisler`), Hermanu et al. (2004,
:mod:`~hvff_gym.policies.ga.hermanu`) and Sedighi et al. (2004,
:mod:`~hvff_gym.policies.ga.sedighi`), three encodings run by one evolve loop
(:mod:`~hvff_gym.policies.ga.evolve`), planning on the known map's grid
(:mod:`~hvff_gym.policies.ga.grid`) and driven by :mod:`~hvff_gym.policies.ga.policy`."""

from __future__ import annotations

from hvff_gym.policies.ga.evolve import (
    Encoding,
    Evolution,
    GAParams,
    GAResult,
    GASizes,
    Pairing,
    check_ga_sizes,
    evolve,
    evolve_path,
    tournament,
)
from hvff_gym.policies.ga.geisler import GeislerParams, monotone_path_exists, plan_geisler
from hvff_gym.policies.ga.grid import PlanningGrid, planning_grid
from hvff_gym.policies.ga.hermanu import (
    HermanuGAPolicy,
    HermanuParams,
    HermanuResult,
    orientations_feasible,
    plan_hermanu,
)
from hvff_gym.policies.ga.policy import GAPolicy, GeislerGAPolicy, SedighiGAPolicy
from hvff_gym.policies.ga.sedighi import SedighiParams, plan_sedighi
from hvff_gym.policies.ga.values import ValueParams

__all__ = [
    "Encoding",
    "Evolution",
    "GAParams",
    "GAPolicy",
    "GAResult",
    "GASizes",
    "GeislerGAPolicy",
    "GeislerParams",
    "HermanuGAPolicy",
    "HermanuParams",
    "HermanuResult",
    "Pairing",
    "PlanningGrid",
    "SedighiGAPolicy",
    "SedighiParams",
    "ValueParams",
    "check_ga_sizes",
    "evolve",
    "evolve_path",
    "monotone_path_exists",
    "orientations_feasible",
    "plan_geisler",
    "plan_hermanu",
    "plan_sedighi",
    "planning_grid",
    "tournament",
]
