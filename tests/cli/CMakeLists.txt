# The driver as a user runs it. Each case runs activeaero once through run_case.cmake.
set(out_root ${CMAKE_CURRENT_BINARY_DIR}/out)

function(aero_cli_case name)
  cmake_parse_arguments(T "" "EXIT;MATCH;OUTDIR;HEADER" "ARGS;FILES" ${ARGN})
  string(REPLACE ";" "|" args "${T_ARGS}")
  string(REPLACE ";" "|" files "${T_FILES}")
  set(outdir "")
  if(T_OUTDIR)
    set(outdir ${out_root}/${T_OUTDIR})
  endif()
  add_test(NAME cli:${name}
    COMMAND ${CMAKE_COMMAND} -DEXE=$<TARGET_FILE:activeaero> "-DARGS=${args}" -DEXIT=${T_EXIT}
            "-DMATCH=${T_MATCH}" "-DOUTDIR=${outdir}" "-DFILES=${files}" "-DHEADER=${T_HEADER}"
            -P ${CMAKE_CURRENT_SOURCE_DIR}/run_case.cmake)
  set_tests_properties(cli:${name} PROPERTIES TIMEOUT 120)
endfunction()

set(csv_header "^t_s,demand_N,torque_N_m,alpha_rad,downforce_N,normal_force_N,traction_nonlinear_N,electrical_power_W,controller_output_N_m,error_N,torque_linear_N_m,alpha_linear_rad,downforce_linear_N,normal_force_linear_N,traction_linear_N,electrical_power_linear_W,controller_output_linear_N_m,error_linear_N$")

# Commands that succeed.
aero_cli_case(help ARGS --help EXIT 0 MATCH "simulate.*linearize|linearize.*simulate")
aero_cli_case(version ARGS --version EXIT 0 MATCH "activeaero ${PROJECT_VERSION}")
aero_cli_case(config_show ARGS config show EXIT 0 MATCH "\\[suspension\\].*spring_N_per_m = 80000.0")
aero_cli_case(config_show_set ARGS config show --set aero.model=seed-ar EXIT 0 MATCH "model = \"seed-ar\"")
aero_cli_case(config_show_markdown ARGS config show --markdown EXIT 0
  MATCH "\\| `aero.model` \\| `\"seed\"` \\|  \\| `seed`, `seed-ar`, `flat-plate`, `stall` \\|")
aero_cli_case(solvers ARGS solvers EXIT 0 MATCH "cvode-bdf +yes")
aero_cli_case(trim ARGS trim EXIT 0 MATCH "motor torque tau0 \\[N\\*m\\] +60.70")
aero_cli_case(trim_json ARGS trim --json EXIT 0 MATCH "\"torque_N_m\": 60.70")
# Issue 15: trim reports the traction capacity; on the high-fidelity car the flat-plate lift maximum
# at 45 deg limits it (test_capacity checks the value against the plant's Newton steady state).
aero_cli_case(trim_capacity ARGS trim -c ${PROJECT_SOURCE_DIR}/configs/high-fidelity.toml EXIT 0
  MATCH "largest additional traction dF_f \\[N\\] +32\\.2288 +at alpha = 0\\.785398 rad \\(45\\.000 deg\\), limited by: lift maximum.*no loss of traction \\(0 N\\): deliverable down to v = 32\\.20 m/s")
aero_cli_case(trim_capacity_json ARGS trim --json -c ${PROJECT_SOURCE_DIR}/configs/high-fidelity.toml EXIT 0
  MATCH "\"capacity\": {.*\"max_traction_delta_N\": 32\\.228")
# A torque limit below the trim torque (tau0 = 6.8035 N*m): the capacity is flagged, the trim still printed.
aero_cli_case(trim_capacity_unavailable ARGS trim -c ${PROJECT_SOURCE_DIR}/configs/high-fidelity.toml
  --set actuator.torque_limit_N_m=5 EXIT 0
  MATCH "motor torque tau0.*Traction capacity: not available: .*needs tau0 = 6\\.80351 N\\*m, beyond what actuator\\.torque_limit_N_m allows")
