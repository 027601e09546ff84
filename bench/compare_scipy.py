#!/usr/bin/python3
"""Side-by-side speed of the seed closed loop: SciPy's solve_ivp against ActiveAero's back ends.

The same initial-value problem on both sides (issue 11): the seed plant (models/seed_plant.hpp,
/work/shared/design/seed_model.md) in its default loop — double-notch controller
(core/controllers.hpp), prefilter F = 1/T(0), unity feedback, a 10 N traction-demand step at t = 0 —
from trim over 3 s, rtol = atol = 1e-8, outputs every 1 ms. The Python side writes the equations
out again from the model's documentation (not from the C++), so agreement of the two responses is
a check of both:

  q = ½ρv², A = W·L, C_L = 2πα, C_D = 1.28 sin α, F_L = qA·C_L, F_D = qA·C_D
  τ_aero = F_L·(L/2)·cos α + F_D·(L/2)·sin α
  J·α'' = τ₀ + u − τ_aero,   m·x'' = F_L − F_L(α₀) − k·x − b·x'
  y = ΔF_f = μ·(k·x + b·x'),  e = F·r − y,  x_c' = A_c x_c + B_c e,  u = C_c x_c + D_c e
  C(s) = K (s² + 2ζ₁ω₁s + ω₁²)(s² + 2ζ₂ω₂s + ω₂²) / ((s + p₁)²(s + p₂)²)  (tf2ss, MATLAB's form)

SciPy integrates it with BDF and LSODA (analytic Jacobian), RK45 and DOP853, each timed in this
process (time.perf_counter and time.process_time around solve_ivp, median of --repeats runs).
The C++ side is build/bin/activeaero-bench --benchmark_filter='BM_ClosedLoop/.*/seed', run from
here in the same invocation; its response is `activeaero simulate` on the same settings. Prints
both tables, the speed ratios (SciPy time / ActiveAero time) and the largest difference between
the responses; exits non-zero when a response disagrees by more than the check's bound.

  make bench-compare                      (installs python3-scipy when missing, builds, runs this)
  /usr/bin/python3 bench/compare_scipy.py [--build build] [--repeats 5] [--json out.json]
"""
import argparse
import csv
import json
import math
import os
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np
from scipy import signal
from scipy.integrate import solve_ivp

RTOL = ATOL = 1e-8
T_END_S = 3.0
OUTPUT_STEP_S = 1e-3
DEMAND_N = 10.0
SCIPY_METHODS = ["BDF", "LSODA", "RK45", "DOP853"]
STIFF_METHODS = {"BDF", "LSODA"}  # given the analytic Jacobian


