"""Design studies at scale: parameter sweeps on Dask (issue 11).

A sweep specification (YAML) names a machine, a grid over machine
parameters (any ``parameters`` key, or ``points.NAME[i]`` for a coordinate of
a point), speeds and roll angles, and what to compute at each point:

    machine: sl2001
    grid:
      Cp_str: [5.92, 7.4, 8.88]          # steering damper
    speeds: [13, 40]
    rolls_deg: [0, 30]
    compute: [modes, margins, bode]        # bode: road_both -> steer peaks
    ensemble: {count: 200, duration: 3, perturb: {roll: 0.01}, seed: 1}   # with compute: [ensemble]

``ensemble`` points (straight running only) are nonlinear runs: each point is
one ``cycle_sim.run.ensemble.run_ensemble`` call, its runs stepped together in
the batched C stepper, and records the distributions of peak roll and steer,
the decay rates and the failures.

Every point is a pure function of (machine description, point), so a Dask
worker needs only the package.  Results are cached per point under
``OUT/cache/<sha256>.json`` (hash of the resolved description and the
point), so an interrupted or extended sweep computes only what is missing;
a point that fails (no trim, ...) is recorded with its error and the rest go on.
"""
from __future__ import annotations

import copy
import hashlib
import itertools
import json
import math
import os
from pathlib import Path

import numpy as np

from cycle_sim.files.config import load_yaml, resolve
from cycle_sim.errors import ConfigError, CycleSimError
from cycle_sim.model.machine import load_description

VERSION = 1
COMPUTE = ("modes", "margins", "bode", "ensemble")
# an ensemble point's settings (the ``ensemble`` block), with their defaults
ENSEMBLE_DEFAULTS = {"count": 100, "duration": 3.0, "step": 1e-3, "perturb": {"roll": 0.01}, "seed": 0, "road": None}
OMEGA = np.arange(2.0, 100.0, 0.25)


def load_spec(path):
    spec = load_yaml(resolve(path, "sweeps"))
    where = str(path)
    allowed = {"name", "description", "machine", "grid", "speeds", "rolls_deg", "compute", "ensemble", "notes"}
    unknown = set(spec) - allowed
    if unknown:
        raise ConfigError(f"{where}: unknown key(s) {sorted(unknown)}; allowed: {sorted(allowed)}")
    if "machine" not in spec:
        raise ConfigError(f"{where}: missing required key 'machine'")
    grid = spec.get("grid", {}) or {}
    if not isinstance(grid, dict) or not all(isinstance(v, list) and v for v in grid.values()):
        raise ConfigError(f"{where}: grid: expected a mapping of parameter keys to non-empty lists of values")
    for key in ("speeds", "rolls_deg"):
        vals = spec.get(key, [0.0] if key == "rolls_deg" else None)
        if not isinstance(vals, list) or not vals or not all(isinstance(v, (int, float)) and math.isfinite(v) for v in vals):
            raise ConfigError(f"{where}: {key}: expected a non-empty list of numbers")
    compute = spec.get("compute", ["modes", "margins"])
    bad = [c for c in compute if c not in COMPUTE]
    if bad:
        raise ConfigError(f"{where}: compute: unknown {bad}; expected some of {list(COMPUTE)}")
    ens = spec.get("ensemble")
    if ens is not None:
        if not isinstance(ens, dict) or set(ens) - set(ENSEMBLE_DEFAULTS):
            raise ConfigError(f"{where}: ensemble: expected a mapping with some of {sorted(ENSEMBLE_DEFAULTS)}")
        if "ensemble" not in compute:
            raise ConfigError(f"{where}: ensemble: settings given but 'ensemble' is not under compute")
    desc, _ = load_description(spec["machine"])
    for key in grid:
        _apply(copy.deepcopy(desc), key, grid[key][0], where)       # validate the key path now
    return spec, desc


def _apply(desc, key, value, where="sweep"):
    """Set a grid key in a description: a parameter name or points.NAME[i]."""
    if key.startswith("points."):
        name, _, idx = key[len("points."):].partition("[")
        pts = desc.get("points", {})
        if name not in pts or not idx.endswith("]"):
            raise ConfigError(f"{where}: grid key {key!r}: expected points.NAME[i] with a known point")
        pts[name] = list(pts[name])
        pts[name][int(idx[:-1])] = float(value)
        return desc
    params = desc.get("parameters", {})
    if key not in params:
        raise ConfigError(f"{where}: grid key {key!r} is not a parameter of the machine (nor points.NAME[i])")
    params[key] = float(value)
    return desc


