"""The whole run in one compiled loop (part "loop": the thesis controllers, the
closed-form roads at the traced contact points, RK4, all in C) gives the
arrays of the exchange-by-exchange Python reference loop (run_offline(sc),
the one the ROS graph is checked against) to 1e-10: states, commands, road
heights, outputs, the suspension stop at the same exchange."""
import copy

import numpy as np
import pytest

from cycle_sim.run.offline import run_offline
from cycle_sim.run.scenario import load_scenario, scenario_from_dict
from cycle_sim.world.road import road_spec

SINE_1KHZ = {"type": "sine", "amplitude": 0.002, "wavelength": 2.6}
BUMP_STOP = {"name": "bump", "machine": "sl2001", "initial": {"speed": 13.0, "kind": "straight"}, "duration": 1.5,
             "dt": 0.002, "exchange_period": 0.01, "controller": {"speed": {}, "lean": {"roll_ref": 0.0}},
             "road": {"type": "bump", "height": 0.15, "length": 0.5, "start": 5.0}}   # tests/test_suspension_limits


def _pair(sc, duration=None):
    ref = run_offline(sc, duration)
    fast = run_offline(sc, duration, stretches=True, compiled=True)
    assert ref["loop"] == "python" and fast["loop"] == "compiled"
    return ref, fast


def _close(a, b, what):
    a, b = np.asarray(a, float), np.asarray(b, float)
    assert a.shape == b.shape, what
    scale = np.maximum(1.0, np.abs(a))
    assert np.all((np.abs(b - a) <= 1e-10 * scale) | (np.isnan(a) & np.isnan(b))), \
        (what, float(np.nanmax(np.abs(b - a) / scale)))


def _same(ref, fast):
    assert fast["state_names"] == ref["state_names"] and fast["output_names"] == ref["output_names"]
    np.testing.assert_allclose(fast["time"], ref["time"], rtol=0, atol=1e-12)
    for key in ("state", "outputs", "road"):
        _close(ref[key], fast[key], key)
    assert len(fast["cmd"]) == len(ref["cmd"])
    assert all(c.keys() == r.keys() for c, r in zip(fast["cmd"], ref["cmd"]))
    if ref["cmd"] and ref["cmd"][0]:
        keys = list(ref["cmd"][0])
        _close([[r[k] for k in keys] for r in ref["cmd"]], [[c[k] for k in keys] for c in fast["cmd"]], "cmd")
    assert fast["stopped"] == ref["stopped"]
    assert fast["suspension_events"] == ref["suspension_events"]


def test_straight_13_over_a_sine_road_at_a_1khz_exchange():
    # the bench's case: one RK4 step of 1 ms per exchange, the road under both wheels every exchange
    sc = load_scenario("straight_13")
    sc.dt = sc.exchange_period = 0.001
    sc.road = road_spec(SINE_1KHZ)
    ref, fast = _pair(sc, 2.0)
    _same(ref, fast)
    assert np.ptp(fast["road"][:, 0]) > 0.003              # the 2 mm road did reach the tyres
    # the rear wheel meets the front's profile a wheelbase later (path coordinate per contact)
    assert np.corrcoef(fast["road"][:, 0], fast["road"][:, 1])[0, 1] < 0.99


def test_cornering_13_pitch():
    # 30 deg of roll held by the lean PID over the thesis's 5 mm road (fig. 8.17), 10 RK4 steps per exchange
    sc = load_scenario("cornering_13_pitch")
    sc.dt = 0.001
    ref, fast = _pair(sc, 3.0)
    _same(ref, fast)
    assert np.ptp(fast["road"]) > 0.005