aero_cli_case(linearize ARGS linearize EXIT 0 MATCH "DC gain +: 19.69")
aero_cli_case(linearize_json ARGS linearize --json EXIT 0 MATCH "\"transfer_function\"")
# The default run: the report's double-notch loop at 10 N; linear rise 0.400 s / settling 0.602 s.
aero_cli_case(simulate ARGS simulate -o ${out_root}/simulate EXIT 0
  MATCH "RiseTime \\[s\\] +0\\.39[0-9]+ +0\\.4000.*SettlingTime \\[s\\] +0\\.[0-9]+ +0\\.6018"
  OUTDIR simulate FILES timeseries.csv summary.json response.png HEADER "${csv_header}")
aero_cli_case(simulate_json ARGS simulate --json --plant nonlinear -o ${out_root}/simulate_json EXIT 0
  MATCH "\"plant\": \"nonlinear\".*\"stepinfo\".*\"RiseTime\"" OUTDIR simulate_json FILES timeseries.csv summary.json response.png
  HEADER "^t_s,demand_N,torque_N_m,alpha_rad,downforce_N,normal_force_N,traction_nonlinear_N,electrical_power_W,controller_output_N_m,error_N$")
aero_cli_case(simulate_open_loop ARGS simulate --set controller.type=none -o ${out_root}/simulate_open_loop EXIT 0
  MATCH "Open-loop response.*max \\|dev\\|" OUTDIR simulate_open_loop FILES timeseries.csv summary.json response.png
  HEADER "^t_s,torque_N_m,alpha_rad,downforce_N,normal_force_N,traction_nonlinear_N,electrical_power_W,torque_linear_N_m,alpha_linear_rad,downforce_linear_N,normal_force_linear_N,traction_linear_N,electrical_power_linear_W$")
aero_cli_case(linearize_closed_loop ARGS linearize EXIT 0 MATCH "Closed loop with the double-notch controller.*T\\(0\\) = 1\n.*the linear loop is stable")
# lti stepinfo: a second-order system with ωn = 1, ζ = 0.5 has overshoot 100·exp(−πζ/√(1−ζ²)) = 16.303 %
# and peak time π/√(1−ζ²) = 3.6276 s (closed form); MATLAB prints them in its short format.
aero_cli_case(lti_stepinfo ARGS lti stepinfo --num 1 --den "1 1 1" EXIT 0
  MATCH "Overshoot: 16\\.3[0-9]*\n.*PeakTime: 3\\.627")
aero_cli_case(lti_stepinfo_json ARGS lti stepinfo --num 1 --den 1,1,1 --json EXIT 0 MATCH "\"PeakTime\": 3\\.627")
# first_order.csv samples y = 1 − e^(−t) every 10 ms: RiseTime = ln 9 = 2.197 s (closed form).
aero_cli_case(lti_stepinfo_csv ARGS lti stepinfo --csv ${CMAKE_CURRENT_SOURCE_DIR}/first_order.csv --column y EXIT 0
  MATCH "RiseTime: 2\\.19")
# Issue 13: the stall model at the seed's 45 deg trim (configs/high-fidelity.toml cut after its
# aero.model line) has dF_L/dalpha = 0 there; `auto` used to give F = -6.66e8 and a run of nonsense.
aero_cli_case(simulate_no_flap_authority ARGS simulate --set aero.model=stall -o ${out_root}/no_authority EXIT 2
  MATCH "controller.prefilter = \"auto\": the flap has no authority at the trim point: dF_L/dalpha = [-0-9.e]+ N/rad"
  OUTDIR no_authority)
# Physical-range monitors (issue 13): a 5 N*m open-loop step on the seed (hard stops off) drives
# the flap past 90 deg at t = 0.07 s; the run is flagged, not refused: status diverged, warnings in
# summary.json. With --strict the same run stops there: exit 1, no output.
aero_cli_case(simulate_range_warning ARGS simulate --set controller.type=none --set scenario.torque_step_N_m=5
  --set scenario.t_end_s=0.5 -o ${out_root}/range_warning EXIT 0
  MATCH "warning: nonlinear run: flap angle \\(alpha_rad\\) = 1\\.61[0-9]+ rad at t = 0\\.07 s, above the upper limit 1\\.5708 rad.*status diverged"
  OUTDIR range_warning FILES timeseries.csv summary.json response.png)