def points(spec):
    grid = spec.get("grid", {}) or {}
    keys = sorted(grid)
    out = []
    for combo in itertools.product(*[grid[k] for k in keys]):
        for v in spec["speeds"]:
            for r in spec.get("rolls_deg", [0.0]):
                out.append({"params": dict(zip(keys, map(float, combo))), "speed": float(v), "roll_deg": float(r)})
    return out


def ensemble_settings(spec):
    """The ``ensemble`` block with its defaults, or None without compute: ensemble."""
    if "ensemble" not in spec.get("compute", []):
        return None
    return {**ENSEMBLE_DEFAULTS, **(spec.get("ensemble") or {})}


def point_key(desc, point, compute, ensemble=None):
    blob = json.dumps({"v": VERSION, "desc": desc, "point": point, "compute": sorted(compute),
                       **({"ensemble": ensemble} if ensemble else {})}, sort_keys=True, default=str)
    return hashlib.sha256(blob.encode()).hexdigest()


def _ensemble_point(d, point, settings):
    """The point's ensemble in one batched call (summary statistics only)."""
    from cycle_sim.run.ensemble import run_ensemble

    if point["roll_deg"] != 0.0:
        raise ConfigError(f"sweep point at roll {point['roll_deg']:g} deg: an ensemble starts from straight running "
                          f"(rolls_deg: [0])")
    res = run_ensemble(d, point["speed"], settings["count"], settings["duration"], step=settings["step"],
                       perturb=settings["perturb"], seed=settings["seed"], road=settings["road"])
    s = res.summary
    keep = ("count", "steps", "steps_per_second", "peak_roll_rad", "peak_steer_rad", "failures")
    return {**{k: s[k] for k in keep}, **{k: v for k, v in s.items() if k.startswith(("decay_", "peak_pitch"))}}


def evaluate_point(desc, point, compute, ensemble=None):
    """One sweep point (pure: description and point in, plain dict out)."""
    from cycle_analysis.bode import bode_at
    from cycle_analysis.rootlocus import straight_running_modes

    d = copy.deepcopy(desc)
    for key, value in point["params"].items():
        _apply(d, key, value)
    result = dict(point)
    try:
        if "ensemble" in compute:
            result["ensemble"] = _ensemble_point(d, point, ensemble or ensemble_settings({"compute": compute}))
        if not set(compute) & {"modes", "margins", "bode"}:
            result["error"] = None
            return result
        model, lin0, ml = straight_running_modes(d, point["speed"], roll=math.radians(point["roll_deg"]))
        if "modes" in compute:
            result["modes"] = [{"name": m.name, "re": m.re, "im": m.im, "damping_ratio": m.damping_ratio}
                               for m in ml if m.im > 0]
        if "margins" in compute:
            osc = [m for m in ml if m.im > 0]
            least = min(osc, key=lambda m: m.damping_ratio) if osc else None
            result["least_damped"] = None if least is None else {"name": least.name, "damping_ratio": least.damping_ratio,
                                                                 "re": least.re, "im": least.im}
            result["max_real_part"] = float(max(m.re for m in ml))
        if "bode" in compute:
            op = lin0.operating_point
            result["peaks"] = bode_at("road_both", "steer", OMEGA, model=model, x=op["x0"], inputs=op["inputs0"],
                                      speed=point["speed"], mode_list=ml).response.peaks
        result["error"] = None
    except CycleSimError as err:
        result["error"] = str(err)
    except (ArithmeticError, np.linalg.LinAlgError, ValueError) as err:
        result["error"] = f"{type(err).__name__}: {err}"
    return result


def _cached_call(desc, point, compute, cache_dir, ensemble=None):
    """Worker-side task: compute one point and write its cache file."""
    key = point_key(desc, point, compute, ensemble)
    path = Path(cache_dir) / f"{key}.json"
    result = evaluate_point(desc, point, compute, ensemble)
    tmp = path.with_suffix(".tmp")
    tmp.write_text(json.dumps(result))
    os.replace(tmp, path)
    return key


