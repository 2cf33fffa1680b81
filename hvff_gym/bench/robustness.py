"""Robustness over many workspaces (``hvff-bench --procedural``): rate, CVaR-10 %, failures.

Over N seeded workspaces a mean success rate hides where a policy breaks, so each policy is
also scored as JaxNav reports it: the mean success over the worst 10 % of workspaces
(CVaR-10 %; ``ceil(0.1 N)`` workspaces), and every workspace with a failed trial is listed
with its family and seed, so it can be rebuilt with
:func:`hvff_gym.bench.families.family_workspace`. Rates are given separately for the tuning
and the held-out split (:func:`hvff_gym.bench.families.is_held_out`).
"""

from __future__ import annotations

import math
from typing import Any

from hvff_gym.bench.families import family_of, is_held_out
from hvff_gym.bench.registry import order_by_track, policy_track

CVAR_FRACTION = 0.1
"""Share of the worst workspaces that CVaR averages over (JaxNav's 10 %)."""


def cvar(rates: list[float], fraction: float = CVAR_FRACTION) -> float | None:
    """Mean of the worst ``ceil(fraction * len(rates))`` rates; None for no rates."""
    if not rates:
        return None
    k = max(1, math.ceil(fraction * len(rates)))
    return float(sum(sorted(rates)[:k]) / k)


def _scores(cells: list[tuple[str, dict[str, Any]]]) -> dict[str, Any]:
    rates = [m["success_rate"] for _, m in cells]
    return {
        "workspaces": len(cells),
        "success_rate": float(sum(rates) / len(rates)) if rates else None,
        "workspaces_all_success": sum(m["successes"] == m["trials"] for _, m in cells),
        "cvar10_success_rate": cvar(rates),
        "errors": sum(m.get("errors", 0) for _, m in cells),
    }


def summarise(summary: dict[str, dict[str, dict[str, Any]]], policies: list[str]) -> dict[str, Any]:
    """``summary.json``'s ``procedural`` entry: per policy overall, per split, per family and
    split, and the failures (``{workspace, family, seed, split, successes, trials, errors}``).

    An episode that raised (an ``error`` row) counts as a failed trial, as in the success
    rate, and is counted in ``errors`` (per policy, split and family, and per failure), so a
    crash is never read as a navigation failure."""
    out: dict[str, Any] = {"cvar_fraction": CVAR_FRACTION, "policies": {}}
    for policy in policies:
        cells = [(w, cells[policy]) for w, cells in summary.items()]
        splits: dict[str, list[tuple[str, dict[str, Any]]]] = {"tuning": [], "held-out": []}
        families: dict[str, dict[str, list[tuple[str, dict[str, Any]]]]] = {}
        failures = []
        for name, m in cells:
            family, seed = family_of(name)
            split = "held-out" if is_held_out(family, seed) else "tuning"
            splits[split].append((name, m))
            families.setdefault(family, {"tuning": [], "held-out": []})[split].append((name, m))
            if m["successes"] < m["trials"]:
                failures.append(
                    {
                        "workspace": name,
                        "family": family,
                        "seed": seed,
                        "split": split,
                        "successes": m["successes"],
                        "trials": m["trials"],
                        "errors": m.get("errors", 0),
                    }
                )
        out["policies"][policy] = {
            **_scores(cells),
            "splits": {k: _scores(v) for k, v in splits.items()},
            "families": {f: {k: _scores(v) for k, v in d.items()} for f, d in families.items()},
            "failures": failures,
        }
    return out


def _pct(rate: float | None) -> str:
    return "-" if rate is None else f"{100.0 * rate:.1f}"


def markdown(robust: dict[str, Any]) -> str:
    """The ``metrics.md`` section of :func:`summarise`."""
    lines = [
        "",
        "## Procedural workspaces",
        "",
        "Success rate over workspaces (mean of per-workspace rates), CVaR-10 % (mean of "
        "the worst 10 % of workspaces), workspaces where every trial succeeded; policies "
        "grouped by track (what each reads, as above).",
        "",
        "| policy | track | family | split | workspaces | success [%] | CVaR-10 % [%] "
        "| all trials ok |",
        "|---|---|---|---|---:|---:|---:|---:|",
    ]
    for policy in order_by_track(list(robust["policies"])):
        p = robust["policies"][policy]
        track = policy_track(policy).information
        rows = [("all", "all", p)] + [("all", k, v) for k, v in p["splits"].items()]
        for family, d in p["families"].items():
            rows += [(family, k, v) for k, v in d.items()]
        for family, split, s in rows:
            if s["workspaces"]:
                lines.append(
                    f"| {policy} | {track} | {family} | {split} | {s['workspaces']} "
                    f"| {_pct(s['success_rate'])} | {_pct(s['cvar10_success_rate'])} "
                    f"| {s['workspaces_all_success']} |"
                )
    lines += ["", "Failures (workspace: successes/trials, and the episodes that raised):", ""]
    for policy in order_by_track(list(robust["policies"])):
        p = robust["policies"][policy]
        shown = (
            ", ".join(
                f"{f['workspace']} {f['successes']}/{f['trials']}"
                + (f" ({f['errors']} raised)" if f.get("errors") else "")
                for f in p["failures"]
            )
            or "none"
        )
        raised = (
            f" ({p['errors']} episodes raised: see episodes.csv's error)" if p["errors"] else ""
        )
        lines.append(f"- {policy}: {shown}{raised}")
    return "\n".join(lines) + "\n"