aero_cli_case(simulate_strict ARGS simulate --set controller.type=none --set scenario.torque_step_N_m=5 --strict
  -o ${out_root}/strict EXIT 1
  MATCH "--strict: the nonlinear run stopped at t = 0\\.07 s: flap angle \\(alpha_rad\\)" OUTDIR strict)
aero_cli_case(simulate_strict_key ARGS simulate --set controller.type=none --set scenario.torque_step_N_m=5
  --set scenario.strict=true -o ${out_root}/strict_key EXIT 1 MATCH "--strict: the nonlinear run stopped" OUTDIR strict_key)
# A run that fails after leaving the model's range says so: the 50 N*m step spends its step budget.
aero_cli_case(simulate_failure_range_note ARGS simulate --set controller.type=none --set scenario.torque_step_N_m=50
  -o ${out_root}/failure_range_note EXIT 1
  MATCH "STEP_BUDGET.*before it failed, flap angle \\(alpha_rad\\) = [0-9.]+ rad at t = 0\\.021 s" OUTDIR failure_range_note)
# A loop whose DC gain is ~1e-10 (controller.gain 1e-12): 1/T(0) = 1e10 would be rounding noise.
aero_cli_case(simulate_tiny_dc_gain ARGS simulate --set controller.gain=1e-12 -o ${out_root}/tiny_dc_gain EXIT 2
  MATCH "the linear loop's DC gain T\\(0\\) = [0-9.e-]+ is too small to invert.*give controller.prefilter a number"
  OUTDIR tiny_dc_gain)
aero_cli_case(lti_stepinfo_bad_num ARGS lti stepinfo --num "1 x" --den "1 1" EXIT 2 MATCH "--num '1 x': 'x' is not a finite number")
aero_cli_case(lti_stepinfo_bad_limits ARGS lti stepinfo --num 1 --den "1 1" --rise-limits 0.9,0.1 EXIT 2 MATCH "--rise-limits")
# JSON keeps "unbounded" apart from "undefined" (json_number): 1/(s² + s) has Peak = PeakTime = Inf
# and every other field NaN, as in MATLAB and python-control.
aero_cli_case(lti_stepinfo_json_inf ARGS lti stepinfo --num 1 --den "1 1 0" --json EXIT 0
  MATCH "\"Overshoot\": null,\n  \"Peak\": \"Inf\",\n  \"PeakTime\": \"Inf\"")
# python-control's pole_cancellation system: the slow, nearly cancelled mode carries the response
# past 1 (exact peak 1.0000543 at 1.96 ms, overshoot 0.0054 %; closed form in test_step_metrics).
aero_cli_case(lti_stepinfo_pole_cancellation ARGS lti stepinfo --num "1.067e5 5.791e4" --den "10.67 1.067e5 5.791e4"
  EXIT 0 MATCH "Overshoot: 0\\.0054\n.*PeakTime: 0\\.0020")
# Discrete time: 1/(z − 0.5), Ts = 0.1 s, y[k] = 2(1 − 2⁻ᵏ): RiseTime 0.3 s, SettlingTime 0.6 s.
aero_cli_case(lti_stepinfo_discrete ARGS lti stepinfo --num 1 --den "1 -0.5" --ts 0.1 EXIT 0
  MATCH "RiseTime: 0\\.3000\n.*SettlingTime: 0\\.6000\n.*SettlingMin: 1\\.8750")
aero_cli_case(lti_stepinfo_ts_zero ARGS lti stepinfo --num 1 --den "1 -0.5" --ts 0 EXIT 2 MATCH "--ts 0: the sample time")
aero_cli_case(lti_stepinfo_ts_negative ARGS lti stepinfo --num 1 --den "1 -0.5" --ts -1 EXIT 2 MATCH "--ts -1: the sample time")
aero_cli_case(lti_stepinfo_ts_csv ARGS lti stepinfo --csv ${CMAKE_CURRENT_SOURCE_DIR}/first_order.csv --ts 0.1 EXIT 2
  MATCH "--ts 0.1 applies to a model")
