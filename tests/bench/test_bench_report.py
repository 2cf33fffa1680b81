"""table.md's paper columns (see also test_bench_cli) and the success heat map."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from hvff_gym.bench import figures
from hvff_gym.bench.cli import main


def _table(tmp_path: Path, *argv: str) -> str:
    assert (
        main(
            [*argv, "--policies", "oracle", "--trials", "1", "--jobs", "1", "--out", str(tmp_path)]
        )
        == 0
    )
    return (tmp_path / "table.md").read_text()


@pytest.mark.parametrize(
    "argv", [["--workspaces", "Fig3b-TouchingPair"], ["--workspaces", "SPSet01", "--hide-map"]]
)
def test_no_paper_columns_when_the_paper_reports_no_workspace_of_the_run(
    tmp_path: Path, argv: list[str]
) -> None:
    table = _table(tmp_path, *argv)
    assert "reported in the paper" not in table and "Table 2 as reported" not in table
    header, rule, row = table.splitlines()[2:5]
    assert header == "| workspace | oracle |"
    assert rule == "|---|---:|"
    assert row.endswith("| 100.0 |")


def _cell(rate: float) -> dict[str, float]:
    return {"success_rate": rate}


def test_success_heatmap_writes_each_percentage_in_its_cell() -> None:
    plt = pytest.importorskip("matplotlib.pyplot")
    long = "ppo:/a/very/long/path/to/runs/HVFF-SPSet08-v0/model.zip"
    policies = ["hvff", "vff", long, "ppo:/tmp/tiny.zip", "my_pkg.nav.policies:Smart"]
    summary = {
        "SPSet01": {
            p: _cell(r) for p, r in zip(policies, [1, 0, 14 / 15, 0.5, 1 / 15], strict=True)
        },
        "SPSet08": {p: _cell(r) for p, r in zip(policies, [1, 0, 0, 1, 0], strict=True)},
    }
    fig = figures.success_heatmap(summary, policies)
    try:
        ax = fig.axes[0]
        texts = {
            (round(t.get_position()[0]), round(t.get_position()[1])): t.get_text() for t in ax.texts
        }
        # Rows are workspaces (as in table.md), columns policies.
        assert [texts[c, 0] for c in range(5)] == ["100", "0", "93.3", "50", "6.7"]
        assert [texts[c, 1] for c in range(5)] == ["100", "0", "0", "100", "0"]
        assert [t.get_text() for t in ax.get_xticklabels()] == [
            "hvff",
            "vff",
            "ppo:HVFF-SPSet08-v0",
            "ppo:tiny.zip",
            "policies:Smart",
        ]
        assert [t.get_text() for t in ax.get_yticklabels()] == ["SPSet01", "SPSet08"]
        image = ax.images[0]
        np.testing.assert_allclose(
            image.get_array(), [[100, 0, 100 * 14 / 15, 50, 100 / 15], [100, 0, 0, 100, 0]]
        )
        colours = {t.get_text(): t.get_color() for t in ax.texts}
        assert colours["0"] != colours["100"]  # readable on the dark and on the light end
    finally:
        plt.close(fig)


def test_short_labels_stay_distinct() -> None:
    assert figures.short_labels(["ppo:/x/a/model.zip", "ppo:/y/a/model.zip", "oracle"]) == [
        "ppo:/x/a/model.zip",
        "ppo:/y/a/model.zip",
        "oracle",
    ]
    assert figures.short_labels(["ppo:m.zip", "ppo-general"]) == ["ppo:m.zip", "ppo-general"]


def test_text_colour_contrasts_with_the_cell() -> None:
    assert figures.text_colour((0.0, 0.0, 0.3, 1.0)) == "white"
    assert figures.text_colour((1.0, 1.0, 0.6, 1.0)) == "black"
