"""The module's numbers are the CLI's, bit for bit, on the same configuration: trim and linearize
against their --json output, simulate against timeseries.csv (text and values) and summary.json."""
import csv
import json
import math

import numpy as np
import pytest

import activeaero
from conftest import cli_json, run_cli

SHORT = {"scenario.t_end_s": 0.4}  # a short run: the comparison is exact at every sample anyway
# 100 N on the seed plant with stops: the flap reaches the upper stop (pi/2) at about 0.40 s.
HARD_STOP = {"actuator.hard_stops": True, "scenario.demand_step_N": 100, "scenario.t_end_s": 0.6}


def set_args(overrides):
    args = []
    for key, value in overrides.items():
        text = str(value).lower() if isinstance(value, bool) else value
        args += ["--set", f"{key}={text}"]
    return args


def test_trim_is_the_cli_trim():
    assert activeaero.trim() == cli_json("trim")
    stall = {"aero.model": "flat-plate", "aero.trim_angle_rad": 0.35}
    assert activeaero.trim(activeaero.Config(**stall)) == cli_json("trim", *set_args(stall))


def test_trim_reproduces_the_readme():
    op = activeaero.trim()
    # README "Trim": tau0 = 60.70 N*m, F_L0 = 725.4 N, F_D0 = 133.05 N, F_N0 = 4404 N, F_f0 = 3083 N.
    assert round(op["torque_N_m"], 2) == 60.70
    assert round(op["downforce_N"], 1) == 725.4
    assert round(op["drag_N"], 2) == 133.05
    assert round(op["normal_force_N"]) == 4404
    assert round(op["traction_N"]) == 3083


def test_linearize_is_the_cli_linearize():
    lin = activeaero.linearize()
    ref = cli_json("linearize")
    assert lin.to_dict() == ref
    for name in "ABCD":
        m = getattr(lin, name)
        assert isinstance(m, np.ndarray) and m.dtype == np.float64
        assert m.tolist() == ref[name]
    assert lin.state_names == ref["state_names"]
    assert lin.num.tolist() == ref["transfer_function"]["num"]
    assert lin.den.tolist() == ref["transfer_function"]["den"]
    assert [[z.real, z.imag] for z in lin.poles] == ref["poles"]
    assert [[z.real, z.imag] for z in lin.zeros] == ref["zeros"]
    assert lin.dc_gain == ref["dc_gain"]
    assert [[z.real, z.imag] for z in lin.closed_loop["poles"]] == ref["closed_loop"]["poles"]


def test_linearize_reproduces_the_closed_form():
    lin = activeaero.linearize()
    # README "Linearisation": G(s) = (45371.21 s + 10370562.7)/(s^4 + 0.93333 s^3 + 2681.884 s^2 + 2303.981 s
    # + 526624.2), the closed form; DC gain 19.69, zero -k/b = -228.57, flap poles +-49.685j.
    closed = lin.closed_form
    assert np.allclose(lin.num, closed["num"], rtol=1e-6)
    assert np.allclose(lin.den, closed["den"], rtol=1e-6)
    assert round(lin.dc_gain, 2) == 19.69
    assert np.isclose(lin.zeros[0].real, -80000.0 / 350.0, rtol=1e-6)
    assert np.isclose(max(abs(p.imag) for p in lin.poles), 49.685, atol=5e-4)