# lsiminfo: MATLAB's documented impulse example; TransientTime 22.8700 as MATLAB's SettlingTime.
aero_cli_case(lti_lsiminfo ARGS lti lsiminfo --num "1 -1" --den "1 2 3 4" EXIT 0
  MATCH "TransientTime: 22\\.8700\n.*Min: -0\\.4270")
aero_cli_case(lti_lsiminfo_csv_json ARGS lti lsiminfo --csv ${CMAKE_CURRENT_SOURCE_DIR}/first_order.csv --column y --json
  EXIT 0 MATCH "\"SettlingTime\": 3\\.90")
aero_cli_case(lti_lsiminfo_integrator ARGS lti lsiminfo --num 1 --den "1 1 0" EXIT 2 MATCH "pole on the stability boundary")
aero_cli_case(lti_stepinfo_missing_column ARGS lti stepinfo --csv ${CMAKE_CURRENT_SOURCE_DIR}/first_order.csv --column z EXIT 2
  MATCH "--column z: no such column")

# Bad input: exit 2, a message naming the key and value, and nothing written.
aero_cli_case(no_subcommand EXIT 2 MATCH "subcommand")
aero_cli_case(unknown_subcommand ARGS fly EXIT 2 MATCH "fly")
aero_cli_case(unknown_key ARGS simulate -o ${out_root}/unknown_key --set aero.flap_colour=red EXIT 2
  MATCH "unknown key.*aero.flap_colour" OUTDIR unknown_key)
aero_cli_case(negative_mass ARGS simulate -o ${out_root}/negative_mass --set vehicle.corner_mass_kg=-375 EXIT 2
  MATCH "vehicle.corner_mass_kg = -375: must be > 0 kg" OUTDIR negative_mass)
# Issue 14: an open-loop command above the stated torque limit is refused (75 N*m; tau0 = 6.8035 N*m, activeaero trim).
aero_cli_case(open_loop_torque_limit ARGS simulate -c ${PROJECT_SOURCE_DIR}/configs/high-fidelity.toml
  --set controller.type=none --set scenario.torque_step_N_m=70 -o ${out_root}/open_loop_torque_limit EXIT 2
  MATCH "scenario.torque_step_N_m = 70 N\\*m: the open-loop command tau0 \\+ step = 76\\.80[0-9]* N\\*m exceeds actuator.torque_limit_N_m = 75"
  OUTDIR open_loop_torque_limit)
aero_cli_case(nan_value ARGS simulate -o ${out_root}/nan_value --set suspension.damper_N_s_per_m=nan EXIT 2
  MATCH "suspension.damper_N_s_per_m = nan: must be a finite number" OUTDIR nan_value)
aero_cli_case(wrong_type ARGS trim --set vehicle.speed_m_per_s=fast EXIT 2 MATCH "vehicle.speed_m_per_s = \"fast\": expected a number")
aero_cli_case(missing_file ARGS trim -c ${CMAKE_CURRENT_SOURCE_DIR}/no_such_file.toml EXIT 2 MATCH "no_such_file.toml")
aero_cli_case(syntax_error ARGS simulate -o ${out_root}/syntax_error -c ${CMAKE_CURRENT_SOURCE_DIR}/bad_syntax.toml EXIT 2
  MATCH "bad_syntax.toml:2:[0-9]+: TOML syntax error" OUTDIR syntax_error)
# solver.atol is one number; per-state tolerances go by state name, checked against the built problem.
aero_cli_case(atol_array ARGS simulate -o ${out_root}/atol_array --set "solver.atol=[1e-10,1e-10,1e-10,1e-10]" EXIT 2
  MATCH "solver.atol = an array: .*\\[solver.atol_per_state\\]" OUTDIR atol_array)
aero_cli_case(atol_unknown_state ARGS simulate -o ${out_root}/atol_unknown_state
  --set solver.atol_per_state.flap_angle=1e-10 EXIT 2
  MATCH "solver.atol_per_state.flap_angle = 1e-10: 'flap_angle' is not a state.*alpha_rad" OUTDIR atol_unknown_state)
