"""Roads as input data (issue 19): a road profile sampled along the straight
path is an input schedule of ``cycle-sim simulate`` (RK4 in C, one row per
step), and ``cycle-sim ensemble`` gives every run an ISO 8608 road of its own
(one seed per run, the rows per run in the batched C stepper).

Checked against: the profile's own ``height`` (the block angle-addition
synthesis), the same Run stepped in Python with the schedule as its input
function, the lockstep loop that queries the road at the contact points
every exchange (the ROS graph's way), the numpy reference path, the scalar
C loop, the single-run stepper for a run's own seed, and linearity (an ISO
class four times the spectral density doubles the response)."""
from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from cycle_sim.run import inputs as S
from cycle_sim.run.run import Run
from cycle_sim.run.simulator import InitialCondition
from cycle_sim.world.road import make_profile

SINE = {"type": "sine", "amplitude": 0.005, "wavelength": 5.0, "start": 3.0}


def _run(duration, fast=True):
    return Run("sl2001", InitialCondition(13.0, kind="straight"), dt=1e-3, exchange_period=1e-3,
               duration=duration, fast=fast)


def _schedule(run, road):
    parts = S.road_parts(run.model, run.sim.x0, run.sim.inputs0, make_profile(road), 13.0)
    return S.Schedule(run.model.inputs, run.sim.inputs0, run.sim.dt, parts)


@pytest.mark.parametrize("s0, n", [(1.3, 5000), (-2.0, 777), (0.0, 1), (40.0, 20001)])
def test_iso8608_block_synthesis_equals_the_sum_of_waves(s0, n):
    road = make_profile({"type": "iso8608", "iso_class": "D", "seed": 11, "start": 0.5})
    ds = 13.0 * 1e-3
    direct = road.height(s0 + np.arange(n) * ds)
    fast = road.height_uniform(s0, ds, n)
    assert np.max(np.abs(fast - direct)) <= 1e-12 * road.amplitudes.sum()
    assert np.all(fast[s0 + np.arange(n) * ds < 0.5] == 0.0)          # nothing before the start


def test_road_schedule_in_c_equals_the_python_step_loop():
    road = {"type": "iso8608", "iso_class": "C", "seed": 4, "fade_in": 1.0}
    a, b = _run(0.6), _run(0.6)
    b.CHUNK_STEPS = 257
    sch = _schedule(a, road)
    ref, _, _ = a.step_loop(sch)
    fast, _, _ = b.simulate(sch)
    cols = [a.model.inputs.index(w.road_input) for w in a.model.wheels]
    assert np.ptp(fast.inputs[:, cols]) > 1e-3                        # the road is there
    assert np.max(np.abs(ref.inputs - fast.inputs)) < 1e-12
    scale = np.maximum(1.0, np.abs(ref.x).max(axis=0))
    assert np.max(np.abs(ref.x - fast.x) / scale) < 1e-10


def test_road_along_the_path_agrees_with_the_road_queried_at_the_contacts():
    """The lockstep loop (no controllers, 1 ms exchanges) reads the road under
    the moving contact points; the schedule samples it at s0 + v t.  At a
    held speed the two roads differ by well under 1 % of the amplitude, and so
    do the responses (pitch, heave, pitch rate: 0.5 % of their range)."""
    from cycle_sim.run.offline import run_offline
    from cycle_sim.run.scenario import scenario_from_dict

    sc = scenario_from_dict({"name": "road_check", "machine": "sl2001", "duration": 3.0, "mode": "lockstep",
                             "initial": {"speed": 13.0, "roll": 0.0, "kind": "straight"},
                             "dt": 0.001, "exchange_period": 0.001, "road": SINE,
                             "controller": {"speed": {"enabled": False}, "lean": {"enabled": False}}})
    off = run_offline(sc)
    run = _run(3.0)
    res, stopped, _ = run.simulate(_schedule(run, SINE))
    assert stopped is None
    m = run.model
    for i, wheel in enumerate(m.wheels):
        h = res.inputs[:, m.inputs.index(wheel.road_input)]
        assert np.ptp(h) > 1.9 * SINE["amplitude"]
        assert np.max(np.abs(h - off["road"][:len(h), i])) < 0.01 * SINE["amplitude"]
    ours = np.array([run.view.state(t, x) for t, x in zip(res.t, res.x)])
    theirs = off["state"][:len(ours)]
    for name in ("pitch", "z", "pitch_rate"):
        j = off["state_names"].index(name)
        assert np.ptp(theirs[:, j]) > 0
        assert np.max(np.abs(ours[:, j] - theirs[:, j])) < 5e-3 * np.ptp(theirs[:, j]), name


