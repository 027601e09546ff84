"""Failures as Python exceptions (the CLI's messages), and stepinfo/lsiminfo against closed forms."""
import math

import numpy as np
import pytest

import activeaero
from conftest import run_cli


def test_solver_failure_raises_integration_error_with_t_h_flag(tmp_path):
    with pytest.raises(activeaero.IntegrationError) as error:
        activeaero.simulate(activeaero.Config(**{"solver.max_steps": 1}))
    e = error.value
    assert isinstance(e, RuntimeError)
    assert e.flag == "CV_TOO_MUCH_WORK" and e.solver == "cvode-bdf"
    assert 0.0 < e.t < 1e-3 and 0.0 < e.h < 1e-3
    assert f"{e.t:.9g}" in str(e) and "mxstep" in e.message
    # The CLI's message for the same run (exit 1, no output left).
    err = run_cli("simulate", "--set", "solver.max_steps=1", "-o", str(tmp_path / "out"), expect=1).stderr
    assert err.strip() == "activeaero: solver failure: " + str(e)
    assert not (tmp_path / "out").exists()


def test_refused_scenarios_are_value_errors():
    # README "When things go wrong": the stall model at 45 deg has no flap authority (exit 2 in the CLI).
    with pytest.raises(ValueError, match=r'controller\.prefilter = "auto": the flap has no authority'):
        activeaero.simulate(activeaero.Config(**{"aero.model": "stall"}))
    with pytest.raises(ValueError, match="plants"):
        activeaero.simulate(plants="all")
    with pytest.raises(ValueError, match=r"solver\.name = \"rk45\": unknown value; allowed: cvode-bdf"):
        activeaero.simulate(solver="rk45")
    with pytest.raises(ValueError, match="rise"):
        activeaero.simulate(rise_limits=(0.9, 0.1))
    with pytest.raises(TypeError):
        activeaero.simulate("not a config")


def test_stepinfo_of_a_model_against_the_closed_form():
    # omega_n = 1, zeta = 0.5: Overshoot 100 exp(-pi zeta/sqrt(1 - zeta^2)) = 16.303 %, PeakTime pi/sqrt(0.75).
    info = activeaero.stepinfo([1], [1, 1, 1])
    assert math.isclose(info["Overshoot"], 100 * math.exp(-math.pi * 0.5 / math.sqrt(0.75)), rel_tol=1e-9)
    assert math.isclose(info["PeakTime"], math.pi / math.sqrt(0.75), rel_tol=1e-9)
    assert info["SteadyStateValue"] == 1.0
    assert list(info)[:9] == ["RiseTime", "TransientTime", "SettlingTime", "SettlingMin", "SettlingMax",
                              "Overshoot", "Undershoot", "Peak", "PeakTime"]
    assert info == activeaero.stepinfo(num=np.array([1.0]), den=(1, 1, 1))


def test_stepinfo_matches_the_cli_and_marks_unbounded():
    import json
    cli = json.loads(run_cli("lti", "stepinfo", "--num", "1", "--den", "1 1 1", "--json").stdout)
    assert activeaero.stepinfo([1], [1, 1, 1]) == cli
    # 1/(s^2 + s): MATLAB and python-control report Peak = PeakTime = Inf, the rest NaN.
    info = activeaero.stepinfo([1], [1, 1, 0])
    assert info["Peak"] == math.inf and info["PeakTime"] == math.inf and math.isnan(info["RiseTime"])


def test_stepinfo_of_data_and_discrete():
    t = np.linspace(0.0, 10.0, 1001)
    y = 1.0 - np.exp(-t)
    # RiseTime of 1 - e^-t from 10 % to 90 %: ln 0.9 - ln 0.1 = ln 9 (linear interpolation on a 10 ms grid).
    info = activeaero.stepinfo(t=t, y=y, y_final=1.0)
    assert math.isclose(info["RiseTime"], math.log(9.0), abs_tol=1e-4)
    # z-domain first-order lag 0.5/(z - 0.5): y[k] = 1 - 0.5^k; 90 % first reached at k = 4.
    d = activeaero.stepinfo([0.5], [1, -0.5], ts=0.1)
    assert math.isclose(d["RiseTime"], 0.4 - 0.1, rel_tol=1e-12)
    with pytest.raises(ValueError, match=r"t=\.\.\., y=\.\.\."):
        activeaero.stepinfo(t, y)  # a response passed as (num, den)
    with pytest.raises(ValueError, match="give a model"):
        activeaero.stepinfo([1], [1, 1], t=t, y=y)
    with pytest.raises(ValueError):
        activeaero.stepinfo(t=t, y=y[:-1])
    with pytest.raises(ValueError, match="sequence of numbers"):
        activeaero.stepinfo(t=t, y="abc")


def test_lsiminfo_of_a_first_order_impulse_response():
    # 1/(s + 1): impulse response e^-t, Max 1 at t = 0, TransientTime ln 50 (2 % of the peak error 1).
    info = activeaero.lsiminfo([1], [1, 1])
    assert math.isclose(info["Max"], 1.0, rel_tol=1e-12) and info["MaxTime"] == 0.0
    assert math.isclose(info["TransientTime"], math.log(50.0), rel_tol=1e-9)