aero_cli_case(bad_plant ARGS simulate --plant quantum -o ${out_root}/bad_plant EXIT 2 MATCH "--plant quantum" OUTDIR bad_plant)
aero_cli_case(bad_solver ARGS simulate --set solver.name=euler -o ${out_root}/bad_solver EXIT 2
  MATCH "solver.name = \"euler\": unknown value" OUTDIR bad_solver)

# Other back ends and the cross-implementation check.
aero_cli_case(simulate_solver ARGS simulate --solver odeint-dopri5 --plant linear -o ${out_root}/simulate_solver EXIT 0
  MATCH "odeint-dopri5: ok" OUTDIR simulate_solver FILES timeseries.csv summary.json response.png)
aero_cli_case(simulate_solver_all ARGS simulate --solver all --plant linear --set scenario.t_end_s=1 EXIT 0
  MATCH "reference exact-lti.*cvode-bdf.*largest \\(relative\\)")
aero_cli_case(simulate_bad_solver ARGS simulate --solver euler -o ${out_root}/simulate_bad_solver EXIT 2
  MATCH "solver.name = \"euler\": unknown value" OUTDIR simulate_bad_solver)
aero_cli_case(study_solvers ARGS study solvers --tolerances 1e-4,1e-6 --repeats 1 --set scenario.t_end_s=0.5
  -o ${out_root}/study_solvers EXIT 0 MATCH "exact-lti" OUTDIR study_solvers
  FILES work_precision.csv work_precision.json work_precision.png)
aero_cli_case(study_bad_tolerance ARGS study solvers --tolerances 1e-4,x -o ${out_root}/study_bad_tolerance EXIT 2
  MATCH "--tolerances '1e-4,x': 'x' is not a finite number" OUTDIR study_bad_tolerance)

# study linearization (issue 9): the seed's small-demand sweep gives the envelope on the console
# (the bisected bound lies between the grid's 8.1 N and 12.3 N; 11.2 N at t_end 3 s) and its files.
aero_cli_case(study_linearization ARGS study linearization --set scenario.t_end_s=1 --sweep scenario.demand_step_N=1:20:5:log
  -o ${out_root}/study_linearization EXIT 0
  MATCH "exponent of max \\|error\\| over the 4 smallest amplitudes: (1\\.9[5-9]|2\\.0[0-4]).*linear model within 5 % for scenario.demand_step_N <= 1[01]\\.[0-9]+ N"
  OUTDIR study_linearization FILES points.csv points.json summary.json envelope.json base_config.toml relative_error.png)
aero_cli_case(study_linearization_2d ARGS study linearization --set scenario.t_end_s=1 --sweep vehicle.speed_m_per_s=38,40,42
  --sweep scenario.demand_step_N=1,20 --json -o ${out_root}/study_linearization_2d EXIT 0
  MATCH "\"upper_reason\": \"unstable\"" OUTDIR study_linearization_2d
  FILES points.csv points.json summary.json envelope.json base_config.toml relative_error_map.png)
aero_cli_case(study_linearization_shard ARGS study linearization --set scenario.t_end_s=0.5 --sweep scenario.demand_step_N=1,2,3
  --shard 1/2 -o ${out_root}/study_linearization_shard EXIT 0 MATCH "1 point\\(s\\) \\(shard 1/2 of 3\\)"
  OUTDIR study_linearization_shard FILES points.csv points.json summary.json base_config.toml)
aero_cli_case(study_linearization_bad_key ARGS study linearization --sweep aero.flap_colour=1,2 -o ${out_root}/study_bad_key
  EXIT 2 MATCH "--sweep aero.flap_colour=1,2: 'aero.flap_colour' is not a numeric configuration key" OUTDIR study_bad_key)
aero_cli_case(study_linearization_bad_spec ARGS study linearization --sweep scenario.demand_step_N=0:10:5:log
  -o ${out_root}/study_bad_spec EXIT 2 MATCH "a log range needs start and stop > 0" OUTDIR study_bad_spec)
