"""Shared fixtures and helpers: the packaged default configuration, the paper's designs, the
one-line error check."""

from __future__ import annotations

import numpy as np
import pytest

from robust_ascent.config import Config, load_config

BASIC_DESIGN = (153.54, 365.49, 25.34)  # the paper's basic pitch program (Table 3)
PAPER_DESIGNS = np.array([
    BASIC_DESIGN,
    (143.15, 379.84, 29.85),  # Table 3, deterministic optimum
    (170.00, 330.00, 23.27),  # Table 3, robust optimum
    (200.00, 400.00, 30.00),  # upper bounds
])


def one_error_line(capsys: pytest.CaptureFixture[str], *needles: str) -> str:
    """The one line a refused input prints on stderr ("error: ..."), holding each needle."""
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), err
    for needle in needles:
        assert needle in lines[0], lines[0]
    return lines[0]


@pytest.fixture(scope="session")
def config() -> Config:
    return load_config()
