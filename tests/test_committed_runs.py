"""The committed sweep specs still resume their committed run files.

`animat-cl sweep SPEC` refuses a run file whose stored config differs from
what the spec now gives (``sweep.check_existing``), so a changed default
that a spec does not pin would stop the paper's reproduction from resuming.
Each spec under results/ is planned with today's defaults and checked
against every run file of it that this checkout holds.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from animat_cl import sweep

RESULTS = Path(__file__).resolve().parents[1] / "results"
SPECS = sorted(RESULTS.glob("**/*.toml"))
PAIRS = [(spec, run) for spec in SPECS for run in sweep.plan(sweep.load_spec(spec))
         if (spec.parent / spec.stem / run.filename).is_file()]


def test_there_are_committed_runs_to_check():
    names = {f"{s.parent.name}/{s.stem}/{r.filename}" for s, r in PAIRS}
    assert {"paper/paper/seed1.h5", "paper/paper/seed2.h5"} <= names, names


@pytest.mark.parametrize("spec, run", PAIRS, ids=[f"{s.stem}/{r.name}" for s, r in PAIRS])
def test_spec_resumes_its_run_file(spec, run):
    path = spec.parent / spec.stem / run.filename
    done = sweep.check_existing(path, run)  # UserError naming the fields if the spec gives another config
    assert 0 < done <= run.config.es.generations
