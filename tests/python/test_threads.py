"""The GIL is released while C++ runs: Python threads simulate side by side and get the serial
results bit for bit."""
import threading
import time

import activeaero

CONFIGS = [activeaero.Config(**{"scenario.t_end_s": 0.4}),
           activeaero.Config(**{"scenario.t_end_s": 0.4, "vehicle.speed_m_per_s": 45, "aero.model": "seed-ar"})]


def test_two_threads_give_the_serial_results():
    serial = [activeaero.simulate(cfg).to_csv() for cfg in CONFIGS]
    results = [None, None]

    def run(i):
        results[i] = activeaero.simulate(CONFIGS[i]).to_csv()

    threads = [threading.Thread(target=run, args=(i,)) for i in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert results == serial
    assert serial[0] != serial[1]


def test_the_interpreter_runs_while_a_simulation_does():
    inside = threading.Event()
    done = threading.Event()

    def run():
        inside.set()
        # 300 s simulated (~0.3 s of C++, 60x the default run since the integration loop got
        # faster): long enough that a released GIL gives the loop below thousands of ticks.
        activeaero.simulate(activeaero.Config(**{"scenario.t_end_s": 300.0, "scenario.output_step_s": 0.01}))
        done.set()

    activeaero.simulate()  # warm: pandas imported, so the worker's Python part is short
    worker = threading.Thread(target=run)
    worker.start()
    inside.wait()
    ticks = 0
    while not done.is_set():  # with the GIL held by simulate this loop could not run until it returns
        ticks += 1
        time.sleep(0)
    worker.join()
    # Held, the loop would get the GIL only between inside.set() and the call into C++: a few ticks.
    assert ticks >= 100
