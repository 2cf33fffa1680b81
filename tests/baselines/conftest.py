"""Make ``baselines`` (a folder at the repository root, not an installed package) importable.

``python -m pytest`` (as ``make test`` runs it) puts the working directory on ``sys.path``;
a bare ``pytest`` does not, so the root is added here.
"""

from __future__ import annotations

import sys
from pathlib import Path

ROOT = str(Path(__file__).resolve().parents[2])
if ROOT not in sys.path:
    sys.path.insert(0, ROOT)