class SeedLoop:
    """The seed plant's parameters (the report's table, SeedPlantParameters' defaults) and the
    default controller (ControllerConfig's defaults, seed_model.md)."""

    def __init__(self):
        self.rho, self.chord, self.span, self.speed = 1.225, 0.2, 0.75, 40.0
        self.alpha0 = math.pi / 4.0
        self.inertia, self.mass, self.spring, self.damper = 0.0133, 375.0, 80000.0, 350.0
        self.mu = 0.7
        self.qa = 0.5 * self.rho * self.speed**2 * self.span * self.chord
        self.lift0 = self.qa * 2.0 * math.pi * self.alpha0
        self.torque0 = self.aero_torque(self.alpha0)  # trim: the motor holds the aero torque at α₀
        gain, (z1, w1, p1), (z2, w2, p2) = 2.80315e-3, (0.06, 52.0, 52.0), (0.05, 14.0, 6.4)
        num = gain * np.polymul([1.0, 2 * z1 * w1, w1 * w1], [1.0, 2 * z2 * w2, w2 * w2])
        den = np.polymul(np.polymul([1.0, p1], [1.0, p1]), np.polymul([1.0, p2], [1.0, p2]))
        a, b, c, d = signal.tf2ss(num, den)
        self.ac, self.bc, self.cc, self.dc = a, b[:, 0], c[0, :], float(d[0, 0])
        self.nc = len(self.bc)
        # Prefilter F = 1/T(0), T(0) = C(0)G(0)/(1 + C(0)G(0)), G(0) = μ·K_L/κ (seed_closed_form).
        c0 = num[-1] / den[-1]
        g0 = self.mu * self.qa * 2.0 * math.pi / self.aero_stiffness(self.alpha0)
        self.prefilter = (1.0 + c0 * g0) / (c0 * g0)

    def aero_torque(self, alpha):
        half = 0.5 * self.chord
        lift = self.qa * 2.0 * math.pi * alpha
        drag = self.qa * 1.28 * math.sin(alpha)
        return lift * half * math.cos(alpha) + drag * half * math.sin(alpha)

    def aero_stiffness(self, alpha):
        """∂τ_aero/∂α."""
        half = 0.5 * self.chord
        lift, dlift = self.qa * 2.0 * math.pi * alpha, self.qa * 2.0 * math.pi
        drag, ddrag = self.qa * 1.28 * math.sin(alpha), self.qa * 1.28 * math.cos(alpha)
        s, c = math.sin(alpha), math.cos(alpha)
        return half * (dlift * c - lift * s + ddrag * s + drag * c)

    def z0(self):
        return np.array([self.alpha0, 0.0, 0.0, 0.0] + [0.0] * self.nc)

    def rhs(self, t, z):
        alpha, rate, x, xdot = z[0], z[1], z[2], z[3]
        xc = z[4:]
        error = self.prefilter * DEMAND_N - self.mu * (self.spring * x + self.damper * xdot)
        u = self.cc @ xc + self.dc * error
        lift = self.qa * 2.0 * math.pi * alpha
        out = np.empty(4 + self.nc)
        out[0] = rate
        out[1] = (self.torque0 + u - self.aero_torque(alpha)) / self.inertia
        out[2] = xdot
        out[3] = (lift - self.lift0 - self.spring * x - self.damper * xdot) / self.mass
        out[4:] = self.ac @ xc + self.bc * error
        return out

    def jacobian(self, t, z):
        n = 4 + self.nc
        jac = np.zeros((n, n))
        de_dx, de_dxdot = -self.mu * self.spring, -self.mu * self.damper
        jac[0, 1] = 1.0
        jac[1, 0] = -self.aero_stiffness(z[0]) / self.inertia
        jac[1, 2] = self.dc * de_dx / self.inertia
        jac[1, 3] = self.dc * de_dxdot / self.inertia
        jac[1, 4:] = self.cc / self.inertia
        jac[2, 3] = 1.0
        jac[3, 0] = self.qa * 2.0 * math.pi / self.mass
        jac[3, 2] = -self.spring / self.mass
        jac[3, 3] = -self.damper / self.mass
        jac[4:, 2] = self.bc * de_dx
        jac[4:, 3] = self.bc * de_dxdot
        jac[4:, 4:] = self.ac
        return jac

    def traction(self, states):
        return self.mu * (self.spring * states[2] + self.damper * states[3])


def output_grid():
    n = int(math.floor(T_END_S / OUTPUT_STEP_S * (1.0 + 1e-12)))
    grid = [k * OUTPUT_STEP_S for k in range(n + 1)]
    grid[-1] = T_END_S
    return np.array(grid)


def time_scipy(loop, method, repeats):
    grid = output_grid()
    kwargs = {"jac": loop.jacobian} if method in STIFF_METHODS else {}
    walls, cpus, sol = [], [], None
    for _ in range(repeats):
        w0, c0 = time.perf_counter(), time.process_time()
        sol = solve_ivp(loop.rhs, (0.0, T_END_S), loop.z0(), method=method, t_eval=grid, rtol=RTOL, atol=ATOL,
                        **kwargs)
        cpus.append(time.process_time() - c0)
        walls.append(time.perf_counter() - w0)
    if not sol.success:
        raise RuntimeError(f"solve_ivp {method}: {sol.message}")
    return {"wall_s": statistics.median(walls), "cpu_s": statistics.median(cpus), "rhs": int(sol.nfev),
            "jac": int(sol.njev), "alpha": sol.y[0], "traction": loop.traction(sol.y)}


def run_bench(build, repeats):
    out = subprocess.run([os.path.join(build, "bin", "activeaero-bench"), "--benchmark_filter=BM_ClosedLoop/.*/seed",
                          f"--benchmark_repetitions={repeats}", "--benchmark_report_aggregates_only=true",
                          "--benchmark_format=json"], check=True, capture_output=True, text=True).stdout
    rows = {}
    for b in json.loads(out)["benchmarks"]:
        if b.get("aggregate_name") != "median":
            continue
        name = b["run_name"].split("/")[1]
        scale = {"ms": 1e-3, "us": 1e-6, "ns": 1e-9, "s": 1.0}[b["time_unit"]]
        rows[name] = {"wall_s": b["real_time"] * scale, "cpu_s": b["cpu_time"] * scale, "rhs": int(b["rhs"]),
                      "steps": int(b["steps"]), "linear": b.get("label", "") == "linearised plant"}
    return rows


