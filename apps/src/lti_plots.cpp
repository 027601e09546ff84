// The Bode, Nyquist and root-locus files of lti_analysis.hpp: CSV with a header row naming each
// column and its unit, PNG through gnuplot (pngcairo) with the data inline.
#include "aero/app/lti_analysis.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <stdexcept>

namespace aero::app {

namespace fs = std::filesystem;

namespace {

std::string run_plot(OutputFileSet& files, const std::string& png_name,
                     const std::function<std::string(const fs::path&)>& script) {
  const fs::path png = files.reserve(png_name);
  return render_gnuplot(script(png), png);
}

double percentile(std::vector<double> v, double q) {
  v.erase(std::remove_if(v.begin(), v.end(), [](double x) { return !std::isfinite(x); }), v.end());
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(q * static_cast<double>(v.size() - 1))];
}

/// The worst margins as one line for a plot title.
std::string margin_line(const AllMargins& m) {
  const LoopMargins w = worst_margins(m);
  return fmt::format("GM = {:.4g} dB at {:.4g} rad/s, PM = {:.4g} deg at {:.4g} rad/s, DM = {:.4g} s; closed loop {}",
                     20.0 * std::log10(w.gain_margin), w.gm_frequency_rad_per_s, w.phase_margin_deg,
                     w.pm_frequency_rad_per_s, w.delay_margin_s, m.Stable ? "stable" : "UNSTABLE");
}

/// Value of `y` at the grid point nearest to x (the crossings are on the grid).
double at(const std::vector<double>& grid, const std::vector<double>& y, double x) {
  const auto it = std::lower_bound(grid.begin(), grid.end(), x);
  std::size_t i = static_cast<std::size_t>(it - grid.begin());
  if (i == grid.size() || (i > 0 && std::abs(grid[i - 1] - x) < std::abs(grid[i] - x))) --i;
  return y[i];
}

std::string bode_script(const FrequencyResponse& r, const AllMargins& m, const std::string& title, const fs::path& png) {
  std::string data = "$bode << EOD\n";
  for (std::size_t i = 0; i < r.omega_rad_per_s.size(); ++i) {
    data += fmt::format("{:.10e} {:.10e} {:.10e}\n", r.omega_rad_per_s[i], r.magnitude_dB[i], r.phase_deg[i]);
  }
  data += "EOD\n$gm << EOD\n";
  for (const double w : m.GMFrequency) {
    if (w > 0.0) data += fmt::format("{:.10e} {:.10e}\n", w, at(r.omega_rad_per_s, r.magnitude_dB, w));
  }
  data += "EOD\n$pm << EOD\n";
  for (const double w : m.PMFrequency) data += fmt::format("{:.10e} {:.10e}\n", w, at(r.omega_rad_per_s, r.phase_deg, w));
  data += "EOD\n";
  // A resonance on (or within round-off of) the imaginary axis peaks at hundreds of dB: clip the view.
  const double hi = std::max(10.0, std::min(percentile(r.magnitude_dB, 1.0), percentile(r.magnitude_dB, 0.99) + 20.0));
  const double lo = std::min(-10.0, std::max(percentile(r.magnitude_dB, 0.0), -400.0));
  // Every −180° + k·360° line the unwrapped phase reaches.
  std::string phase_lines;
  const double p_lo = percentile(r.phase_deg, 0.0), p_hi = percentile(r.phase_deg, 1.0);
  for (double k = std::ceil((p_lo + 180.0) / 360.0); -180.0 + 360.0 * k <= p_hi; k += 1.0) {
    phase_lines += fmt::format("{:g} with lines dt 2 lc rgb 'black' {}, ", -180.0 + 360.0 * k,
                               phase_lines.empty() ? "title '-180 deg (mod 360)'" : "notitle");
  }
  if (phase_lines.empty()) phase_lines = "-180 with lines dt 2 lc rgb 'black' title '-180 deg', ";
  std::string arrows;
  const LoopMargins w = worst_margins(m);
  if (std::isfinite(w.gm_frequency_rad_per_s) && w.gm_frequency_rad_per_s > 0.0) {
    arrows += fmt::format("set arrow 1 from {0:.10e}, {1:.10e} to {0:.10e}, 0 lc rgb '#c0392b' lw 2 front\n",
                          w.gm_frequency_rad_per_s, at(r.omega_rad_per_s, r.magnitude_dB, w.gm_frequency_rad_per_s));
  }
  std::string phase_arrow;
  if (std::isfinite(w.pm_frequency_rad_per_s)) {
    const double ph = at(r.omega_rad_per_s, r.phase_deg, w.pm_frequency_rad_per_s);
    phase_arrow = fmt::format("set arrow 2 from {0:.10e}, {1:.10e} to {0:.10e}, {2:.10e} lc rgb '#c0392b' lw 2 front\n",
                              w.pm_frequency_rad_per_s, ph - w.phase_margin_deg, ph);
  }
  return data + fmt::format(
                    "set terminal pngcairo size 1100,850 font 'Sans,10'\nset output '{png}'\n"
                    "set multiplot layout 2,1 title \"{title}\\n{margins}\"\n"
                    "set logscale x\nset format x '10^{{%L}}'\nset grid xtics mxtics ytics\nset key top right\n"
                    "set ylabel 'magnitude [dB]'\nset yrange [{lo}:{hi}]\n{arrows}"
                    "plot $bode using 1:2 with lines lw 2 lc rgb '#2471a3' title '|L(jw)|', "
                    "0 with lines dt 2 lc rgb 'black' title '0 dB', "
                    "$gm using 1:2 with points pt 7 ps 1.3 lc rgb '#c0392b' title 'phase crossovers (gain margins)'\n"
                    "unset arrow\nset autoscale y\nset xlabel 'frequency [rad/s]'\nset ylabel 'phase [deg]'\n"
                    "{phase_arrow}"
                    "plot $bode using 1:3 with lines lw 2 lc rgb '#2471a3' title 'arg L(jw), unwrapped', "
                    "{phase_lines}$pm using 1:2 with points pt 7 ps 1.3 lc rgb '#c0392b' title 'gain crossovers (phase margins)'\n"
                    "unset multiplot\n",
                    fmt::arg("png", png.string()), fmt::arg("title", title), fmt::arg("margins", margin_line(m)),
                    fmt::arg("lo", lo), fmt::arg("hi", hi), fmt::arg("arrows", arrows),
                    fmt::arg("phase_arrow", phase_arrow), fmt::arg("phase_lines", phase_lines));
}

}  // namespace

