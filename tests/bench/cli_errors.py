"""One check of how hvff-bench refuses bad input, shared by the CLI test modules (tests/bench
is on sys.path)."""

from __future__ import annotations

import pytest

from hvff_gym.bench.cli import main


def cli_error(capsys: pytest.CaptureFixture[str], argv: list[str]) -> str:
    """Run ``hvff-bench argv``, which must exit 2 with no traceback; its stderr."""
    with pytest.raises(SystemExit) as info:
        main(argv)
    assert info.value.code == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err
    return err