def cpp_response(build, solver, rtol, atol):
    with tempfile.TemporaryDirectory() as tmp:
        subprocess.run([os.path.join(build, "bin", "activeaero"), "simulate", "--plant", "nonlinear", "--solver", solver,
                        "--set", f"solver.rtol={rtol}", "--set", f"solver.atol={atol}", "-o", tmp],
                       check=True, capture_output=True)
        with open(os.path.join(tmp, "timeseries.csv"), newline="") as f:
            rows = list(csv.DictReader(f))
    return (np.array([float(r["alpha_rad"]) for r in rows]), np.array([float(r["traction_nonlinear_N"]) for r in rows]))


def same_equations(loop, build):
    """Both sides integrated far below the benchmark's tolerance (SciPy DOP853 at 1e-13, ActiveAero
    cvode-bdf at 1e-12/1e-14): what is left of their difference is the difference of the equations.
    Returns the C++ tight traction (the reference) and the difference relative to its peak."""
    _, reference = cpp_response(build, "cvode-bdf", 1e-12, 1e-14)
    sol = solve_ivp(loop.rhs, (0.0, T_END_S), loop.z0(), method="DOP853", t_eval=output_grid(), rtol=1e-13,
                    atol=1e-15)
    return reference, float(np.max(np.abs(loop.traction(sol.y) - reference)) / np.max(np.abs(reference)))


