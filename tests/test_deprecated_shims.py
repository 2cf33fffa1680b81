"""The old module paths still work, and warn: hvff_gym.procedural, known_map, wrappers."""

from __future__ import annotations

import importlib
import subprocess
import sys

import pytest

import hvff_gym.envs.known_map
import hvff_gym.envs.wrappers
import hvff_gym.workspace.procedural


@pytest.mark.parametrize(
    "old,new,name",
    [
        ("hvff_gym.procedural", hvff_gym.workspace.procedural, "generate_workspace"),
        ("hvff_gym.procedural", hvff_gym.workspace.procedural, "PASSAGE_MARGIN_M"),
        ("hvff_gym.known_map", hvff_gym.envs.known_map, "KnownMap"),
        ("hvff_gym.wrappers", hvff_gym.envs.wrappers, "ExploringStarts"),
    ],
)
def test_a_shim_warns_and_re_exports(old: str, new: object, name: str) -> None:
    sys.modules.pop(old, None)
    with pytest.warns(
        DeprecationWarning,
        match=rf"{old} is deprecated: import .*from "
        rf"{new.__name__}",
    ):  # type: ignore[attr-defined]
        module = importlib.import_module(old)
    assert getattr(module, name) is getattr(new, name)


def test_the_package_itself_imports_no_shim() -> None:
    # A fresh interpreter, so that no other test has imported a shim already.
    code = (
        "import sys, hvff_gym, hvff_gym.bench.cli, hvff_gym.bench.runner, "
        "hvff_gym.envs.navigation, hvff_gym.envs.random_nav, hvff_gym.envs.wrappers, "
        "hvff_gym.policies, hvff_gym.render; "
        "print(sorted(m for m in sys.modules if m in SHIMS))"
    ).replace("SHIMS", repr(("hvff_gym.procedural", "hvff_gym.known_map", "hvff_gym.wrappers")))
    out = subprocess.run(
        [sys.executable, "-W", "error::DeprecationWarning", "-c", code],
        capture_output=True,
        text=True,
        timeout=120,
        check=True,
    )
    assert out.stdout.strip() == "[]"
