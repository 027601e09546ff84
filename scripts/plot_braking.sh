#!/usr/bin/env bash
# The designed controller braking from 60 m/s with a 5 N demand, with and without its speed
# feed-forward (README, "Braking"): traction against the demand's ±2 % band, and the flap angle.
#   scripts/plot_braking.sh [CONTROLLER_TOML] [OUT_DIR]      (defaults: out/design/controller.toml, out/braking)
set -euo pipefail
controller=${1:-out/design/controller.toml}
out=${2:-out/braking}
bin=${AEROBIN:-./build/bin/activeaero}
demand=5
mkdir -p "$out"
for filter in 0.003 0; do
  "$bin" simulate -c configs/high-fidelity.toml -c "$controller" --plant nonlinear \
    --set road.profile=flat --set vehicle.speed_m_per_s=60 --set scenario.demand_step_N=$demand \
    --set scenario.t_end_s=2.45 --set controller.speed_feedforward_filter_s=$filter -o "$out/ff-$filter" >/dev/null
done
gnuplot <<GP
set terminal pngcairo size 1000,900 font 'DejaVu Sans,11'
set output '$out/braking.png'
set datafile separator ','
set multiplot layout 3,1 title 'braking from 60 m/s at 6.867 m/s² from t = 1 s, 5 N demand (designed LQI, scheduled)'
set grid
set xrange [0:2.45]
set ylabel 'ΔF_f [N]'
set key bottom left
plot '$out/ff-0/timeseries.csv' every ::1 using 1:7 with lines lw 2 lc rgb '#d73027' title 'feedback alone', \
     '$out/ff-0.003/timeseries.csv' every ::1 using 1:7 with lines lw 2 lc rgb '#1a9850' title 'with the speed feed-forward (τ = 3 ms)', \
     $demand with lines lc rgb 'black' title 'demand'
set ylabel 'ΔF_f [N], zoomed'
set yrange [4.85:5.15]
set key top right
plot '$out/ff-0.003/timeseries.csv' every ::1 using 1:7 with lines lw 2 lc rgb '#1a9850' title 'with the speed feed-forward', \
     $demand*1.02 with lines dt 2 lc rgb 'gray40' title '±2 % of the demand', $demand*0.98 with lines dt 2 lc rgb 'gray40' notitle, \
     $demand with lines lc rgb 'black' title 'demand (the loop aims 0.5 % above)'
set ylabel 'flap angle α [deg]'
set xlabel 'time [s]'
set yrange [*:*]
set key top left
plot '$out/ff-0.003/timeseries.csv' every ::1 using 1:(\$4*180/pi) with lines lw 2 lc rgb '#1a9850' title 'with the speed feed-forward', \
     '$out/ff-0/timeseries.csv' every ::1 using 1:(\$4*180/pi) with lines lw 2 lc rgb '#d73027' title 'feedback alone'
unset multiplot
GP
echo "wrote $out/braking.png"
