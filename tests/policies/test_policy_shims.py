"""The deprecated module paths of the policies: each warns, names its new home, and still works."""

from __future__ import annotations

import sys
import warnings
from types import ModuleType

import numpy as np
import pytest

import hvff_gym
from hvff_gym.envs.known_map import KnownMap
from hvff_gym.policies import hvff, vff
from hvff_gym.policies.vff import _grid_kernel
from hvff_gym.sim.config import DriveConfig, RangeSensorConfig


def _import_fresh(name: str) -> tuple[ModuleType, list[warnings.WarningMessage]]:
    """Import ``name`` anew from a stand-in importer file; return it and its warnings."""
    sys.modules.pop(name, None)
    namespace: dict[str, object] = {}
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        exec(compile(f"import {name} as shim", "shim_importer.py", "exec"), namespace)
    module = namespace["shim"]
    assert isinstance(module, ModuleType)
    return module, caught


@pytest.mark.parametrize(
    ("old", "new"),
    [
        ("hvff_gym.policies.certainty_grid", "hvff_gym.policies.vff"),
        ("hvff_gym.policies._grid_kernel", "hvff_gym.policies.vff._grid_kernel"),
        ("hvff_gym.policies.virtual", "hvff_gym.policies.hvff"),
    ],
)
def test_shim_warns_once_naming_the_new_module_at_the_importer(old: str, new: str) -> None:
    _, caught = _import_fresh(old)
    deprecations = [w for w in caught if issubclass(w.category, DeprecationWarning)]
    assert len(deprecations) == 1
    (warning,) = deprecations
    assert old in str(warning.message) and new in str(warning.message)
    # stacklevel=2: the warning points at the importing line, not at the shim.
    assert warning.filename == "shim_importer.py"


def test_certainty_grid_shim_still_works() -> None:
    shim, _ = _import_fresh("hvff_gym.policies.certainty_grid")
    assert shim.CertaintyGrid is vff.CertaintyGrid
    grid = shim.CertaintyGrid((2.0, 1.0), cell_m=0.1)
    # One beam from (0.05, 0.55) hitting at (1.05, 0.55): cell (5, 10) gains 3.
    grid.update((0.05, 0.55), np.array([[1.05, 0.55]]), np.array([True]))
    assert grid.values[5, 10] == 3 and grid.values.sum() == 3


def test_grid_kernel_shim_still_works() -> None:
    shim, _ = _import_fresh("hvff_gym.policies._grid_kernel")
    assert shim.update_grid is _grid_kernel.update_grid


def test_virtual_shim_still_works_and_points_to_free_space_for_removed_checks() -> None:
    shim, _ = _import_fresh("hvff_gym.policies.virtual")
    for name in shim.__all__:
        assert getattr(shim, name) is getattr(hvff, name)
    ws = hvff_gym.load_workspace("Fig2-UTrap")
    km = KnownMap.from_workspace(ws, RangeSensorConfig(), DriveConfig(), 0.3)
    (pocket,) = shim.find_pockets(km)
    assert pocket.mouth == ((6.5, 6.5), (9.5, 6.5))
    for removed in ("is_visible", "clearance"):
        with pytest.raises(AttributeError, match=r"FreeSpace\.from_scene"):
            getattr(shim, removed)
    with pytest.raises(AttributeError, match="no attribute 'nonsense'"):
        _ = shim.nonsense


def test_packages_keep_the_old_import_names() -> None:
    from hvff_gym.policies.hvff import (
        HVFFLiteralPolicy,
        HVFFParams,
        HVFFPlusPolicy,
        HVFFPolicy,
        StallParams,
    )
    from hvff_gym.policies.vff import VFFParams, VFFPolicy

    # hvff+ re-plans on top of hvff, which extends the literal reading.
    assert issubclass(HVFFPlusPolicy, HVFFPolicy)
    assert issubclass(HVFFPolicy, HVFFLiteralPolicy) and issubclass(HVFFPolicy, VFFPolicy)
    assert HVFFParams().vff == VFFParams() and StallParams().sensed_certainty == 6
    assert (HVFFPolicy.name, HVFFPlusPolicy.name, VFFPolicy.name) == ("hvff", "hvff+", "vff")