def run_sweep(spec_path, out_dir, scheduler="local", workers=None, progress=None):
    """Run (or resume) a sweep; returns (results list, counts dict)."""
    spec, desc = load_spec(spec_path)
    compute = list(spec.get("compute", ["modes", "margins"]))
    out = Path(out_dir)
    cache = out / "cache"
    cache.mkdir(parents=True, exist_ok=True)
    pts = points(spec)
    ens = ensemble_settings(spec)
    keys = [point_key(desc, p, compute, ens) for p in pts]
    missing = [(p, k) for p, k in zip(pts, keys) if not (cache / f"{k}.json").exists()]
    if missing:
        if scheduler == "serial":
            for i, (p, _) in enumerate(missing):
                _cached_call(desc, p, compute, str(cache), ens)
                if progress:
                    progress(i + 1, len(missing))
        else:
            from dask.distributed import Client, LocalCluster, as_completed
            if scheduler == "local":
                n = workers or max(1, os.cpu_count() or 1)
                cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None)
                client = Client(cluster)
            elif scheduler.startswith("tcp://"):
                cluster, client = None, Client(scheduler)
            else:
                raise ConfigError(f"--scheduler {scheduler!r}: expected local, serial or tcp://HOST:PORT")
            try:
                futures = [client.submit(_cached_call, desc, p, compute, str(cache), ens, pure=False)
                           for p, _ in missing]
                for i, fut in enumerate(as_completed(futures)):
                    fut.result()
                    if progress:
                        progress(i + 1, len(futures))
            finally:
                client.close()
                if cluster is not None:
                    cluster.close()
    results = [json.loads((cache / f"{k}.json").read_text()) for k in keys]
    counts = {"points": len(pts), "computed": len(missing), "cached": len(pts) - len(missing),
              "failed": sum(1 for r in results if r.get("error"))}
    write_table(results, out / "results.csv")
    (out / "results.json").write_text(json.dumps({"spec": spec, "counts": counts, "results": results}, indent=1, default=float))
    return results, counts


ENSEMBLE_COLUMNS = (("ens_peak_roll_p50", ("peak_roll_rad", "p50")), ("ens_peak_roll_p95", ("peak_roll_rad", "p95")),
                    ("ens_decay_roll_rate_p50", ("decay_roll_rate_1_s", "p50")), ("ens_failures", ("failures", "count")))


def write_table(results, path):
    """One row per (point, mode); an ensemble sweep adds its statistics as
    columns (one row per point when it computes no modes)."""
    import csv
    keys = sorted({k for r in results for k in r["params"]})
    ens = any(r.get("ensemble") for r in results)
    extra = [c for c, _ in ENSEMBLE_COLUMNS] if ens else []

    def ens_cells(r):
        e = r.get("ensemble") or {}
        return [(e.get(a) or {}).get(b, "") for _, (a, b) in ENSEMBLE_COLUMNS] if ens else []
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(keys + ["speed", "roll_deg", "mode", "re", "im", "damping_ratio", "peak_db", "error"] + extra)
        for r in results:
            base = [r["params"][k] for k in keys] + [r["speed"], r["roll_deg"]]
            if r.get("error") or not r.get("modes"):
                w.writerow(base + ["", "", "", "", "", r.get("error") or ""] + ens_cells(r))
                continue
            peaks = {p["mode"]: p["magnitude_db"] for p in r.get("peaks", [])}
            for m in r.get("modes", []):
                w.writerow(base + [m["name"], m["re"], m["im"], m["damping_ratio"], peaks.get(m["name"], ""), ""]
                           + ens_cells(r))


def plot_heatmap(results, ax=None, mode="wobble", x="speed"):
    """Damping ratio of ``mode`` over the first grid parameter x speed, on
    ``ax`` (None: a new figure); returns the figure."""
    keys = sorted({k for r in results for k in r["params"]})
    if not keys:
        raise ConfigError("a heat map needs a grid parameter")
    k = keys[0]
    ys = sorted({r["params"][k] for r in results})
    xs = sorted({r[x] for r in results})
    Z = np.full((len(ys), len(xs)), np.nan)
    for r in results:
        found = [m for m in r.get("modes", []) if m["name"] == mode]
        if found and not r.get("error"):
            Z[ys.index(r["params"][k]), xs.index(r[x])] = found[0]["damping_ratio"]
    if ax is None:
        import matplotlib.pyplot as plt
        fig, ax = plt.subplots(figsize=(7, 4.5))
    else:
        fig = ax.figure
    im = ax.pcolormesh(xs, ys, Z, shading="nearest", cmap="RdYlGn")
    fig.colorbar(im, ax=ax, label=f"{mode} damping ratio")
    ax.set_xlabel("speed (m/s)" if x == "speed" else x)
    ax.set_ylabel(k)
    ax.set_title(f"{mode} damping ratio")
    fig.tight_layout()
    return fig