std::string write_bode(OutputFileSet& files, const TransferFunction& loop, const std::vector<double>& omega,
                       const AllMargins& margins, const std::string& title) {
  const FrequencyResponse r = frequency_response(loop, omega);
  std::string csv = "omega_rad_per_s,magnitude_dB,phase_deg\n";
  for (std::size_t i = 0; i < omega.size(); ++i) {
    csv += fmt::format("{:.10g},{:.10g},{:.10g}\n", omega[i], r.magnitude_dB[i], r.phase_deg[i]);
  }
  files.write("bode.csv", csv);
  return run_plot(files, "bode.png", [&](const fs::path& png) { return bode_script(r, margins, title, png); });
}

namespace {

std::string nyquist_script(const FrequencyResponse& r, const NyquistCount& n, const std::string& title,
                           const fs::path& png) {
  std::string data = "$ny << EOD\n";
  std::vector<double> magnitude;
  for (const Complex& v : r.value) {
    data += fmt::format("{:.10e} {:.10e}\n", v.real(), v.imag());
    magnitude.push_back(std::abs(v));
  }
  data += "EOD\n";
  // Overview: 1.5× the curve's 90th-percentile size (a resonance on the axis sends it to ∞).
  const double range = std::max(2.0, 1.5 * std::min(percentile(magnitude, 1.0), percentile(magnitude, 0.9)));
  const std::string count = n.encirclements ? fmt::format("N = {} clockwise encirclements of -1", *n.encirclements)
                                            : std::string("the curve passes through -1 (closed-loop pole on the axis)");
  const std::string curves =
      "plot $ny using 1:2 with lines lw 2 lc rgb '#2471a3' title 'L(jw), w > 0', "
      "$ny using 1:(-$2) with lines lw 1.5 dt 2 lc rgb '#7fb3d5' title 'w < 0 (mirror)', "
      "'+' using (-1):(0) every ::0::0 with points pt 1 ps 3 lw 3 lc rgb '#c0392b' title 'critical point -1'\n";
  return data +
         fmt::format("set terminal pngcairo size 1300,650 font 'Sans,10'\nset output '{png}'\n"
                     "set multiplot layout 1,2 title \"{title}\\n{count}; P = {p} open-loop RHP poles; Z = N + P = {z} "
                     "closed-loop RHP poles\"\n"
                     "set grid\nset key top left\nset xlabel 'Re L(jw) [-]'\nset ylabel 'Im L(jw) [-]'\n"
                     "set xrange [{nr}:{r}]\nset yrange [{nr}:{r}]\nset size ratio -1\nset title 'overview (the curve leaves the view near a resonance)'\n"
                     "set object 1 circle at 0,0 size 1 fs empty border lc rgb 'gray60' dt 3\n{curves}"
                     "set xrange [-3:1]\nset yrange [-2:2]\nset title 'near the critical point (dotted: unit circle)'\n"
                     "{curves}unset multiplot\n",
                     fmt::arg("png", png.string()), fmt::arg("title", title), fmt::arg("count", count),
                     fmt::arg("p", n.open_loop_rhp_poles), fmt::arg("z", n.closed_loop_rhp_poles), fmt::arg("r", range),
                     fmt::arg("nr", -range), fmt::arg("curves", curves));
}

}  // namespace