aero_cli_case(study_linearization_bad_point ARGS study linearization --sweep vehicle.speed_m_per_s=40,-3
  -o ${out_root}/study_bad_point EXIT 2 MATCH "vehicle.speed_m_per_s = -3: must be > 0 m/s" OUTDIR study_bad_point)
aero_cli_case(study_linearization_bad_shard ARGS study linearization --sweep scenario.demand_step_N=1,2 --shard 2/2
  -o ${out_root}/study_bad_shard EXIT 2 MATCH "--shard 2/2: expected K/N with 0 <= K < N" OUTDIR study_bad_shard)
aero_cli_case(study_linearization_bad_metric ARGS study linearization --sweep scenario.demand_step_N=1,2 --metric peak
  -o ${out_root}/study_bad_metric EXIT 2 MATCH "--metric peak: unknown metric; allowed: relative_error_pct" OUTDIR study_bad_metric)
aero_cli_case(study_merge_missing ARGS study merge ${out_root}/no_such_shard -o ${out_root}/study_merge_missing EXIT 2
  MATCH "study merge: cannot read '.*no_such_shard/summary.json'" OUTDIR study_merge_missing)
# Killed (SIGKILL) and interrupted (SIGINT) studies resume to byte-for-byte the uninterrupted output.
add_test(NAME cli:study_linearization_resume
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/study_resume_case.sh ${out_root}/study_resume $<TARGET_FILE:activeaero>)
set_tests_properties(cli:study_linearization_resume PROPERTIES TIMEOUT 300)

# The high-fidelity plant at a demand far beyond the linear range: it runs to the end, the flap
# stays inside its stops, and the stop contacts are reported as events.
aero_cli_case(high_fidelity_300N ARGS simulate -c ${PROJECT_SOURCE_DIR}/configs/high-fidelity.toml
  --set scenario.demand_step_N=300 --plant nonlinear -o ${out_root}/high_fidelity_300N EXIT 0
  MATCH "events: .*flap_upper_stop x[0-9]+" OUTDIR high_fidelity_300N FILES timeseries.csv summary.json response.png)
aero_cli_case(hard_stops_outside ARGS trim --set actuator.hard_stops=true --set actuator.angle_max_rad=0.5 EXIT 2
  MATCH "aero.trim_angle_rad = 0.78[0-9]* lies outside the flap stops")

# A solver failure: exit 1, the time, step size and CVODE's flag, and nothing written.
aero_cli_case(solver_failure ARGS simulate --set solver.max_steps=2 -o ${out_root}/solver_failure EXIT 1
  MATCH "solver failure: cvode-bdf failed at t = .* \\(step size h = .*CV_TOO_MUCH_WORK" OUTDIR solver_failure)

# Interrupted runs (issue 13): SIGINT or SIGTERM mid-run stops the driver with 128 + signal, a
# message giving the time reached, and no output directory. The runs are made long (ten hours of
# simulated time on a coarse output grid) so that they are still integrating when the signal comes.
function(aero_interrupt_case name signal)
  add_test(NAME cli:${name}
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/interrupt_case.sh ${signal} 1.5 ${out_root}/${name}
            $<TARGET_FILE:activeaero> ${ARGN} -o ${out_root}/${name})
  set_tests_properties(cli:${name} PROPERTIES TIMEOUT 120)
endfunction()
aero_interrupt_case(interrupt_simulate_sigint INT simulate --set scenario.t_end_s=36000 --set scenario.output_step_s=0.1)
aero_interrupt_case(interrupt_simulate_sigterm TERM simulate --solver odeint-dopri5 --set scenario.t_end_s=36000
  --set scenario.output_step_s=0.1)
aero_interrupt_case(interrupt_study_sigterm TERM study solvers --tolerances 1e-4,1e-6 --repeats 1
  --set scenario.t_end_s=36000 --set scenario.output_step_s=0.1)

# lti margin/bode/nyquist/rlocus and analyze (issue 10). MATLAB's allmargin example
# (mathworks.com/help/control/ref/dynamicsystem.allmargin.html): GM 3.6 at 3.1623, PM 29.1104 at
# 1.7844, DM 0.2847; K/(s(s+1)(s+2)) is stable for 0 < K < 6 (Routh).
aero_cli_case(lti_margin ARGS lti margin --num 25 --den "1 10 10 10" EXIT 0
  MATCH "GainMargin  \\[-\\]     : 3\\.6\n.*PhaseMargin \\[deg\\]   : 29\\.110.*DelayMargin \\[s\\]     : 0\\.2847")