def test_braking_front_90_through_the_brake_split():
    ref, fast = _pair(load_scenario("braking_front_90"), 2.0)
    _same(ref, fast)
    rear = np.array([c["rear_wheel_torque"] for c in fast["cmd"]])
    front = np.array([c["front_wheel_torque"] for c in fast["cmd"]])
    braking = rear + front < 0
    assert 0.2 < braking.mean() < 0.8                        # drive at 70 m/s (drag), then the ramp down brakes
    np.testing.assert_allclose(front[braking], 9 * rear[braking], rtol=1e-9)   # lambda = 0.9
    assert np.all(front[~braking] == 0.0)                    # a drive moment goes to the rear alone


@pytest.mark.parametrize("excitation, lean", [
    ({"type": "pulse", "amplitude": 5.0, "start": 0.2, "duration": 0.1}, {"roll_ref": 0.0}),
    ({"type": "step", "amplitude": 2.0, "start": 0.3}, {"roll_ref": 0.0, "max_torque": 0.3}),
    ({"type": "sine", "amplitude": 3.0, "start": 0.1, "frequency": 2.5, "duration": 0.8}, False),
    ({"type": "chirp", "amplitude": 2.0, "start": 0.0, "frequency": 0.5, "frequency_end": 4.0, "duration": 1.0},
     False),
    ({"type": "sine", "input": "rear_wheel_torque", "amplitude": 40.0, "frequency": 1.0}, {"roll_ref": 0.0}),
])
def test_excitations(excitation, lean):
    # open-loop inputs on the steer torque (added to the lean PID's command, or to the initial input when
    # the lean loop is off) and on a wheel torque the speed PI also commands; the speed PI saturates
    # (its anti-windup acts) once the ramp starts, the lean PID in the step case
    data = {"name": "excite", "machine": "sl2001", "initial": {"speed": 13.0, "kind": "straight"}, "duration": 1.2,
            "dt": 0.002, "exchange_period": 0.01,
            "controller": {"speed": {"acceleration": 0.5, "ramp_start": 0.4, "max_torque": 60.0},
                           "lean": lean if lean else {"enabled": False}, "excitation": excitation},
            "road": {"type": "flat"}}
    ref, fast = _pair(scenario_from_dict(data))
    _same(ref, fast)
    inp = excitation.get("input", "steer_torque")
    assert np.ptp([c[inp] for c in fast["cmd"]]) > 0.5       # the excitation did act
    drive = np.array([c["rear_wheel_torque"] + c["front_wheel_torque"] for c in fast["cmd"]])
    if inp == "steer_torque":
        assert np.isclose(drive.max(), 60.0)
    if lean and "max_torque" in lean:
        steer = np.array([c["steer_torque"] for c in fast["cmd"]]) - 2.0 * (fast["time"] >= 0.3)
        assert np.isclose(np.abs(steer).max(), 0.3)


@pytest.mark.parametrize("road", [
    {"type": "incline", "angle": 0.03, "start": 2.0},
    {"type": "step", "height": 0.01, "start": 3.0, "length": 0.4},
    {"type": "step", "height": 0.005, "start": 3.0},
    {"type": "bump", "height": 0.02, "length": 1.0, "start": 4.0, "coordinate": "x"},
])
def test_closed_form_roads(road):
    data = copy.deepcopy(BUMP_STOP)
    data.update(road=road, duration=1.0)
    ref, fast = _pair(scenario_from_dict(data))
    _same(ref, fast)
    assert np.ptp(fast["road"]) > 0.004


def test_suspension_stop_at_the_same_exchange():
    # the 15 cm bump bottoms SL2001's fork (no stop force): the run ends at that exchange, named
    ref, fast = _pair(scenario_from_dict(copy.deepcopy(BUMP_STOP)))
    assert ref["stopped"].startswith("suspension front_travel bottomed at t = ")
    assert len(fast["time"]) == len(ref["time"]) < 151
    _same(ref, fast)


def test_an_iso8608_road_stays_on_the_python_stretches():
    data = copy.deepcopy(BUMP_STOP)
    data.update(road={"type": "iso8608", "iso_class": "B", "seed": 3}, duration=0.2)
    fast = run_offline(scenario_from_dict(data), stretches=True, compiled=True)
    assert fast["loop"] == "stretches"
