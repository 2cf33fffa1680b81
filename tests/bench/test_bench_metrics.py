"""Per-episode metrics' aggregates: the Wilson interval."""

from __future__ import annotations

import pytest

from hvff_gym.bench.metrics import wilson_interval


def test_wilson_interval_reference_values() -> None:
    # Reference values: Wilson (1927) / statsmodels proportion_confint(method="wilson").
    assert wilson_interval(15, 15) == pytest.approx((0.7961, 1.0), abs=1e-4)
    assert wilson_interval(0, 15) == pytest.approx((0.0, 0.2039), abs=1e-4)
    assert wilson_interval(7, 15) == pytest.approx((0.2481, 0.6988), abs=1e-4)


def test_wilson_interval_contains_the_rate_exactly_for_every_count() -> None:
    # The bounds must hold in exact float comparison: a figure's error bars are rate - lo
    # and hi - rate, and matplotlib refuses a negative one (5.6e-17 for 0/3 once did).
    for n in range(1, 101):
        for k in range(n + 1):
            lo, hi = wilson_interval(k, n)
            rate = k / n
            assert 0.0 <= lo <= rate <= hi <= 1.0, (k, n, lo, hi)
            assert (lo == 0.0) == (k == 0), (k, n, lo)
            assert (hi == 1.0) == (k == n), (k, n, hi)
            assert rate - lo >= 0.0 and hi - rate >= 0.0
            assert 100 * rate - 100 * lo >= 0.0 and 100 * hi - 100 * rate >= 0.0, (k, n)


def test_wilson_interval_rejects_no_trials() -> None:
    with pytest.raises(ValueError, match="trials must be >= 1, got 0"):
        wilson_interval(0, 0)


def test_wilson_interval_rejects_impossible_counts() -> None:
    with pytest.raises(ValueError, match=r"successes must be in \[0, 3\], got 4"):
        wilson_interval(4, 3)
