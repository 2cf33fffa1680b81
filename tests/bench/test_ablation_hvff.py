"""benchmarks/ablation_hvff.py: what each variant switches off, and the table it prints."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path
from types import ModuleType

import gymnasium as gym
import pytest

import hvff_gym  # noqa: F401  (registers the envs)
from hvff_gym.policies import HVFFLiteralPolicy, HVFFPolicy

SCRIPT = Path(__file__).resolve().parents[2] / "benchmarks" / "ablation_hvff.py"


@pytest.fixture(scope="module")
def ablation() -> ModuleType:
    spec = importlib.util.spec_from_file_location("ablation_hvff", SCRIPT)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules["ablation_hvff"] = module  # dataclasses look their module up
    spec.loader.exec_module(module)
    return module


def test_each_variant_switches_off_what_its_name_says(ablation: ModuleType) -> None:
    env = gym.make("HVFF-Fig2-UTrap-v0")
    switches = ablation.SWITCHES
    for variant in ablation.VARIANTS:
        policy = ablation.make_policy(variant, env)
        assert policy.hvff_params.virtual_obstacle == ("-vo" not in variant.split())
        if variant.startswith("hvff-literal"):
            assert type(policy) is HVFFLiteralPolicy
            continue
        assert isinstance(policy, HVFFPolicy)
        on = {k for k in switches if getattr(policy.ext, k)}
        if variant == "none":
            assert on == set()
        elif variant.startswith("+"):
            assert on == {variant[1:]}
        else:
            off = {w[1:] for w in variant.split() if w.startswith("-")} - {"vo"}
            assert on == set(switches) - off
    with pytest.raises(ValueError, match="unknown variant"):
        ablation.make_policy("hvff+", env)


def test_table_rows(ablation: ModuleType) -> None:
    o = ablation.Outcome
    outcomes = [
        o("A", v, success, stalls, fallback)
        for v in ablation.VARIANTS
        for success, stalls, fallback in ((True, 0, 0), (False, 3, 12))
    ] + [o("B", v, True, 1, 0) for v in ablation.VARIANTS]
    lines = ablation.table(outcomes, ["A", "B"])
    assert lines[0] == "| variant | A | B | all | stalls/ep | fallback ep |"
    assert len(lines) == 2 + len(ablation.VARIANTS)
    # A: 1 of 2, B: 1 of 1, all 2 of 3; (0 + 3 + 1) / 3 stalls; one episode fell back.
    assert lines[2] == "| hvff-literal | 50 | 100 | 66.7 | 1.33 | 1 |"


def test_variants_option_keeps_the_table_order_and_refuses_unknown_rows(
    ablation: ModuleType,
) -> None:
    assert ablation.parse_variants(None) == ablation.VARIANTS
    assert ablation.parse_variants("chain") == ablation.CHAIN_ROWS
    assert "hvff -shortest_chain -grid_fallback" in ablation.CHAIN_ROWS
    assert "none" not in ablation.CHAIN_ROWS
    # order of the table, not of the option; spaces inside a name normalised
    assert ablation.parse_variants("hvff  -vo,hvff-literal") == ("hvff-literal", "hvff -vo")
    with pytest.raises(ValueError, match="unknown variant 'hvff -fast'"):
        ablation.parse_variants("hvff,hvff -fast")
    with pytest.raises(ValueError, match="unknown variant"):
        ablation.parse_variants(",")


def test_table_prints_only_the_chosen_rows(ablation: ModuleType) -> None:
    outcomes = [
        ablation.Outcome("A", "hvff", True, 0, 0),
        ablation.Outcome("A", "hvff -vo", False, 1, 3),
    ]
    lines = ablation.table(outcomes, ["A"], ("hvff", "hvff -vo"))
    assert lines[2:] == ["| hvff | 100 | 100.0 | 0.00 | 0 |", "| hvff -vo | 0 | 0.0 | 1.00 | 1 |"]


def test_procedural_maps_default_to_hvff_benchs_families(ablation: ModuleType) -> None:
    from hvff_gym.bench.families import DEFAULT_FAMILIES, PARTIAL_FAMILIES

    assert ablation.procedural_families(None) == list(DEFAULT_FAMILIES)
    assert not set(PARTIAL_FAMILIES) & set(ablation.procedural_families(None))
    assert ablation.procedural_families("unknown-trap,convex") == ["unknown-trap", "convex"]
