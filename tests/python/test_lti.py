"""Loop analysis from Python: margins, Bode, stable gain intervals and analyze, against closed forms
and against the CLI's --json on the same input."""
import json
import math
import tempfile

import numpy as np

import activeaero
from conftest import cli_json


def test_margin_matches_the_closed_form_and_the_cli():
    # L = K/(s(s+1)(s+2)), K = 2: phase -180 deg at w = sqrt(2), where |L| = K/6, so GM = 6/K = 3.
    m = activeaero.margin([2.0], [1.0, 3.0, 2.0, 0.0])
    assert math.isclose(m["allmargin"]["GainMargin"][0], 3.0, rel_tol=1e-12)
    assert math.isclose(m["allmargin"]["GMFrequency"][0], math.sqrt(2.0), rel_tol=1e-12)
    assert m["margin"]["Stable"] is True
    cli = cli_json("lti", "margin", "--num", "2", "--den", "1 3 2 0")
    assert m == {key: cli[key] for key in ("allmargin", "margin")}


def test_stable_gain_intervals_of_a_triple_lag():
    # den + K num = (s+1)^3 + K: Routh gives stability for -1 < K < 8.
    assert np.allclose(activeaero.stable_gain_intervals([1.0], [1.0, 3.0, 3.0, 1.0]), [[0.0, 8.0]], rtol=1e-12)
    both = activeaero.stable_gain_intervals([1.0], [1.0, 3.0, 3.0, 1.0], gain_range=(-10.0, 10.0))
    assert np.allclose(both, [[-1.0, 8.0]], rtol=1e-12)


def test_bode_of_a_first_order_lag():
    frame = activeaero.bode([1.0], [1.0, 1.0], w=[1.0, 10.0])
    assert list(frame.columns) == ["w_rad_per_s", "magnitude_dB", "phase_deg"]
    assert math.isclose(frame["magnitude_dB"][0], -10.0 * math.log10(2.0), rel_tol=1e-12)  # |1/(1+j)|
    assert math.isclose(frame["phase_deg"][0], -45.0, rel_tol=1e-12)
    assert math.isclose(frame["phase_deg"][1], -math.degrees(math.atan(10.0)), rel_tol=1e-12)


def test_analyze_is_the_cli_analyze():
    with tempfile.TemporaryDirectory() as out:
        cli = cli_json("analyze", "-o", out)
    assert activeaero.analyze() == cli


def test_study_linearization_is_the_cli_study():
    import pandas as pd
    sweeps = ["scenario.demand_step_N=1,5,20"]
    frame = activeaero.study_linearization(activeaero.Config(**{"scenario.t_end_s": 0.5}), sweeps, jobs=2)
    with tempfile.TemporaryDirectory() as out:
        cli_json("study", "linearization", "--set", "scenario.t_end_s=0.5", "--sweep", sweeps[0], "--jobs", "1",
                 "-o", out)
        cli = pd.read_csv(f"{out}/points.csv", float_precision="round_trip", keep_default_na=False, na_values=[""])
        with open(f"{out}/envelope.json") as f:
            envelope = json.load(f)
    pd.testing.assert_frame_equal(frame, cli, check_exact=True)
    assert frame.attrs["envelope"] == envelope
    assert list(frame["status"]) == ["ok", "ok", "ok"]
