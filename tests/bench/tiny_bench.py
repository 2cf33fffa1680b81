"""The tiny benchmark run of ``conftest.py``'s ``tiny_runs``, importable by the tests.

A module of its own: ``from conftest import TINY`` imports whichever ``conftest`` module was
imported first (``tests/policies/bug/conftest.py`` when its tests are collected first).
"""

from __future__ import annotations

TINY = ["--workspaces", "SPSet01,Fig3b-TouchingPair", "--policies", "hvff,oracle", "--trials", "2"]
"""2 workspaces x 2 policies x 2 trials: the fast ones."""
