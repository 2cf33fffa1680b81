"""Make the example scripts importable: ``examples/`` is a folder of scripts, not a package.

``python examples/x.py`` puts ``examples/`` on ``sys.path``; the tests do the same, then
import a script by its name and call its ``main(argv)``.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = str(ROOT / "examples")
if EXAMPLES not in sys.path:
    sys.path.insert(0, EXAMPLES)


@pytest.fixture
def room(tmp_path: Path) -> Path:
    """A small workspace file of the user's own (not shipped): 6 x 6 m, one box."""
    path = tmp_path / "my_room.json"
    path.write_text(
        json.dumps(
            {
                "format": "hvff-workspace/1",
                "name": "MyRoom",
                "size_m": [6.0, 6.0],
                "start": {"x": 1.0, "y": 1.0, "heading_deg": 45.0},
                "goal": {"x": 5.0, "y": 5.0},
                "obstacles": [{"vertices": [[2.5, 3.5], [3.5, 3.5], [3.5, 4.5], [2.5, 4.5]]}],
            }
        )
    )
    return path