def read_csv(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    return rows[0], np.array([[float(x) for x in row] for row in rows[1:]])


def nan_to_none(d):
    return {k: (None if isinstance(v, float) and math.isnan(v) else v) for k, v in d.items()}


@pytest.mark.parametrize("overrides", [
    SHORT,
    {**SHORT, "controller.type": "none"},
    HARD_STOP,
    {"scenario.t_end_s": 0.2, "actuator.torque_limit_N_m": 60.8, "controller.anti_windup": "clamp"},
], ids=["closed-loop", "open-loop", "hard-stop-event", "torque-limit"])
def test_simulate_is_the_cli_simulate(tmp_path, overrides):
    out = tmp_path / "out"
    run_cli("simulate", *set_args(overrides), "-o", str(out))
    result = activeaero.simulate(activeaero.Config(**overrides))

    text = (out / "timeseries.csv").read_text()
    assert result.to_csv() == text
    header, values = read_csv(out / "timeseries.csv")
    frame = result.timeseries
    assert list(frame.columns) == header
    assert frame.shape == values.shape
    assert (frame.to_numpy() == values).all()  # exact: the CSV holds shortest round-trip numbers

    summary = json.loads((out / "summary.json").read_text())
    assert result.summary == summary
    for run in summary["runs"]:
        plant = run["plant"]
        assert {k: v for k, v in result.stats[plant].items() if k != "wall_time_s"} == run["stats"]
        assert result.events[plant] == run["events"]
        if "stepinfo" in run:
            assert nan_to_none(result.stepinfo[plant]) == run["stepinfo"]
    assert result.plants == [run["plant"] for run in summary["runs"]]


def test_hard_stop_event():
    result = activeaero.simulate(activeaero.Config(**HARD_STOP), plants="nonlinear")
    (event,) = result.events["nonlinear"]
    assert event["kind"] == "flap_upper_stop" and result.stats["nonlinear"]["events"] == 1
    # The flap meets actuator.angle_max_rad = pi/2 and, with restitution 0, stays there.
    frame = result.timeseries
    before = frame[frame.t_s < event["t_s"]]
    after = frame[frame.t_s >= event["t_s"]]
    assert (before.alpha_rad < math.pi / 2).all()
    assert np.allclose(after.alpha_rad, math.pi / 2, rtol=0, atol=1e-9)


def test_plants_and_solver_arguments(tmp_path):
    out = tmp_path / "out"
    run_cli("simulate", *set_args(SHORT), "--plant", "linear", "--solver", "odeint-rosenbrock4", "-o", str(out))
    result = activeaero.simulate(activeaero.Config(**SHORT), plants="linear", solver="odeint-rosenbrock4")
    assert result.to_csv() == (out / "timeseries.csv").read_text()
    assert result.plants == ["linear"]
    assert result.summary["runs"][0]["solver"] == "odeint-rosenbrock4"
    assert result.deviation is None


def test_seed_numbers_of_the_readme():
    # README "What make run shows": linear rise 0.400 s, settling 0.602 s, overshoot 1.47 %; nonlinear rise
    # 0.394 s, settling 0.592 s; deviation max 0.44 N, RMS 0.35 N (the report's double-notch design).
    result = activeaero.simulate()
    lin, nl = result.stepinfo["linear"], result.stepinfo["nonlinear"]
    assert (round(lin["RiseTime"], 3), round(lin["SettlingTime"], 3), round(lin["Overshoot"], 2)) == (0.400, 0.602, 1.47)
    assert (round(nl["RiseTime"], 3), round(nl["SettlingTime"], 3)) == (0.394, 0.592)
    assert (round(result.deviation["max_abs_N"], 2), round(result.deviation["rms_N"], 2)) == (0.44, 0.35)
    assert result.timeseries["t_s"].iloc[-1] == 3.0 and len(result.timeseries) == 3001


def test_work_precision_is_the_cli_study(tmp_path):
    import pandas as pd

    out = tmp_path / "wp"
    run_cli("study", "solvers", "--tolerances", "1e-6", "--repeats", "1", "--set", "scenario.t_end_s=0.2",
            "-o", str(out))
    frame = activeaero.work_precision(activeaero.Config(**{"scenario.t_end_s": 0.2}), tolerances=[1e-6], repeats=1)
    reference = pd.read_csv(out / "work_precision.csv", float_precision="round_trip", keep_default_na=False,
                            na_values=[""])
    assert list(frame.columns) == list(reference.columns)
    # Everything but the wall times (the only numbers a second run changes).
    same = [c for c in frame.columns if c != "wall_time_s"]
    assert frame[same].equals(reference[same])
    assert set(frame.plant) == {"nonlinear", "linear"} and (frame.status == "ok").all()
    assert frame.attrs["study"]["tolerances"] == [1e-6]
