"""A reduced run of fuzz/kill_resume.py: a sweep SIGKILLed three times at random moments
(the final write among them), its parts damaged after each kill, resumed to the end,
nothing left behind (issues 13, 27).

The full run (20 kills) and its figures are in fuzz/README.md.
"""

from __future__ import annotations

import pytest

pytest.importorskip("xarray")

from kill_resume import run_campaign


@pytest.mark.slow
def test_killed_damaged_and_resumed_sweep_equals_the_uninterrupted_one(tmp_path):
    f = run_campaign(kills=3, seed=7, workdir=tmp_path, nv=12, delay=(0.0, 1.0))
    assert f["kills"] == 3, f
    assert not f["unexpected_status"], f
    assert f["tracebacks"] == 0, f
    assert f["valid_recomputed"] == 0, f
    assert f["identical"], f
    assert not f["left_behind"], f  # no parts, no temporary file after the resume
