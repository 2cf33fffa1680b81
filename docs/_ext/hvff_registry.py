"""Sphinx extension: tables read from the registries when the docs are built.

- ``hvff-env-ids``: every registered env id, from Gymnasium's registry (``import hvff_gym``
  registers the ids), so the Environments page can never list an id that does not exist or
  miss one that does.
- ``hvff-policies``: every policy name ``hvff-bench --policies`` accepts (the scripted ones
  of :data:`hvff_gym.policies.SCRIPTED_POLICIES` and the shipped learned ones), with the
  class behind it and the information track and planner that class declares.
- ``hvff-policy-track NAME``: one policy's class, track and planner as a line of text, for
  the policy's own section.
- ``hvff-suites``: every ``hvff-bench --suite`` with its version, tasks and trials, from
  :data:`hvff_gym.bench.suites.SUITES`.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from docutils import nodes
from sphinx.application import Sphinx
from sphinx.util.docutils import SphinxDirective


def registered_ids() -> list[tuple[str, str, str]]:
    """``(id, step limit, what it is)`` for every id :func:`hvff_gym.envs.register_envs`
    registers, in its order."""
    import gymnasium as gym

    from hvff_gym.envs import BARN_ENV_ID, CUSTOM_ENV_ID, RANDOM_ENV_ID, register_envs
    from hvff_gym.workspace import load_workspace, moving_workspace_names

    moving = {f"HVFF-{name}-v0" for name in moving_workspace_names()}
    rows = []
    for ident in register_envs():
        spec = gym.spec(ident)
        limit = (
            "set by the env" if spec.max_episode_steps is None else f"{spec.max_episode_steps:,}"
        )
        if ident == CUSTOM_ENV_ID:
            what = "any workspace: ``workspace=`` a shipped name, a file or a ``Workspace``"
        elif ident == RANDOM_ENV_ID:
            what = "a new procedural workspace every reset (``procedural=``)"
        elif ident == BARN_ENV_ID:
            what = "BARN's 300 worlds, ``world=`` 0..299"
        else:
            name = ident.removeprefix("HVFF-").removesuffix("-v0")
            ws = load_workspace(name)
            kind = "moving obstacles" if ident in moving else "static"
            n = len(ws.obstacles)
            what = f"workspace ``{name}`` ({kind}, {n} obstacle{'' if n == 1 else 's'})"
        rows.append((ident, limit, what))
    return rows


def policy_rows() -> list[tuple[str, str, str, str]]:
    """``(name, class, information track, planner)`` for every policy name that
    ``hvff-bench --policies`` accepts, scripted ones first, as its registry lists them."""
    from hvff_gym.bench.registry import (
        SENSORS_ONLY_LEARNED,
        SHIPPED_LEARNED,
        policy_class,
        policy_track,
    )
    from hvff_gym.policies import SCRIPTED_POLICIES

    rows = []
    for name in [*SCRIPTED_POLICIES, *SHIPPED_LEARNED, *SENSORS_ONLY_LEARNED]:
        cls = policy_class(name)
        track = policy_track(name)
        qualified = "-" if cls is None else f"{cls.__module__}.{cls.__qualname__}"
        rows.append((name, qualified, track.information, track.planner))
    return rows


class PoliciesDirective(SphinxDirective):
    """``.. hvff-policies::``: a table of every policy name (name, class, track, planner)."""

    has_content = False

    def run(self) -> list[nodes.Node]:
        """Build the table node."""
        rows = [(f"``{n}``", f"``{c}``", i, p) for n, c, i, p in policy_rows()]
        return [_table(("name", "class", "information track", "planner"), rows, (15, 50, 15, 10))]


class PolicyTrackDirective(SphinxDirective):
    """``.. hvff-policy-track:: NAME``: "Class ..., track ..., planner ..." for one policy."""

    required_arguments = 1
    has_content = False

    def run(self) -> list[nodes.Node]:
        """Build the paragraph, or fail the build for a name the registry does not know."""
        wanted = self.arguments[0]
        for name, cls, information, planner in policy_rows():
            if name == wanted:
                para = nodes.paragraph()
                para += nodes.strong(text="Class ")
                para += nodes.literal(text=cls)
                para += nodes.Text("; ")
                para += nodes.strong(text="information track ")
                para += nodes.literal(text=information)
                para += nodes.Text("; ")
                para += nodes.strong(text="planner ")
                para += nodes.literal(text=planner)
                para += nodes.Text(" (declared by the class; ")
                para += nodes.literal(text=f"hvff-bench --policies {name}")
                para += nodes.Text(" runs it).")
                return [para]
        raise self.error(f"hvff-policy-track: no policy named {wanted!r} in the registry")


class SuitesDirective(SphinxDirective):
    """``.. hvff-suites::``: a table of the benchmark's suites (name, version, tasks, trials)."""

    has_content = False

    def run(self) -> list[nodes.Node]:
        """Build the table node."""
        from hvff_gym.bench.suites import SUITES

        rows = [
            (f"``{name}``", str(s.version), s.description, str(s.trials))
            for name, s in SUITES.items()
        ]
        return [_table(("suite", "version", "tasks", "trials"), rows, (15, 10, 65, 10))]


def _table(
    header: tuple[str, ...], rows: Sequence[tuple[str, ...]], widths: tuple[int, ...]
) -> nodes.table:
    """A docutils table of ``header`` and ``rows``; ````x```` in a cell is a literal."""
    table = nodes.table()
    group = nodes.tgroup(cols=len(header))
    table += group
    for width in widths:
        group += nodes.colspec(colwidth=width)
    thead = nodes.thead()
    group += thead
    thead += _row(header)
    tbody = nodes.tbody()
    group += tbody
    for row in rows:
        tbody += _row(row)
    return table


def _row(cells: tuple[str, ...]) -> nodes.row:
    """One table row; ````x```` in a cell becomes a literal."""
    row = nodes.row()
    for text in cells:
        entry = nodes.entry()
        para = nodes.paragraph()
        for j, part in enumerate(text.split("``")):
            if part:
                para += nodes.literal(text=part) if j % 2 else nodes.Text(part)
        entry += para
        row += entry
    return row


class EnvIdsDirective(SphinxDirective):
    """``.. hvff-env-ids::``: a table of the registered ids (id, step limit, what)."""

    has_content = False

    def run(self) -> list[nodes.Node]:
        """Build the table node."""
        rows = [(f"``{ident}``", limit, what) for ident, limit, what in registered_ids()]
        return [_table(("id", "max_episode_steps", "what it is"), rows, (30, 15, 55))]


def setup(app: Sphinx) -> dict[str, Any]:
    """Register the directive."""
    app.add_directive("hvff-env-ids", EnvIdsDirective)
    app.add_directive("hvff-policies", PoliciesDirective)
    app.add_directive("hvff-policy-track", PolicyTrackDirective)
    app.add_directive("hvff-suites", SuitesDirective)
    return {"version": "1", "parallel_read_safe": True, "parallel_write_safe": True}