def scaling(build):
    """BM_ClosedLoopScaling: time per run against simulated time (3, 30, 300 s) and against the
    number of outputs (0.1, 1, 10 ms over 3 s); the exponent p of time ∝ size^p by least squares in
    log-log (1 = linear)."""
    out = subprocess.run([os.path.join(build, "bin", "activeaero-bench"), "--benchmark_filter=BM_ClosedLoopScaling",
                          "--benchmark_format=json"], check=True, capture_output=True, text=True).stdout
    series = {}
    for b in json.loads(out)["benchmarks"]:
        _, solver, case = b["name"].split("/")
        kind, value = case.split(":")
        size = float(value.rstrip("ms")) if kind == "t_end" else 3.0 / (float(value.rstrip("ms")) * 1e-3)
        series.setdefault((solver, kind), []).append((size, b["cpu_time"], b["time_unit"]))
    print("\nScaling (BM_ClosedLoopScaling, cpu time): exponent p of time ~ size^p")
    fits = {}
    for (solver, kind), points in sorted(series.items()):
        sizes = np.log([p[0] for p in points])
        times = np.log([p[1] for p in points])
        slope = float(np.polyfit(sizes, times, 1)[0])
        label = "simulated time 3/30/300 s" if kind == "t_end" else "outputs 300/3k/30k (10/1/0.1 ms)"  # sizes ascending, as the cells are sorted
        cells = ", ".join(f"{p[1]:.3g} {p[2]}" for p in sorted(points))
        print(f"  {solver:15s} {label:34s} p = {slope:.3f}   ({cells})")
        fits[f"{solver}/{kind}"] = slope
    return fits


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--build", default="build", help="CMake build directory (default: build)")
    parser.add_argument("--repeats", type=int, default=5, help="timed runs per method, median reported (default 5)")
    parser.add_argument("--json", help="also write the figures to this file")
    parser.add_argument("--scaling", action="store_true", help="also run BM_ClosedLoopScaling and fit the exponents")
    args = parser.parse_args()

    loop = SeedLoop()
    scipy_rows = {m: time_scipy(loop, m, args.repeats) for m in SCIPY_METHODS}
    cpp_rows = run_bench(args.build, args.repeats)
    tight, equations_diff = same_equations(loop, args.build)
    _, traction_ref = cpp_response(args.build, "cvode-bdf", RTOL, ATOL)

    # What rtol = atol = 1e-8 allows: the suspension states are ~1e-5 m, so their absolute tolerance
    # dominates, and it reaches the traction through ΔF_f = μ(k x + b x') as μ(k + b)·atol = 5.6e-4 N.
    # Each side must lie within that of the tight reference, so the two within twice that.
    allowed_N = loop.mu * (loop.spring + loop.damper) * ATOL
    worst = float(np.max(np.abs(traction_ref - tight)))
    print(f"Same equations: SciPy DOP853 (rtol 1e-13) vs ActiveAero cvode-bdf (rtol 1e-12): max |dF_f| / peak = "
          f"{equations_diff:.2e} (bound 1e-7)")
    print(f"ActiveAero cvode-bdf at rtol = atol = {RTOL:g}: max |dF_f - reference| = {worst:.2e} N "
          f"(allowed mu(k + b) atol = {allowed_N:.2e} N)")
    print(f"\nSciPy {__import__('scipy').__version__} solve_ivp (rtol = atol = {RTOL:g}, {len(traction_ref)} outputs, "
          f"median of {args.repeats}):")
    print(f"  {'method':8s} {'wall ms':>9s} {'cpu ms':>9s} {'rhs':>7s} {'jac':>5s}  {'|dF_f - ref| N':>15s} "
          f"{'|dF_f - cvode-bdf| N':>21s}")
    for m, r in scipy_rows.items():
        d_reference = float(np.max(np.abs(r["traction"] - tight)))
        d_cvode = float(np.max(np.abs(r["traction"] - traction_ref)))
        worst = max(worst, d_reference)
        r["max_abs_diff_reference_N"], r["max_abs_diff_cvode_bdf_N"] = d_reference, d_cvode
        print(f"  {m:8s} {r['wall_s'] * 1e3:9.2f} {r['cpu_s'] * 1e3:9.2f} {r['rhs']:7d} {r['jac']:5d}  "
              f"{d_reference:15.2e} {d_cvode:21.2e}")

    best_scipy = min(scipy_rows, key=lambda m: scipy_rows[m]["wall_s"])
    nonlinear = {k: v for k, v in cpp_rows.items() if not v["linear"]}
    best_cpp = min(nonlinear, key=lambda k: nonlinear[k]["wall_s"])
    print(f"\nActiveAero BM_ClosedLoop/<solver>/seed (median of {args.repeats}); ratio = SciPy time / ActiveAero time:")
    print(f"  {'back end':24s} {'wall ms':>9s} {'cpu ms':>9s} {'steps':>6s} {'rhs':>7s} "
          f"{'vs BDF':>8s} {'vs best':>8s}")
    for name, r in cpp_rows.items():
        vs_bdf = scipy_rows["BDF"]["wall_s"] / r["wall_s"]
        vs_best = scipy_rows[best_scipy]["wall_s"] / r["wall_s"]
        r["ratio_vs_scipy_bdf"], r["ratio_vs_scipy_best"] = vs_bdf, vs_best
        note = "  (linearised plant)" if r["linear"] else ""
        print(f"  {name:24s} {r['wall_s'] * 1e3:9.3f} {r['cpu_s'] * 1e3:9.3f} {r['steps']:6d} {r['rhs']:7d} "
              f"{vs_bdf:7.0f}x {vs_best:7.0f}x{note}")
    bdf_ratio = scipy_rows["BDF"]["wall_s"] / cpp_rows["cvode-bdf"]["wall_s"]
    best_ratio = scipy_rows[best_scipy]["wall_s"] / nonlinear[best_cpp]["wall_s"]
    bdf_cpu = scipy_rows["BDF"]["cpu_s"] / cpp_rows["cvode-bdf"]["cpu_s"]
    best_cpu = min(v["cpu_s"] for v in scipy_rows.values()) / min(v["cpu_s"] for v in nonlinear.values())
    print(f"\ncvode-bdf vs SciPy BDF: {bdf_ratio:.0f}x wall ({bdf_cpu:.0f}x cpu)  [target >= 150x]")
    print(f"fastest nonlinear back end ({best_cpp}) vs SciPy's fastest ({best_scipy}): {best_ratio:.0f}x wall "
          f"({best_cpu:.0f}x cpu)  [target >= 200x]")
    fits = scaling(args.build) if args.scaling else {}
    agree = equations_diff <= 1e-7 and worst <= allowed_N
    print(f"responses agree: {'yes' if agree else 'NO'} (same equations to {equations_diff:.1e} of the peak; every "
          f"response within {worst:.2e} N of the reference, allowed {allowed_N:.2e} N)")
    if args.json:
        strip = {m: {k: v for k, v in r.items() if k not in ("alpha", "traction")} for m, r in scipy_rows.items()}
        with open(args.json, "w") as f:
            json.dump({"scipy": strip, "activeaero": cpp_rows, "cvode_bdf_vs_scipy_bdf": bdf_ratio,
                       "fastest_vs_fastest": best_ratio, "equations_rel_diff": equations_diff,
                       "max_abs_diff_N": worst, "scaling_exponents": fits}, f, indent=2)
    return 0 if agree else 1


if __name__ == "__main__":
    sys.exit(main())
