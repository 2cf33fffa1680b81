"""The README and the documentation pages against the code they describe (no browser, no build).

The README is the landing page: short, with every policy and env family in its tables and
every link resolving to a page (and heading) of the site. The site's pages hold what the
README held before; what tests used to check against the README is checked here against
the page it moved to.
"""

from __future__ import annotations

import importlib.util
import json
import re
import sys
from pathlib import Path
from types import ModuleType

import pytest

from hvff_gym.bench.registry import SENSORS_ONLY_LEARNED, SHIPPED_LEARNED, policy_track
from hvff_gym.envs import register_envs
from hvff_gym.policies import SCRIPTED_POLICIES

ROOT = Path(__file__).resolve().parents[2]
DOCS = ROOT / "docs"
README = ROOT / "README.md"
MAX_README_LINES = 200
EVERY_POLICY = [*SCRIPTED_POLICIES, *SHIPPED_LEARNED, *SENSORS_ONLY_LEARNED]


def _slug(heading: str) -> str:
    """The anchor MyST gives a heading (``myst_heading_anchors``), GitHub's rule."""
    text = heading.strip().lower().replace("`", "")
    return re.sub(r"[^\w\- ]", "", text).replace(" ", "-")


def _anchors(page: Path) -> set[str]:
    """The heading anchors of a Markdown page (levels 1-3, outside code fences), those of
    the files it includes (```` ```{include} ````) among them."""
    found, fence = set(), False
    for line in page.read_text().splitlines():
        included = re.match(r"^```\{include\} (\S+)", line)
        if included:
            found |= _anchors(page.parent / included.group(1))
        if line.startswith("```"):
            fence = not fence
        match = re.match(r"^#{1,3} (.+)$", line)
        if match and not fence:
            found.add(_slug(match.group(1)))
    return found


def _links(text: str) -> list[str]:
    """Relative link targets of Markdown ``[text](target)`` links (no URLs)."""
    return [t for t in re.findall(r"\]\(([^)\s]+)\)", text) if "://" not in t]


def _table_rows(text: str, header: str) -> list[list[str]]:
    """The body rows of the Markdown table whose header row starts with ``header``."""
    lines = text.splitlines()
    start = next(k for k, line in enumerate(lines) if line.startswith(header))
    rows = []
    for line in lines[start + 2 :]:
        if not line.startswith("|"):
            break
        rows.append([c.strip() for c in line.strip().strip("|").split("|")])
    return rows


