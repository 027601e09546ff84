#!/usr/bin/env python3
"""Where does the linear design model stop telling the truth?

Runs the report's double-notch traction loop around the nonlinear plant and around its
linearisation for a range of demand steps, and draws, for each demand, both responses normalised
by the demand (top) and the linearisation error of the steady state and the peak (bottom).

    PYTHONPATH=build/python python3 examples/python/linearization_error.py [-o linearization_error.png]
"""
import argparse
import math

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

import activeaero  # noqa: E402

DEMANDS_N = [10, 20, 30, 40, 50]  # above ~60 N the flap runs away (README)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("-o", "--output", default="linearization_error.png", help="PNG to write")
    parser.add_argument("--t-end", type=float, default=3.0, help="simulated time [s]")
    args = parser.parse_args()

    fig, (ax_resp, ax_err) = plt.subplots(2, 1, figsize=(9, 8), gridspec_kw={"height_ratios": [3, 2]})
    colors = plt.cm.viridis([i / (len(DEMANDS_N) - 1) for i in range(len(DEMANDS_N))])
    final_error, peak_error = [], []
    print(f"{'demand [N]':>10} {'final NL [N]':>13} {'final lin [N]':>14} {'overshoot NL/lin [%]':>21}")
    for demand, color in zip(DEMANDS_N, colors):
        cfg = activeaero.Config(**{"scenario.demand_step_N": demand, "scenario.t_end_s": args.t_end})
        result = activeaero.simulate(cfg)
        ts = result.timeseries
        ax_resp.plot(ts.t_s, ts.traction_nonlinear_N / demand, color=color, label=f"{demand} N nonlinear")
        ax_resp.plot(ts.t_s, ts.traction_linear_N / demand, color=color, linestyle="--", linewidth=1)
        nl, li = result.stepinfo["nonlinear"], result.stepinfo["linear"]
        final_error.append(100.0 * (nl["SteadyStateValue"] - li["SteadyStateValue"]) / li["SteadyStateValue"])
        peak_error.append(100.0 * (nl["Peak"] - li["Peak"]) / li["Peak"])
        print(f"{demand:>10} {nl['SteadyStateValue']:>13.3f} {li['SteadyStateValue']:>14.3f} "
              f"{nl['Overshoot']:>10.2f} / {li['Overshoot']:<8.2f}")

    ax_resp.axhline(1.0, color="0.4", linewidth=0.8)
    ax_resp.plot([], [], color="0.3", linestyle="--", linewidth=1, label="linearised plant (all demands)")
    ax_resp.set(xlabel="time t [s]", ylabel="additional traction / demand [-]",
                title="Double-notch traction loop: nonlinear plant (solid) vs its linearisation (dashed)")
    ax_resp.grid(True, alpha=0.4)
    ax_resp.legend(loc="lower right", fontsize=8, ncol=2)

    ax_err.plot(DEMANDS_N, final_error, "o-", label="steady state")
    ax_err.plot(DEMANDS_N, peak_error, "s-", label="peak")
    # A linearisation error grows with the step: its leading term is quadratic in the deviation,
    # so relative to the response it grows linearly with the demand (for small demands).
    slope = final_error[0] / DEMANDS_N[0]
    ax_err.plot(DEMANDS_N, [slope * d for d in DEMANDS_N], ":", color="0.4", label="linear in the demand (from 10 N)")
    ax_err.set(xlabel="demand step [N]", ylabel="nonlinear - linear [% of linear]",
               title="Linearisation error of the traction response")
    ax_err.grid(True, alpha=0.4)
    ax_err.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(args.output, dpi=110)
    print(f"wrote {args.output}")
    assert all(math.isfinite(x) for x in final_error + peak_error)


if __name__ == "__main__":
    main()
