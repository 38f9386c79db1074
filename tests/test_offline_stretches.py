"""The offline scenario loop with the thesis controllers between compiled stretches
(run_offline(stretches=True), ``cycle-sim run SCENARIO --offline``) gives the arrays
of the exchange-by-exchange reference loop (the one the ROS graph is checked
against) to 1e-10: states, commands, outputs, road heights, the stop."""
import numpy as np
import pytest

from cycle_sim.run.offline import run_offline
from cycle_sim.run.scenario import load_scenario


def _pair(name, duration, dt=None):
    sc = load_scenario(name)
    if dt is not None:
        sc.dt = dt
    return run_offline(sc, duration), run_offline(sc, duration, stretches=True)


def _same(ref, fast):
    assert fast["state_names"] == ref["state_names"] and fast["output_names"] == ref["output_names"]
    assert fast["state"].shape == ref["state"].shape
    np.testing.assert_allclose(fast["time"], ref["time"], rtol=0, atol=1e-12)
    for key in ("state", "outputs", "road"):
        a, b = np.asarray(ref[key], float), np.asarray(fast[key], float)
        assert a.shape == b.shape, key
        scale = np.maximum(1.0, np.abs(a))
        assert np.all((np.abs(b - a) <= 1e-10 * scale) | (np.isnan(a) & np.isnan(b))), key
    assert len(fast["cmd"]) == len(ref["cmd"])
    for c_ref, c_fast in zip(ref["cmd"], fast["cmd"]):
        assert c_ref.keys() == c_fast.keys()
        for k in c_ref:
            assert abs(c_fast[k] - c_ref[k]) <= 1e-10 * max(1.0, abs(c_ref[k]))
    assert fast["stopped"] == ref["stopped"]
    assert fast["suspension_events"] == ref["suspension_events"]


def test_speed_and_lean_pi_straight_at_1ms():
    # the thesis's speed PI and lean PID upright at 13 m/s, a 1 ms RK4 step, 10 substeps per update
    ref, fast = _pair("straight_13", 3.0, dt=0.001)
    _same(ref, fast)


def test_cornering_over_a_sine_road():
    # the lean controller holding 30 deg of roll over the thesis's 5 mm road (the road queried per exchange)
    ref, fast = _pair("cornering_13_pitch", 3.0, dt=0.001)
    _same(ref, fast)
    assert np.ptp(np.asarray(fast["road"])) > 0.005        # the road did force the run


def test_braking_with_the_split():
    # the speed ramp down through the drive/brake split (front-dominated), default step
    ref, fast = _pair("braking_front_90", 2.0)
    _same(ref, fast)


def test_the_command_writes_the_reference_arrays(tmp_path):
    # what users run: cycle-sim run SCENARIO --offline --step 0.001 --out FILE.npz, in its own process
    import json
    import os
    import subprocess
    import sys

    out = tmp_path / "run.npz"
    proc = subprocess.run([sys.executable, "-m", "cycle_sim.cli.main", "run", "cornering_13_pitch", "--offline",
                           "--step", "0.001", "--duration", "2", "--out", str(out), "--json"],
                          capture_output=True, text=True, env=dict(os.environ), timeout=120)
    assert proc.returncode == 0, proc.stderr
    summary = json.loads(proc.stdout)
    assert summary["sim_seconds"] == pytest.approx(2.0) and summary["step_s"] == 0.001
    sc = load_scenario("cornering_13_pitch")
    sc.dt = 0.001
    ref = run_offline(sc, 2.0)
    got = np.load(out)
    np.testing.assert_allclose(got["state"], ref["state"], rtol=1e-10, atol=1e-10)
    np.testing.assert_allclose(got["road"], ref["road"], rtol=1e-10, atol=1e-12)