def _load_test_module(relative: str) -> ModuleType:
    """A test module of the suite by path (the tests are not a package; its folder goes on
    ``sys.path`` while it loads, as pytest's rootdir-relative import puts it)."""
    path = ROOT / relative
    spec = importlib.util.spec_from_file_location(f"_docs_{path.stem}", path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.path.insert(0, str(path.parent))
    try:
        spec.loader.exec_module(module)
    finally:
        sys.path.remove(str(path.parent))
    return module


def test_readme_fits_on_a_screen_or_two() -> None:
    lines = README.read_text().splitlines()
    assert len(lines) <= MAX_README_LINES, f"README.md has {len(lines)} lines"


def test_readme_links_resolve_to_files_and_headings() -> None:
    links = _links(README.read_text())
    assert any(t.startswith("docs/") for t in links)
    for target in links:
        path, _, anchor = target.partition("#")
        assert (ROOT / path).exists(), f"README links to a missing file: {target}"
        if anchor:
            assert anchor in _anchors(ROOT / path), f"README links to a missing heading: {target}"


def test_docs_pages_link_to_existing_pages_and_headings() -> None:
    pages = sorted(DOCS.glob("*.md"))
    assert len(pages) >= 10
    for page in pages:
        for target in _links(page.read_text()):
            path, _, anchor = target.partition("#")
            resolved = page if not path else (page.parent / path)
            assert resolved.exists(), f"{page.name} links to a missing file: {target}"
            if anchor and resolved.suffix == ".md":
                assert anchor in _anchors(resolved), f"{page.name}: no heading for {target}"


def test_readme_policy_table_names_every_policy_with_its_declared_track() -> None:
    rows = _table_rows(README.read_text(), "| name | track |")
    listed = {name: row[1] for row in rows for name in re.findall(r"`([^`]+)`", row[0])}
    assert sorted(listed) == sorted(EVERY_POLICY)
    for name, track in listed.items():
        assert track == policy_track(name).information, name


def test_readme_env_table_covers_every_registered_id() -> None:
    rows = _table_rows(README.read_text(), "| id | what |")
    patterns = [
        re.escape(i).replace(re.escape("<workspace>"), r"[\w-]+")
        for row in rows
        for i in re.findall(r"`([^`]+)`", row[0])
    ]
    for env_id in register_envs():
        assert any(re.fullmatch(p, env_id) for p in patterns), f"{env_id} not in README"


def test_summary_schema_on_the_benchmark_page_names_every_documented_key() -> None:
    # tests/bench/test_bench_cli.py's AGGREGATE_KEYS were the README's; the schema moved
    # to docs/benchmark.md.
    documented = _load_test_module("tests/bench/test_bench_cli.py").AGGREGATE_KEYS
    page = (DOCS / "benchmark.md").read_text()
    schema = page[page.index('{"format": "hvff-bench-summary/1"') :]
    schema = schema[: schema.index("```")]
    missing = sorted(k for k in documented if f'"{k}"' not in schema)
    assert missing == []


def test_physics_page_states_the_overlap_bound_the_world_tests_hold() -> None:
    # tests/sim/test_world.py's PENETRATION_TOL_M is the bound the Physics section states.
    bounds = set(_load_test_module("tests/sim/test_world.py").PENETRATION_TOL_M.values())
    page = (DOCS / "environments.md").read_text()
    physics = page[page.index("## Physics") :]
    physics = physics[: physics.index("\n## ")]
    assert bounds == {0.01}
    assert "below 0.01 m at any speed" in physics


@pytest.mark.parametrize("name", ["table2-table.md", "barn300-table.md"])
def test_results_the_pages_include_exist(name: str) -> None:
    assert (DOCS / "results" / name).stat().st_size > 0
    assert any(f"results/{name}" in p.read_text() for p in DOCS.glob("*.md"))


def _python_blocks(text: str) -> list[str]:
    """The ```` ```python ```` blocks of a Markdown text."""
    return re.findall(r"^```python\n(.*?)^```", text, flags=re.S | re.M)


def test_readme_example_runs_and_does_what_it_says() -> None:
    (example,) = _python_blocks(README.read_text())
    assert len(example.strip().splitlines()) <= 10
    namespace: dict[str, object] = {}
    exec(compile(example, "README.md", "exec"), namespace)
    run, frame = namespace["run"], namespace["frame"]
    assert run.outcome == "success"  # type: ignore[attr-defined]
    assert frame.shape == (512, 512, 3)  # type: ignore[attr-defined]


def test_getting_started_first_episode_runs() -> None:
    page = (DOCS / "getting-started.md").read_text()
    first = page[page.index("## A first episode") : page.index("## Headless rendering")]
    namespace: dict[str, object] = {}
    for block in _python_blocks(first):  # the second block uses the first's env
        exec(compile(block, "getting-started.md", "exec"), namespace)
    assert namespace["run"].outcome == "success"  # type: ignore[attr-defined]


def test_the_moving_table_is_what_its_script_writes_from_the_kept_run() -> None:
    spec = importlib.util.spec_from_file_location("moving_tables", DOCS / "moving_tables.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    run = DOCS / "results" / "moving-workspaces"
    summary = json.loads((run / "summary.json").read_text(encoding="utf-8"))
    table = (DOCS / "results" / "moving-workspaces-table.md").read_text(encoding="utf-8")
    assert module.moving_table(summary) == table
    # Its success cells are the run's own table.md's, policy by policy.
    rows = {line.split(" | ")[0].lstrip("| "): line for line in table.splitlines()[2:]}
    assert set(rows) == set(summary["config"]["policies"])
    for workspace, cells in summary["workspaces"].items():
        for policy, cell in cells.items():
            assert f" {100.0 * cell['success_rate']:.1f} " in rows[policy], (workspace, policy)
    assert "moving-workspaces-table.md" in (DOCS / "benchmark.md").read_text(encoding="utf-8")


def test_the_readme_moving_table_is_the_file_the_script_wrote() -> None:
    table = (DOCS / "results" / "moving-workspaces-table.md").read_text(encoding="utf-8")
    assert table in README.read_text(encoding="utf-8")


def test_the_learned_table_is_what_its_script_writes_from_the_shipped_files() -> None:
    spec = importlib.util.spec_from_file_location("learned_tables", DOCS / "learned_tables.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # its dataclass looks its module up there
    spec.loader.exec_module(module)
    table = (DOCS / "results" / "learned-table.md").read_text(encoding="utf-8")
    assert module.learned_table() == table
    assert table in README.read_text(encoding="utf-8")
    assert "results/learned-table.md" in (DOCS / "learned.md").read_text(encoding="utf-8")
    # One row per shipped imitation student, each in the track the registry gives it.
    rows = [line.split(" | ") for line in table.splitlines()[2:]]
    names = [r[0].strip("|` ") for r in rows]
    assert names == [n for n in SHIPPED_LEARNED if n.startswith("il-")] + list(SENSORS_ONLY_LEARNED)
    for name, row in zip(names, rows, strict=True):
        assert policy_track(name).information == row[1]