std::string write_nyquist(OutputFileSet& files, const TransferFunction& loop, const std::vector<double>& omega,
                          const NyquistCount& count, const std::string& title) {
  const FrequencyResponse r = frequency_response(loop, omega);
  std::string csv = "omega_rad_per_s,re,im\n";
  for (std::size_t i = 0; i < omega.size(); ++i) {
    csv += fmt::format("{:.10g},{:.10g},{:.10g}\n", omega[i], r.value[i].real(), r.value[i].imag());
  }
  files.write("nyquist.csv", csv);
  return run_plot(files, "nyquist.png", [&](const fs::path& png) { return nyquist_script(r, count, title, png); });
}

namespace {

/// View of the root locus: the open-loop poles and zeros and the axis crossings, padded by 15 %.
std::string locus_ranges(const RootLocus& locus, const std::vector<AxisCrossing>& crossings) {
  double x_lo = 0.0, x_hi = 0.0, y = 0.0;
  for (const ComplexVector* rs : {&locus.open_loop_poles, &locus.open_loop_zeros}) {
    for (const Complex& r : *rs) {
      x_lo = std::min(x_lo, r.real());
      x_hi = std::max(x_hi, r.real());
      y = std::max(y, std::abs(r.imag()));
    }
  }
  for (const AxisCrossing& c : crossings) {
    if (std::isfinite(c.omega_rad_per_s)) y = std::max(y, c.omega_rad_per_s);
  }
  const double pad = 0.15 * std::max({x_hi - x_lo, 2.0 * y, 1e-9});
  return fmt::format("set xrange [{}:{}]\nset yrange [{}:{}]\n", x_lo - pad, x_hi + pad, -y - pad, y + pad);
}

std::string locus_script(const RootLocus& locus, const std::vector<AxisCrossing>& crossings,
                         const ComplexVector& marked, const std::string& gain_name, const std::string& title, const fs::path& png) {
  std::string data;
  const std::size_t branches = locus.poles.front().size();
  for (std::size_t b = 0; b < branches; ++b) {
    data += fmt::format("$b{} << EOD\n", b);
    for (const ComplexVector& p : locus.poles) {
      if (b < p.size() && std::isfinite(p[b].real())) data += fmt::format("{:.10e} {:.10e}\n", p[b].real(), p[b].imag());
    }
    data += "EOD\n";
  }
  const auto points = [](const std::string& name, const ComplexVector& z) {
    std::string d = fmt::format("{} << EOD\n", name);
    for (const Complex& c : z) d += fmt::format("{:.10e} {:.10e}\n", c.real(), c.imag());
    return d + "EOD\n";
  };
  data += points("$poles", locus.open_loop_poles) + points("$zeros", locus.open_loop_zeros);
  data += "$cross << EOD\n";
  for (const AxisCrossing& c : crossings) {
    if (c.gain > locus.gain.front() && c.gain < locus.gain.back() && std::isfinite(c.omega_rad_per_s)) {
      data += fmt::format("0 {:.10e} \"{:.4g}\"\n0 {:.10e} \"\"\n", c.omega_rad_per_s, c.gain, -c.omega_rad_per_s);
    }
  }
  data += "EOD\n";
  std::string plots;
  for (std::size_t b = 0; b < branches; ++b) {
    plots += fmt::format("$b{} using 1:2 with lines lw 2 lc {} {}, ", b, b + 1, b == 0 ? "title 'branches'" : "notitle");
  }
  plots += "$poles using 1:2 with points pt 2 ps 2.2 lw 2.5 lc rgb 'black' title 'open-loop poles (x)', "
           "$zeros using 1:2 with points pt 6 ps 2.2 lw 2.5 lc rgb 'black' title 'open-loop zeros (o)', "
           "$cross using 1:2 with points pt 7 ps 1.4 lc rgb '#c0392b' title 'imaginary-axis crossings, labelled with the gain', $cross using 1:2:3 with labels offset 1.5,0.8 font ',9' tc rgb '#c0392b' notitle";
  if (!marked.empty()) {
    data += points("$at", marked);
    plots += ", $at using 1:2 with points pt 7 ps 1.6 lc rgb '#1e8449' title 'closed-loop poles at " + gain_name + "'";
  }
  return data + fmt::format("set terminal pngcairo size 1100,850 font 'Sans,10'\nset output '{}'\n"
                            "set title \"{}\"\nset grid\nset key outside bottom center horizontal\n"
                            "set xlabel 'real axis [1/s]'\nset ylabel 'imaginary axis [rad/s]'\n{}"
                            "set arrow from 0, graph 0 to 0, graph 1 nohead lc rgb 'gray40'\nplot {}\n",
                            png.string(), title, locus_ranges(locus, crossings), plots);
}

}  // namespace

std::string write_rlocus(OutputFileSet& files, const RootLocus& locus, const std::vector<AxisCrossing>& crossings,
                         const ComplexVector& marked_poles, const std::string& gain_name, const std::string& title) {
  const std::size_t branches = locus.poles.front().size();
  std::string csv = "gain";
  for (std::size_t b = 1; b <= branches; ++b) csv += fmt::format(",branch{0}_re_per_s,branch{0}_im_rad_per_s", b);
  csv += "\n";
  for (std::size_t k = 0; k < locus.gain.size(); ++k) {
    csv += fmt::format("{:.10g}", locus.gain[k]);
    for (const Complex& p : locus.poles[k]) csv += fmt::format(",{:.10g},{:.10g}", p.real(), p.imag());
    csv += "\n";
  }
  files.write("rlocus.csv", csv);
  return run_plot(files, "rlocus.png",
                  [&](const fs::path& png) { return locus_script(locus, crossings, marked_poles, gain_name, title, png); });
}

}  // namespace aero::app
