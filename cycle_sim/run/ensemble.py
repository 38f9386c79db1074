"""Ensembles: N simulations from straight running in one compiled call.

Each run starts from the machine's straight-running state at the speed
(``equilibrium.operating_state``: the Newton trim of free machines, its drive
torque held through the run), with

- initial-condition perturbations: ``perturb = {state: sd}``, normal draws
  (mean 0, standard deviation ``sd``) added to that state;
- parameter draws: ``vary = {parameter: (lo, hi)}``, each run's value drawn
  uniformly from ``levels`` equally spaced values in [lo, hi].  Machine
  parameters are compiled into the kernel as constants (the tracer folds
  them through the model build), so the runs are grouped by their values:
  one kernel, one trim and one batched C call per group actually drawn.
  The cost is a compile per new value (seconds, cached afterwards), hence
  the discrete levels rather than continuous draws.

Draws come from ``numpy.random.default_rng(seed)`` (parameter levels first,
then the perturbations, in the order given), so a seed fixes the ensemble.

The runs are fixed-step RK4 with held inputs (``integrate.simulate``'s
integrator); on the compiled path every group is one ``rk4_batch`` call
(``codegen/emit_c.BATCH``: a C loop over the runs), otherwise (no compiler,
``fast=False``) the numpy path steps each run with ``integrate.rk4_step``;
both give the same values to rounding (tests: 1e-10).  A run fails when it
meets a singular solve, a non-finite state (it blew up) or passes a limit
(|roll| or |steer| above ``limits``): it stops there and is counted, its
statistics left out of the distributions.

Decay rate of a signal (roll rate, steer rate): the slope of a least-squares
line through log(envelope), the envelope being the largest |value| in each
``ENVELOPE_WINDOW_S`` window, placed at its time (1/s; negative = decaying,
NaN with fewer than two windows above the noise floor).
"""
from __future__ import annotations

import math
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field

import numpy as np

from cycle_sim.errors import ConfigError, NumericalError

ENVELOPE_WINDOW_S = 0.5
STATUS = {0: "ok", 1: "singular", 2: "non_finite", 3: "limit"}


def parse_perturb(text):
    """'STATE=SD' -> (state, sd)."""
    name, sep, val = text.partition("=")
    try:
        sd = float(val)
    except ValueError:
        sd = float("nan")
    if not sep or not name.strip() or not (math.isfinite(sd) and sd >= 0):
        raise ConfigError(f"--perturb {text!r}: expected STATE=SD with SD >= 0, e.g. roll=0.01")
    return name.strip(), sd


def parse_vary(text):
    """'PARAM=LO:HI' -> (param, lo, hi)."""
    name, sep, rng = text.partition("=")
    lo_s, sep2, hi_s = rng.partition(":")
    try:
        lo, hi = float(lo_s), float(hi_s)
    except ValueError:
        lo = hi = float("nan")
    if not (sep and sep2 and name.strip() and math.isfinite(lo) and math.isfinite(hi)):
        raise ConfigError(f"--vary {text!r}: expected PARAM=LO:HI with finite numbers, e.g. Cp_str=5:9")
    if lo > hi:
        raise ConfigError(f"--vary {text!r}: LO {lo:g} > HI {hi:g}")
    return name.strip(), lo, hi


@dataclass
class EnsembleResult:
    machine: str
    t: np.ndarray                  # sample times (s)
    signals: list                  # recorded state names (columns of rec)
    rec: np.ndarray                # (runs, samples, signals), NaN after a failure
    peak: np.ndarray               # (runs, signals): max |x| over every step
    final: np.ndarray              # (runs, n_states): last state (before the failing step)
    status: np.ndarray             # (runs,) 0 ok, 1 singular, 2 non-finite, 3 limit
    done: np.ndarray               # (runs,) steps completed
    draws: dict                    # column name -> (runs,) values (parameters, d_<state>, road_seed)
    group: np.ndarray              # (runs,) group index
    state_names: list
    summary: dict = field(default_factory=dict)

    def series(self, name):
        return self.rec[:, :, self.signals.index(name)]


