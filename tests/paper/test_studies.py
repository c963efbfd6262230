"""The digital control study (``auvfunnel.paper.studies``): its rows are those of the runs one by
one, whatever the runner's knobs (workers, backend, lanes)."""

from __future__ import annotations

import numpy as np
import pandas as pd

import auvfunnel as af
from auvfunnel.paper import studies

SMALL = dict(scenarios=(1,), controllers=("nfrlc", "pd"), periods=(0.0, 0.01), delays=(0, 1))


def test_rows_equal_single_runs_whatever_the_knobs():
    serial = studies.digital_control_study(**SMALL, duration=0.3, workers=1)
    assert len(serial) == 2 * (1 + 2)
    for kwargs in (
        {"workers": 2},
        {"workers": 2, "batch": True},
        {"workers": 2, "backend": "processes"},
    ):
        other = studies.digital_control_study(**SMALL, duration=0.3, **kwargs)
        pd.testing.assert_frame_equal(serial, other)
    for _, row in serial.iterrows():
        s = af.paper_scenario(int(row.scenario))
        s.duration = 0.3
        s.control_period = row.control_period
        s.measurement_delay = row.delay
        s.weights.enabled = False
        alone = af.simulate(s, row.controller)
        assert row.status == alone.status_name
        assert row.min_margin == float(np.min(alone.min_margin))
        assert row.control_energy == af.summary(alone)["control_energy"]


def test_the_markdown_names_every_case():
    frame = studies.digital_control_study(**SMALL, duration=0.2, workers=1)
    text = studies.digital_study_markdown(frame)
    assert "### Scenario 1, nfrlc" in text and "### Scenario 1, pd" in text
    assert text.count("| continuous |") == 2
