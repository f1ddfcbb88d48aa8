"""The guidance sweep (benchmarks/guidance_sweep.py, reduced): every flight's status agrees
with what its guidance and its misses say, and none ends 'ok' off target."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

from robust_ascent.config.models import Tolerances

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
from guidance_sweep import sweep

AGREEMENT_S = 1.0  # guidance.cutoff_agreement_s, the default
TOLERANCES = Tolerances()  # mission.tolerances, the default


@pytest.fixture(scope="module")
def cases():
    return sweep(quick=True)


def _within(misses) -> bool:
    return (abs(misses[0]) <= TOLERANCES.altitude_m and abs(misses[1]) <= TOLERANCES.speed_mps
            and abs(misses[2]) <= TOLERANCES.flight_path_angle_deg)


def test_every_status_says_why(cases):
    """'ok': on target and cut where guidance predicted; 'off_target': cut where predicted
    but beyond the tolerances; 'unconverged': cut more than 1 s from the prediction;
    'depleted': out of reach (the vehicle's best is about 7825 m/s). Nothing crashes or
    diverges in the sweep, and no flight is 'ok' off target."""
    assert len(cases) == 3 * 14 * 4  # vehicles x targets x (cycle, freeze)
    for case in cases:
        where = (case.vehicle, case.target, case.cycle_s, case.freeze_s, case.misses,
                 case.cutoff_offset_s)
        assert case.status in ("ok", "off_target", "unconverged", "depleted"), where
        if case.status == "ok":
            assert _within(case.misses) and abs(case.cutoff_offset_s) <= AGREEMENT_S, where
        elif case.status == "off_target":
            assert not _within(case.misses) and abs(case.cutoff_offset_s) <= AGREEMENT_S, where
        elif case.status == "unconverged":
            assert abs(case.cutoff_offset_s) > AGREEMENT_S, where
    assert any(c.status == "ok" for c in cases)
    assert any(c.status == "depleted" and "8200" in c.target for c in cases)


def test_the_edge_cases_end_on_target_or_say_why(cases):
    """The issue's cases on the default vehicle: 200 km at 3500 m/s and 300 km at 4000 m/s
    (cycles 0.5 and 8 s, freezes 0 and 120 s) end 'ok' or with a status other than 'ok';
    200 km at 5000 m/s ends on target with the short freeze."""
    default = [c for c in cases if c.vehicle == "default"]
    for words in ("200 km, 3500 m/s", "300 km, 4000 m/s"):
        mine = [c for c in default if c.target == words]
        assert mine and all(c.status != "ok" or _within(c.misses) for c in mine), words
    short = [c for c in default if c.target == "200 km, 5000 m/s" and c.freeze_s == 0.0]
    assert short and all(c.status == "ok" for c in short), short
