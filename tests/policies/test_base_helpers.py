"""ScriptedPolicy's shared helpers: checked_params and capped_speeds."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

import gymnasium as gym
import pytest

import hvff_gym  # noqa: F401 - registers the envs
from hvff_gym.envs.known_map import KnownMap
from hvff_gym.policies import hvff
from hvff_gym.policies.base import ScriptedPolicy
from hvff_gym.policies.bug import Bug2Params, Bug2Policy, TangentBugParams, TangentBugPolicy
from hvff_gym.policies.dwa import DWAGlobalPolicy
from hvff_gym.policies.dwa.params import CarrotParams, DWAParams
from hvff_gym.policies.vff import VFFParams, VFFPolicy
from hvff_gym.policies.vfh import VFHPlusParams, VFHPlusPolicy


@dataclasses.dataclass(frozen=True)
class _Params:
    gain: float = 1.0


class _Policy(ScriptedPolicy):
    name = "test-helper"


@pytest.fixture(scope="module")
def known_map() -> KnownMap:
    env = gym.make("HVFF-SPSet01-v0")
    try:
        km = getattr(env.unwrapped, "known_map", None)
    finally:
        env.close()
    assert isinstance(km, KnownMap)
    return km


def test_checked_params_defaults_passes_through_and_names_the_policy(known_map: KnownMap) -> None:
    policy = _Policy(known_map)
    assert policy.checked_params(None, _Params) == _Params()
    given = _Params(gain=2.0)
    assert policy.checked_params(given, _Params) is given
    with pytest.raises(
        TypeError,
        match=r"_Policy\(weights=\.\.\.\) must be a _Params, got dict; build one with _Params",
    ):
        policy.checked_params({"gain": 2.0}, _Params, "weights")


@pytest.mark.parametrize(
    ("build", "message"),
    [
        (lambda km: VFFPolicy(km, VFHPlusParams()), r"VFFPolicy\(params=\.\.\.\) must be a VFFP"),
        (lambda km: VFHPlusPolicy(km, VFFParams()), r"VFHPlusPolicy\(params=.*VFHPlusParams"),
        (lambda km: DWAGlobalPolicy(km, CarrotParams()), r"DWAGlobalPolicy\(params=.*DWAParams"),
        (
            lambda km: DWAGlobalPolicy(km, DWAParams(), DWAParams()),
            r"DWAGlobalPolicy\(carrot=\.\.\.\) must be a CarrotParams, got DWAParams",
        ),
        (lambda km: Bug2Policy(km, TangentBugParams()), r"Bug2Policy\(params=.*Bug2Params"),
        (
            lambda km: TangentBugPolicy(km, Bug2Params()),
            r"TangentBugPolicy\(params=\.\.\.\) must be a TangentBugParams, got Bug2Params",
        ),
        (
            lambda km: hvff.HVFFLiteralPolicy(km, VFFParams()),  # type: ignore[arg-type]
            r"HVFFLiteralPolicy\(params=\.\.\.\) must be a HVFFParams, got VFFParams",
        ),
        (
            lambda km: hvff.HVFFPolicy(km, hvff.HVFFParams(), hvff.StallParams()),  # type: ignore[arg-type]
            r"HVFFPolicy\(extensions=\.\.\.\) must be a HVFFExtensions, got StallParams",
        ),
        (
            lambda km: hvff.HVFFPlusPolicy(km, None, None, hvff.HVFFExtensions()),  # type: ignore[arg-type]
            r"HVFFPlusPolicy\(stall=\.\.\.\) must be a StallParams, got HVFFExtensions",
        ),
    ],
)
def test_policies_reject_the_wrong_parameters(
    known_map: KnownMap, build: Callable[[KnownMap], object], message: str
) -> None:
    with pytest.raises(TypeError, match=message):
        build(known_map)


def test_capped_speeds_never_exceed_the_drive(known_map: KnownMap) -> None:
    policy = _Policy(known_map)
    v_drive = known_map.drive.max_wheel_speed_mps
    omega_drive = known_map.max_turn_rate_rad_s
    assert policy.capped_speeds(None, None) == (v_drive, omega_drive)
    assert policy.capped_speeds(0.5 * v_drive, 0.25 * omega_drive) == (
        0.5 * v_drive,
        0.25 * omega_drive,
    )
    assert policy.capped_speeds(10.0 * v_drive, 10.0 * omega_drive) == (v_drive, omega_drive)


def test_vff_and_vfh_read_their_speed_caps_and_grid(known_map: KnownMap) -> None:
    v_drive = known_map.drive.max_wheel_speed_mps
    vff = VFFPolicy(known_map, VFFParams(max_speed_mps=0.3 * v_drive, cell_m=0.2))
    vfh = VFHPlusPolicy(known_map, VFHPlusParams(max_turn_rate_rad_s=0.5))
    assert vff._v_max == 0.3 * v_drive and vff._omega_max == known_map.max_turn_rate_rad_s
    assert vfh._v_max == v_drive and vfh._omega_max == min(0.5, known_map.max_turn_rate_rad_s)
    assert vff.grid.cell_m == 0.2 and vff.grid.max_beam_m == known_map.sensor.max_range_m
    assert vfh.grid.max_value == VFHPlusParams().certainty_max