def test_ensemble_road_rows_simd_equal_scalar_and_numpy():
    from cycle_sim.model.compiled import batch_kernel
    from cycle_sim.run.ensemble import _numpy_batch, _road_rows

    run = _run(0.05)
    m, x0, u0 = run.model, run.sim.x0, run.sim.inputs0
    kern = batch_kernel(m, required=True)
    nsteps = 40
    cols, R = _road_rows(m, x0, u0, {"type": "iso8608", "iso_class": "E", "seed": 0, "fade_in": 0.0,
                                     "start": -5.0, "waves": 400, "n_min": 0.011, "n_max": 2.83,
                                     "coordinate": "path"}, [3, 8, 9], 13.0, 1e-3, nsteps)
    assert R.shape == (3, nsteps, 2) and np.ptp(R[:, :, 0] - R[0, :, 0]) > 1e-4   # three different roads
    sel = [m.state_names.index(s) for s in ("pitch", "pitch_rate", "fork")]
    X0 = np.tile(x0, (3, 1))
    outs = []
    for simd in (False, True):
        X = X0.copy()
        outs.append((X,) + kern.rk4_batch(0.0, X, u0, 1e-3, nsteps, 4, sel, None, simd=simd, row_inputs=cols, R=R))
    for a, b in zip(*outs):
        np.testing.assert_array_equal(a, b)
    Xn = X0[:2].copy()
    rec, peak, status, done = _numpy_batch(m, Xn, np.tile(u0, (2, 1)), 1e-3, nsteps, 4, sel, None, cols, R[:2])
    assert np.all(status == 0) and np.all(done == nsteps)
    scale = np.maximum(1.0, np.abs(Xn).max(axis=0))
    assert np.max(np.abs(Xn - outs[1][0][:2]) / scale) < 1e-10
    assert np.max(np.abs(rec - outs[1][1][:2])) < 1e-10


def test_ensemble_run_equals_the_single_run_on_its_own_seed_and_scales_with_the_class():
    from cycle_sim.run.ensemble import run_ensemble

    kw = dict(machine="sl2001", speed=13.0, count=4, duration=1.0, seed=7)
    c = run_ensemble(road={"type": "iso8608", "iso_class": "B", "fade_in": 0.5}, **kw)
    d = run_ensemble(road={"type": "iso8608", "iso_class": "C", "fade_in": 0.5}, **kw)
    seeds = c.draws["road_seed"]
    assert len(set(seeds.tolist())) == 4 and np.array_equal(seeds, d.draws["road_seed"])
    assert c.summary["failures"]["count"] == 0
    # run 2 again on its own, as `cycle-sim simulate --road type=iso8608,iso_class=B,seed=S` does
    run = _run(1.0)
    res, _, _ = run.simulate(_schedule(run, {"type": "iso8608", "iso_class": "B", "fade_in": 0.5,
                                             "seed": int(seeds[2])}))
    scale = np.maximum(1.0, np.abs(res.x).max(axis=0))
    assert np.max(np.abs(res.x[-1] - c.final[2]) / scale) < 1e-9
    # class C has four times the spectral density of B: the same seeds give roads twice as high,
    # and the (nearly linear) in-plane response doubles
    j = c.signals.index("pitch_rate")
    ratio = d.peak[:, j] / c.peak[:, j]
    assert np.all(np.abs(ratio - 2.0) < 0.03), ratio
    assert c.summary["peak_pitch_rate_rad_s"]["n"] == 4


def test_road_options_on_the_commands(tmp_path):
    bad = subprocess.run([sys.executable, "-m", "cycle_sim.cli.main", "simulate", "--machine", "sl2001",
                          "--speed", "13", "--road", "type=sine,amplitude=0.01"], capture_output=True, text=True)
    assert bad.returncode == 2 and bad.stderr.count("\n") == 1 and "wavelength" in bad.stderr
    out = tmp_path / "ens"
    ok = subprocess.run([sys.executable, "-m", "cycle_sim.cli.main", "ensemble", "--machine", "sl2001",
                         "--speed", "13", "--count", "3", "--duration", "0.2", "--seed", "1",
                         "--road", "type=iso8608,iso_class=B", "--json", "-o", str(out)],
                        capture_output=True, text=True)
    assert ok.returncode == 0, ok.stderr
    summary = json.loads(ok.stdout)
    assert summary["road"]["iso_class"] == "B" and summary["steps"] == 3 * 200
    header = (out / "runs.csv").read_text().splitlines()[0].split(",")
    assert "road_seed" in header


def test_ensemble_on_a_road_without_seeds_equals_the_single_run():
    """A sine road is the same under every run (its rows made once per group)."""
    from cycle_sim.run.ensemble import run_ensemble

    ens = run_ensemble("sl2001", 13.0, 3, 0.5, road=SINE | {"start": 0.0}, seed=1)
    run = _run(0.5)
    res, _, _ = run.simulate(_schedule(run, SINE | {"start": 0.0}))
    scale = np.maximum(1.0, np.abs(res.x).max(axis=0))
    for r in range(3):
        assert np.max(np.abs(res.x[-1] - ens.final[r]) / scale) < 1e-9
    assert "road_seed" not in ens.draws