aero_cli_case(lti_margin_json ARGS lti margin --num 25 --den "1 10 10 10" --json EXIT 0
  MATCH "\"allmargin\".*\"GainMargin\": \\[\n +3\\.6.*\"margin\".*\"PhaseMargin\": 29\\.110")
aero_cli_case(lti_margin_none ARGS lti margin --num 1 --den "1 1" --json EXIT 0 MATCH "\"GainMargin\": \"Inf\"")
aero_cli_case(lti_bode ARGS lti bode --num 1 --den "1 3 2 0" -o ${out_root}/lti_bode EXIT 0 MATCH "GMFrequency \\[rad/s\\] : 1\\.41421"
  OUTDIR lti_bode FILES bode.csv bode.png HEADER "^omega_rad_per_s,magnitude_dB,phase_deg$")
aero_cli_case(lti_nyquist ARGS lti nyquist --num 10 --den "1 3 2 0" -o ${out_root}/lti_nyquist EXIT 0
  MATCH "N = 2 clockwise encirclements of -1, P = 0 open-loop RHP poles, Z = N \\+ P = 2"
  OUTDIR lti_nyquist FILES nyquist.csv nyquist.png HEADER "^omega_rad_per_s,re,im$")
aero_cli_case(lti_rlocus ARGS lti rlocus --num 1 --den "1 3 2 0" --at-gain 6 -o ${out_root}/lti_rlocus EXIT 0
  MATCH "Stable gain intervals of K within 0:inf: \\(0, 6\\).*at K = 6 \\(NOT stable\\)"
  OUTDIR lti_rlocus FILES rlocus.csv rlocus.png HEADER "^gain,branch1_re_per_s,branch1_im_rad_per_s,")
aero_cli_case(lti_rlocus_json ARGS lti rlocus --num 1 --den "1 3 3 1" --gain-range -inf:inf --json -o ${out_root}/lti_rlocus_json
  EXIT 0 MATCH "\"stable_gain_intervals\": .\n +.\n +-1\\.0[0-9]*,\n +8\\.0" OUTDIR lti_rlocus_json FILES rlocus.csv rlocus.png)
aero_cli_case(lti_rlocus_loop ARGS lti rlocus --loop -o ${out_root}/lti_rlocus_loop EXIT 0
  MATCH "configured double-notch loop.*Stable gain intervals of controller.gain within 0:inf: \\(0, 0\\.1048"
  OUTDIR lti_rlocus_loop FILES rlocus.csv rlocus.png)
aero_cli_case(analyze ARGS analyze -o ${out_root}/analyze EXIT 0
  MATCH "lies in \\(0, 0\\.104812\\): it may grow by 37\\.39x.*RiseTime: 0\\.4000"
  OUTDIR analyze FILES analysis.json bode.csv bode.png nyquist.csv nyquist.png rlocus.csv rlocus.png)
# Bad input: a clear message, exit 2, no output left behind.
aero_cli_case(lti_margin_improper ARGS lti margin --num "1 2 3" --den "1 1" EXIT 2 MATCH "improper")
aero_cli_case(lti_margin_zero_den ARGS lti margin --num 1 --den "0 0" EXIT 2 MATCH "the denominator is zero")
aero_cli_case(lti_margin_nan ARGS lti margin --num nan --den "1 1" EXIT 2 MATCH "--num 'nan': 'nan' is not a finite number")
aero_cli_case(lti_margin_both ARGS lti margin --num 1 --den "1 1" --loop EXIT 2 MATCH "either --num/--den or --loop")
aero_cli_case(lti_rlocus_empty_range ARGS lti rlocus --num 1 --den "1 1" --gain-range 5:1 -o ${out_root}/lti_rlocus_empty
  EXIT 2 MATCH "--gain-range '5:1': the range is empty" OUTDIR lti_rlocus_empty)
