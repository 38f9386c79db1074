"""Sweeps on Dask: a 2-worker local cluster equals the serial run, a rerun
computes only what is missing, a failing point is recorded and the others
complete."""
import json

import pytest

from cycle_analysis.sweep import load_spec, points, run_sweep


@pytest.fixture()
def spec(tmp_path):
    path = tmp_path / "small.yaml"
    path.write_text("name: small\nmachine: sharp1971\ngrid:\n  K: [4.0, 6.78, 9.0]\nspeeds: [6.1538, 12.0]\n"
                    "rolls_deg: [0]\ncompute: [modes, margins]\n")
    return path


def test_cluster_equals_serial_and_resume(spec, tmp_path):
    serial, c1 = run_sweep(spec, tmp_path / "serial", scheduler="serial")
    dask_res, c2 = run_sweep(spec, tmp_path / "dask", scheduler="local", workers=2)
    assert c1["points"] == c2["points"] == 6 and c1["failed"] == c2["failed"] == 0
    assert json.dumps(serial, sort_keys=True) == json.dumps(dask_res, sort_keys=True)
    # more steering damping, more damped wobble at 6.1538 m/s
    wob = {r["params"]["K"]: [m for m in r["modes"] if m["name"] == "wobble"][0]["damping_ratio"]
           for r in serial if r["speed"] == 6.1538}
    assert wob[4.0] < wob[6.78] < wob[9.0]
    # interrupted run: remove two cache entries, the rerun computes exactly those
    cache = sorted((tmp_path / "serial" / "cache").glob("*.json"))
    for p in cache[:2]:
        p.unlink()
    again, c3 = run_sweep(spec, tmp_path / "serial", scheduler="serial")
    assert c3["computed"] == 2 and c3["cached"] == 4
    assert json.dumps(again, sort_keys=True) == json.dumps(serial, sort_keys=True)


def test_failing_point_is_recorded_and_the_rest_complete(tmp_path):
    path = tmp_path / "bad.yaml"
    # speed 0 cannot be linearised with tyre relaxation: that point fails
    path.write_text("machine: sharp1971\ngrid:\n  K: [6.78]\nspeeds: [0, 6.1538]\ncompute: [modes]\n")
    res, counts = run_sweep(path, tmp_path / "out", scheduler="serial")
    assert counts["failed"] == 1 and counts["points"] == 2
    bad = [r for r in res if r["error"]]
    assert "speed > 0" in bad[0]["error"] and bad[0]["speed"] == 0
    assert any(not r["error"] and r["modes"] for r in res)
    assert (tmp_path / "out" / "results.csv").read_text().count("\n") > 3


def test_shipped_specs_are_valid():
    from cycle_sim.files.config import list_names
    names = list_names("sweeps")
    assert {"steering_damper", "fig8_7", "fig8_16"} <= set(names)
    for name in names:
        spec, _ = load_spec(name)
        assert points(spec)


def test_ensemble_points_run_batched_and_agree_with_the_linear_wobble(tmp_path):
    """compute: [modes, ensemble]: at each steering-damper setting the batched
    nonlinear runs' roll-rate envelope grows where the linear wobble is unstable
    (half the damper at 13 m/s, re +1.4) and decays where it is stable, and a
    point equals run_ensemble called directly with the point's machine."""
    import copy

    import numpy as np

    from cycle_analysis.sweep import _apply
    from cycle_sim.run.ensemble import run_ensemble

    path = tmp_path / "runs.yaml"
    path.write_text("name: runs\nmachine: sl2001\ngrid:\n  Cp_str: [3.7, 7.4]\nspeeds: [13]\nrolls_deg: [0]\n"
                    "compute: [modes, ensemble]\n"
                    "ensemble: {count: 16, duration: 3.0, perturb: {roll: 0.01, steer_rate: 0.05}, seed: 3}\n")
    results, counts = run_sweep(path, tmp_path / "out", scheduler="serial")
    assert counts["failed"] == 0
    for r in results:
        wobble = [m for m in r["modes"] if m["name"] == "wobble"][0]
        growth = r["ensemble"]["decay_roll_rate_1_s"]["p50"]
        assert np.sign(growth) == np.sign(wobble["re"]), (r["params"], growth, wobble["re"])
        assert r["ensemble"]["count"] == 16 and r["ensemble"]["steps"] == 16 * 3000
    _, desc = load_spec(path)
    d = _apply(copy.deepcopy(desc), "Cp_str", 3.7)
    direct = run_ensemble(d, 13.0, 16, 3.0, perturb={"roll": 0.01, "steer_rate": 0.05}, seed=3).summary
    assert direct["peak_roll_rad"] == results[0]["ensemble"]["peak_roll_rad"]
    header = (tmp_path / "out" / "results.csv").read_text().splitlines()[0]
    assert header.endswith("ens_peak_roll_p50,ens_peak_roll_p95,ens_decay_roll_rate_p50,ens_failures")