def decay_rates(t, y, window=ENVELOPE_WINDOW_S):
    """Fitted log-envelope slope (1/s) of each row of ``y`` (runs x samples)."""
    y = np.abs(np.asarray(y, dtype=float))
    runs, ns = y.shape
    dt = t[1] - t[0] if len(t) > 1 else 1.0
    spw = max(1, int(round(window / dt)))
    nw = ns // spw
    out = np.full(runs, np.nan)
    if nw < 2:
        return out
    blocks = y[:, :nw * spw].reshape(runs, nw, spw)
    with np.errstate(invalid="ignore"):
        env = np.max(blocks, axis=2)
    arg = np.argmax(np.nan_to_num(blocks, nan=-1.0), axis=2)
    te = t[:nw * spw].reshape(nw, spw)[np.arange(nw)[None, :], arg]
    floor = 1e-13 * np.nanmax(np.where(np.isfinite(env), env, 0.0), axis=1, initial=0.0)[:, None]
    ok = np.isfinite(env) & (env > floor) & (env > 0)
    le = np.log(np.where(ok, env, 1.0))
    w = ok.astype(float)
    n = w.sum(axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        tm = (w * te).sum(axis=1) / n
        lm = (w * le).sum(axis=1) / n
        sxy = (w * (te - tm[:, None]) * (le - lm[:, None])).sum(axis=1)
        sxx = (w * (te - tm[:, None]) ** 2).sum(axis=1)
        slope = sxy / sxx
    good = (n >= 2) & (sxx > 0)
    out[good] = slope[good]
    return out


def _stats(v):
    v = np.asarray(v, dtype=float)
    v = v[np.isfinite(v)]
    if not v.size:
        return {"n": 0}
    p = np.percentile(v, [5, 50, 95])
    return {"n": int(v.size), "mean": float(v.mean()), "std": float(v.std()), "min": float(v.min()),
            "p05": float(p[0]), "p50": float(p[1]), "p95": float(p[2]), "max": float(v.max())}


def _numpy_batch(model, X, U, dt, nsteps, every, sel, limits, row_inputs=(), R=None):
    """The reference path: each run stepped by ``integrate.rk4_step`` on numpy,
    with the bookkeeping of ``rk4_batch`` (same recording, peaks, limits, and
    the inputs ``row_inputs`` of step s of run r from ``R[r, s]``)."""
    from cycle_sim.model.integrate import rk4_step

    runs, k = len(X), len(sel)
    rows = nsteps // every + 1
    rec = np.full((runs, rows, k), np.nan)
    peak = np.zeros((runs, k))
    status = np.zeros(runs, dtype=np.intc)
    done = np.zeros(runs, dtype=np.intc)
    for r in range(runs):
        x = X[r].copy()
        u = np.array(U[r], dtype=float)
        rec[r, 0] = x[sel]
        peak[r] = np.abs(x[sel])
        row, st, s = 1, 0, 0
        while s < nsteps:
            if len(row_inputs):
                u[list(row_inputs)] = R[r, s]
            try:
                x_new = rk4_step(model, s * dt, x, dt, u, fast=False)
            except NumericalError:
                st = 2
            except np.linalg.LinAlgError:
                st = 1
            if st:
                break
            x = x_new
            a = np.abs(x[sel])
            peak[r] = np.maximum(peak[r], a)
            s += 1
            if s % every == 0:
                rec[r, row] = x[sel]
                row += 1
            if limits is not None and np.any(a > limits):
                st = 3
                break
        X[r] = x
        status[r], done[r] = st, s
    return rec, peak, status, done


ROAD_CHUNK = 64      # runs per C call when each run has a road of its own (bounds the input rows' memory)


def _road_rows(model, x0, u0, road, seeds, speed, step, nsteps):
    """(input indices, rows (runs x nsteps x inputs)): each run's road heights
    along the straight path (``inputs.road_parts`` from the group's start),
    an ISO 8608 road with the run's own seed."""
    from cycle_sim.run.inputs import road_parts
    from cycle_sim.world.road import make_profile

    parts = road_parts(model, x0, u0, make_profile(road, "--road"), speed)
    if not parts:
        raise ConfigError(f"{model.name}: --road needs wheels with a road input (the machine's wheels.road_input)")
    cols = [model.inputs.index(p.input) for p in parts]
    R = np.empty((len(seeds), nsteps, len(parts)))
    k = np.arange(nsteps)
    t = k * step
    for i, sd in enumerate(seeds):
        profile = make_profile({**road, "seed": int(sd)}, "--road") if sd is not None else parts[0].profile
        for j, part in enumerate(parts):
            part.profile = profile
            R[i, :, j] = part.add(k, t, step)
    return cols, R


def run_ensemble(machine, speed, count, duration, step=1e-3, perturb=None, vary=None, levels=5, seed=None,
                 sample=0.005, limits=None, fast=None, threads=1, road=None):
    """``count`` runs of ``duration`` s from straight running at ``speed``
    (see the module docstring); returns an :class:`EnsembleResult` with its
    ``summary`` filled (statistics, failures, throughput).

    ``fast``: True (compiled, a compile if needed), False (numpy), None (the
    compiled path when a kernel can be had, else numpy after a warning).
    ``limits``: {state: |value| that stops a run}; default roll and steer 1 rad.
    ``threads``: chunks of runs stepped in parallel (the C loop releases the GIL).
    ``road``: a road description (``world.road.road_spec``) under the wheels,
    sampled along the straight path at the speed; an ISO 8608 road gets a
    seed per run (drawn after the perturbations; ``draws['road_seed']``), so
    every run rides a road of its own.
    """
    from cycle_sim.model.compiled import batch_kernel
    from cycle_sim.model.equilibrium import operating_state
    from cycle_sim.model.machine import load_description
    from cycle_sim.model.operating import model_at_speed

    count = int(count)
    if count <= 0:
        raise ConfigError(f"--count {count}: expected a positive number of runs")
    for opt, val in (("--speed", speed), ("--duration", duration), ("--step", step), ("--sample", sample)):
        if not np.isfinite(val):
            raise ConfigError(f"{opt} {val}: expected a finite number")
    if not (duration > 0 and step > 0 and sample > 0):
        raise ConfigError(f"--duration {duration:g}, --step {step:g} and --sample {sample:g}: expected positive seconds")
    if step > duration:
        raise ConfigError(f"--step {step:g} s is longer than --duration {duration:g} s")
    levels = int(levels)
    if levels < 1:
        raise ConfigError(f"--levels {levels}: expected at least 1")
    threads = max(1, int(threads))
    perturb = dict(perturb or {})
    vary = dict(vary or {})
    for p, (lo, hi) in vary.items():
        if lo > hi:
            raise ConfigError(f"--vary {p}={lo:g}:{hi:g}: LO > HI")
    desc = machine if isinstance(machine, dict) else load_description(machine)[0]    # a name, a path or a description
    known = sorted((desc.get("parameters") or {}).keys())
    for p in vary:
        if p not in known:
            raise ConfigError(f"--vary {p}: not a parameter of machine {machine!r} (parameters: {', '.join(known)})")

    rng = np.random.default_rng(seed)
    grid = {p: (np.linspace(lo, hi, levels) if hi > lo else np.array([lo])) for p, (lo, hi) in vary.items()}
    idx = np.column_stack([rng.integers(len(grid[p]), size=count) for p in vary]) if vary else np.zeros((count, 0), int)
    combos, group = np.unique(idx, axis=0, return_inverse=True)
    group = np.asarray(group).reshape(-1)

    t_setup = time.perf_counter()
    models, starts = [], []
    for combo in combos:
        over = {p: float(grid[p][i]) for p, i in zip(vary, combo)}
        model = model_at_speed(machine, speed, overrides=over)
        x0, u0 = operating_state(model, speed)
        models.append(model)
        starts.append((np.asarray(x0, float), np.asarray(u0, float)))
    names = models[0].state_names
    for s in perturb:
        if s not in names:
            raise ConfigError(f"--perturb {s}: not a state of {models[0].name} (states: {', '.join(names)})")
    for s in ("roll", "steer"):
        if s not in names:
            raise ConfigError(f"{models[0].name}: an ensemble needs a state named {s!r} (states: {', '.join(names)})")
    limits = {"roll": 1.0, "steer": 1.0} if limits is None else dict(limits)
    for s, v in limits.items():
        if s not in names or not v > 0:
            raise ConfigError(f"limit {s}={v}: expected a state of {models[0].name} and a positive value")
    signals = ["roll", "steer"] + [s for s in ("roll_rate", "steer_rate") if s in names]
    if road is not None:        # a straight road moves the machine in its plane: pitch rate is the response
        signals += [s for s in ("pitch_rate",) if s in names]
    signals += [s for s in limits if s not in signals]
    sel = [names.index(s) for s in signals]
    lim = np.array([limits.get(s, np.inf) for s in signals])

    n = len(names)
    X = np.empty((count, n))
    U = np.empty((count, len(models[0].inputs)))
    for g, (x0, u0) in enumerate(starts):
        X[group == g] = x0
        U[group == g] = u0
    draws = {p: grid[p][idx[:, j]] for j, p in enumerate(vary)}
    for s, sd in perturb.items():
        d = rng.normal(0.0, sd, size=count) if sd > 0 else np.zeros(count)
        X[:, names.index(s)] += d
        draws[f"d_{s}"] = d
    X0 = X.copy()
    road_seeds = None
    if road is not None:
        from cycle_sim.world.road import road_spec
        road = road_spec(road, "--road")
        if road["type"] == "iso8608":
            road_seeds = rng.integers(0, 2 ** 31 - 1, size=count)
            draws["road_seed"] = road_seeds

    nsteps = int(round(duration / step))
    every = max(1, int(round(sample / step)))
    rows = nsteps // every + 1
    rec = np.empty((count, rows, len(sel)))
    peak = np.empty((count, len(sel)))
    status = np.zeros(count, dtype=np.intc)
    done = np.zeros(count, dtype=np.intc)

    kernels = [None if fast is False else batch_kernel(model, required=bool(fast)) for model in models]
    setup_s = time.perf_counter() - t_setup

    wall, cpu = time.perf_counter(), time.process_time()
    for g, (model, kern) in enumerate(zip(models, kernels)):
        rows_g = np.flatnonzero(group == g)
        Xg = np.ascontiguousarray(X[rows_g])
        Ug = np.ascontiguousarray(U[rows_g])
        if road is not None:
            # a road per run: its input rows in chunks of runs, one C call each
            x0g, u0g = starts[g]
            chunks = [rows_g[i:i + ROAD_CHUNK] for i in range(0, len(rows_g), ROAD_CHUNK)]

            # a road without seeds is the same under every run: its rows once per group
            shared = None if road_seeds is not None else _road_rows(model, x0g, u0g, road, [None], speed, step, nsteps)

            def one_road(ix, model=model, kern=kern, x0g=x0g, u0g=u0g, shared=shared):
                if shared is None:
                    cols, R = _road_rows(model, x0g, u0g, road, road_seeds[ix], speed, step, nsteps)
                else:
                    cols, R = shared[0], np.broadcast_to(shared[1], (len(ix),) + shared[1].shape[1:])
                Xc = np.ascontiguousarray(X[ix])
                if kern is None:
                    res = _numpy_batch(model, Xc, U[ix], step, nsteps, every, sel, lim, cols, R)
                else:
                    res = kern.rk4_batch(0.0, Xc, np.ascontiguousarray(U[ix]), step, nsteps, every, sel, lim,
                                         row_inputs=cols, R=R)
                X[ix] = Xc
                return res
            if threads == 1 or len(chunks) == 1:
                parts = [one_road(ix) for ix in chunks]
            else:
                with ThreadPoolExecutor(threads) as ex:
                    parts = list(ex.map(one_road, chunks))
            out = tuple(np.concatenate([p[i] for p in parts]) for i in range(4))
            rec[rows_g], peak[rows_g], status[rows_g], done[rows_g] = out
            continue
        if kern is None:
            out = _numpy_batch(model, Xg, Ug, step, nsteps, every, sel, lim)
        else:
            chunks = np.array_split(np.arange(len(rows_g)), min(threads, len(rows_g)))

            def one(ix, kern=kern, Xg=Xg, Ug=Ug):
                Xc = np.ascontiguousarray(Xg[ix])
                res = kern.rk4_batch(0.0, Xc, Ug[ix], step, nsteps, every, sel, lim)
                Xg[ix] = Xc
                return res
            if len(chunks) == 1:
                parts = [one(chunks[0])]
            else:
                with ThreadPoolExecutor(len(chunks)) as ex:
                    parts = list(ex.map(one, chunks))
            out = tuple(np.concatenate([p[i] for p in parts]) for i in range(4))
        rec[rows_g], peak[rows_g], status[rows_g], done[rows_g] = out
        X[rows_g] = Xg
    wall, cpu = time.perf_counter() - wall, time.process_time() - cpu

    t = np.arange(rows) * every * step
    res = EnsembleResult(models[0].name, t, signals, rec, peak, X, status, done, draws, group, list(names))
    res.x0 = X0
    steps = int(done.sum())
    ok = status == 0
    path = "c" if all(k is not None for k in kernels) else ("numpy" if all(k is None for k in kernels) else "mixed")
    # free decay of the lateral motions (a road's pitch rate is forced: no decay rate)
    decay = {s: decay_rates(t, res.series(s)) for s in signals if s in ("roll_rate", "steer_rate")}
    for s in decay:
        decay[s][~ok] = np.nan
    res.decay = decay
    res.summary = {
        "machine": models[0].name, "speed_m_s": float(speed), "count": count, "duration_s": float(duration),
        "step_s": float(step), "sample_s": float(every * step), "seed": seed, "path": path, "threads": threads,
        "perturb": perturb, "road": road, "vary": {p: {"lo": lo, "hi": hi, "levels": grid[p].tolist()} for p, (lo, hi) in vary.items()},
        "groups": len(models), "setup_seconds": setup_s,
        "limits": {s: float(v) for s, v in limits.items()},
        "steps": steps, "wall_seconds": wall, "cpu_seconds": cpu,
        "steps_per_second": steps / wall if wall > 0 else None,
        "steps_per_cpu_second": steps / cpu if cpu > 0 else None,
        "peak_roll_rad": _stats(peak[ok, 0]), "peak_steer_rad": _stats(peak[ok, 1]),
        **({"peak_pitch_rate_rad_s": _stats(peak[ok, signals.index("pitch_rate")])}
           if road is not None and "pitch_rate" in signals else {}),
        **{f"decay_{s}_1_s": _stats(v) for s, v in decay.items()},
        "failures": {"count": int((~ok).sum()), **{STATUS[c]: int((status == c).sum()) for c in (1, 2, 3)},
                     "runs": np.flatnonzero(~ok)[:20].tolist()},
    }
    return res


def write_outputs(res, out):
    """OUT/summary.json, OUT/runs.csv (one row per run), OUT/ensemble.png."""
    import json
    from pathlib import Path

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "summary.json").write_text(json.dumps(res.summary, indent=1) + "\n")
    cols = {"run": np.arange(len(res.status)), "group": res.group}
    cols.update(res.draws)
    cols["status"] = res.status
    cols["steps"] = res.done
    cols["peak_roll_rad"], cols["peak_steer_rad"] = res.peak[:, 0], res.peak[:, 1]
    for s, v in res.decay.items():
        cols[f"decay_{s}_1_s"] = v
    cols["final_roll_rad"] = res.final[:, res.state_names.index("roll")]
    cols["final_steer_rad"] = res.final[:, res.state_names.index("steer")]
    with open(out / "runs.csv", "w") as f:
        f.write(",".join(list(cols) + ["failure"]) + "\n")
        data = [np.asarray(v) for v in cols.values()]
        for r in range(len(res.status)):
            f.write(",".join(f"{d[r]:.10g}" if d.dtype.kind == "f" else str(d[r]) for d in data)
                    + f",{STATUS[int(res.status[r])] if res.status[r] else ''}\n")
    plot(res, out / "ensemble.png")
    return out