aero_cli_case(lti_bode_half_grid ARGS lti bode --num 1 --den "1 1" --w-min 0.1 -o ${out_root}/lti_bode_half EXIT 2
  MATCH "--w-min and --w-max go together" OUTDIR lti_bode_half)
aero_cli_case(analyze_open_loop ARGS analyze --set controller.type=none -o ${out_root}/analyze_open EXIT 2
  MATCH "controller.type = \"none\": there is no loop to analyse" OUTDIR analyze_open)

# Issue 15: design writes its fragment and report; bad input is refused with nothing left behind.
aero_cli_case(design_high_fidelity ARGS design -c ${PROJECT_SOURCE_DIR}/configs/high-fidelity.toml -o ${out_root}/design
  EXIT 0 MATCH "v = +40 m/s +G0 = 5\\.81 +GM = +8\\.19 dB +PM = +47\\.4 deg.*wrote .*controller\\.toml"
  OUTDIR design FILES controller.toml design.json)
aero_cli_case(design_no_authority ARGS design --set aero.model=stall -o ${out_root}/design_no_authority EXIT 2
  MATCH "design: the flap has no authority at aero.trim_angle_rad = 0.785398" OUTDIR design_no_authority)
aero_cli_case(design_bad_speed ARGS design -c ${PROJECT_SOURCE_DIR}/configs/high-fidelity.toml --speeds 20,-5
  -o ${out_root}/design_bad_speed EXIT 2 MATCH "vehicle.speed_m_per_s = -5" OUTDIR design_bad_speed)
aero_cli_case(design_knob_per_speed_mismatch ARGS design -c ${PROJECT_SOURCE_DIR}/configs/high-fidelity.toml
  --speeds 20,30 --regulator-decay 1,2,3 -o ${out_root}/design_knob_mismatch EXIT 2
  MATCH "design: --regulator-decay has 3 values for 2 design speeds: give one, or one per speed"
  OUTDIR design_knob_mismatch)
aero_cli_case(state_space_mismatch ARGS simulate --set controller.type=state-space "--set" "controller.ss_a=[[-1.0]]"
  "--set" "controller.ss_b=[[1.0], [2.0]]" "--set" "controller.ss_c=[[1.0]]" -o ${out_root}/ss_mismatch EXIT 2
  MATCH "controller: B is 2x1, expected 1x1" OUTDIR ss_mismatch)
# The seed's double notch on the high-fidelity car meets the specification nowhere (study spec at
# one speed; test_design checks the designed controller's points).
aero_cli_case(spec_seed_40 ARGS study spec -c ${PROJECT_SOURCE_DIR}/configs/high-fidelity.toml --speeds 40
  --fractions 0.25 --braking-demands 1 -o ${out_root}/spec_seed EXIT 0
  MATCH "constant +40 +1 +3% .*FAIL: settling steady-state error.*0 of 3 points meet the specification"
  OUTDIR spec_seed FILES spec.csv spec.json spec.png)
aero_cli_case(spec_zero_braking_demand ARGS study spec --braking-demands 1,0 -o ${out_root}/spec_zero_braking EXIT 2
  MATCH "--braking-demands: .*0" OUTDIR spec_zero_braking)
aero_cli_case(spec_open_loop ARGS study spec --set controller.type=none -o ${out_root}/spec_open EXIT 2
  MATCH "the specification is for a closed loop" OUTDIR spec_open)
# A demand beyond the capacity (32.23 N at 40 m/s on the high-fidelity car) is flagged with the
# number and the limit, not silently attempted.
aero_cli_case(simulate_demand_beyond_capacity ARGS simulate -c ${PROJECT_SOURCE_DIR}/configs/high-fidelity.toml
  --set road.profile=flat --set vehicle.speed_profile=constant --set scenario.demand_step_N=40 --plant linear
  -o ${out_root}/beyond_capacity EXIT 0
  MATCH "WARNING: the demand 40 N is beyond what the flap can hold at 40 m/s: at most 32\\.23 N at alpha = 0\\.7854 rad \\(45\\.0 deg\\), limited by lift maximum"
  OUTDIR beyond_capacity FILES timeseries.csv summary.json response.png)
