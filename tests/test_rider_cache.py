"""The rider's gain schedule read from the disk cache equals the one designed
afresh (to 1e-10; in practice bit for bit), point by point and over a whole
manoeuvre run: a command that reads its gains from ~/.cache/cycle_sim/riders
rides exactly as one that designs them."""
import numpy as np

from cycle_sim.model.operating import model_at_speed
from cycle_sim.run import manoeuvre as runner
from cycle_sim.world import manoeuvres as mdata
from cycle_sim.world.riders.preview import GainSchedule, cache_key_for


def _redirect(sch, root):
    sch._cache_path = lambda key: root / f"{key[0]}_{key[1]}.npy"


def test_cached_points_equal_designed(tmp_path):
    model = model_at_speed("sl2001", 15.0)
    keys = [(4, 0), (4, 1), (4, -2), (5, 1)]
    fresh = GainSchedule(lambda V: model)
    writer = GainSchedule(lambda V: model, cache_key=cache_key_for(model, fresh))
    _redirect(writer, tmp_path)
    for key in keys:
        writer.point(*key)
    assert len(list(tmp_path.glob("*.npy"))) >= len(keys)
    reader = GainSchedule(lambda V: model, cache_key=writer.cache_key)
    _redirect(reader, tmp_path)
    for key in keys:
        a, b = fresh.point(*key), reader.point(*key)
        assert b.plant is None                       # read from disk, not designed
        assert a.layout == b.layout
        assert np.max(np.abs(a.vec - b.vec) / np.maximum(1.0, np.abs(a.vec))) <= 1e-10


def test_manoeuvre_from_cache_equals_designed(monkeypatch):
    spec = mdata.load("slalom", sets=["duration=3.0"])
    runner._SCHEDULES.clear()
    monkeypatch.setenv("CYCLE_SIM_RIDER_CACHE", "0")
    designed = runner.run(spec, "sl2001")
    runner._SCHEDULES.clear()
    monkeypatch.setenv("CYCLE_SIM_RIDER_CACHE", "1")
    runner.run(spec, "sl2001")                       # writes any point not yet on disk
    runner._SCHEDULES.clear()
    cached = runner.run(spec, "sl2001")              # every point read from disk
    runner._SCHEDULES.clear()
    assert designed.x.shape == cached.x.shape
    # relative to each state's (input's) range over the run: a design repeated in one process
    # is reproducible to ~1e-11 in the gains (the trims' Newton warm starts), not bit for bit
    for a, b in ((designed.x, cached.x), (designed.u, cached.u)):
        scale = np.maximum(1.0, np.max(np.abs(a), axis=0))
        assert np.max(np.abs(b - a) / scale) <= 1e-10
    assert cached.summary["completed"] == designed.summary["completed"]