def plot(res, path, sample_runs=20):
    """Roll and steer envelopes (5-95 % band, median, a few runs), the peak
    roll distribution and the decay rates."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ok = res.status == 0
    fig, ax = plt.subplots(2, 2, figsize=(11, 7))
    road = res.summary.get("road") is not None and "pitch_rate" in res.signals
    # a straight road moves the machine in its plane: pitch rate instead of the (zero) roll
    for a, s in zip(ax[0], ("pitch_rate", "steer") if road else ("roll", "steer")):
        y = res.series(s)
        if ok.any():
            lo, med, hi = np.nanpercentile(y[ok], [5, 50, 95], axis=0)
            a.fill_between(res.t, lo, hi, color="C0", alpha=0.3, label="5-95 %")
            a.plot(res.t, med, "C0", label="median")
        for r in np.flatnonzero(ok)[:sample_runs]:
            a.plot(res.t, y[r], color="0.5", lw=0.5, alpha=0.6)
        for r in np.flatnonzero(~ok)[:5]:
            a.plot(res.t, y[r], color="C3", lw=0.8)
        a.set_xlabel("t (s)")
        a.set_ylabel(f"{s} ({'rad/s' if s.endswith('_rate') else 'rad'})")
        a.legend(loc="upper right", fontsize=8)
    j, what = (res.signals.index("pitch_rate"), "pitch rate") if road else (0, "roll")
    ax[1, 0].hist(np.degrees(res.peak[ok, j]), bins=40, color="C0")
    ax[1, 0].set_xlabel(f"peak |{what}| (deg{'/s' if road else ''})")
    ax[1, 0].set_ylabel("runs")
    for i, (s, v) in enumerate(res.decay.items()):
        v = v[np.isfinite(v)]
        if v.size:
            ax[1, 1].hist(v, bins=40, alpha=0.6, color=f"C{i + 1}", label=s)
    ax[1, 1].set_xlabel("log-envelope slope (1/s)")
    if ax[1, 1].patches:
        ax[1, 1].legend(fontsize=8)
    s = res.summary
    fig.suptitle(f"{s['machine']} at {s['speed_m_s']:g} m/s: {s['count']} runs of {s['duration_s']:g} s "
                 f"({s['failures']['count']} failed)")
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
