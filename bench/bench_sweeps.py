"""Speed sweeps against the fastest peer (issue 19, item 7; prints, asserts nothing).

    python bench/bench_sweeps.py [--repeat N]   (N interleaved rounds, default 30)

Side by side in one run:
- BicycleParameters (closed-form linear Whipple model, ``Meijaard2007Model.calc_eigen``)
  for the benchmark bicycle at 101 speeds, 0-10 m/s;
- ``cycle_analysis.rootlocus.root_locus('whipple_benchmark', ...)`` at the same
  speeds from the multibody model (target: within 3x of the peer, 35 ms), with
  the largest eigenvalue difference between the two;
- the 60-point SL2001 root locus, 5-60 m/s (target < 0.1 s).
The three are interleaved (one call of each per round, N rounds, after one
warm-up round, compiled kernels cached) so the machine's noise falls on all
alike; best and median of each, and ours over the peer per round (best and
median of the ratio).  BicycleParameters is a benchmark-only dependency
(``pip install bicycleparameters``).
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from cycle_analysis.rootlocus import root_locus  # noqa: E402


def interleaved(fns, repeat):
    """Times (s) of each of ``fns``, one call of each per round, ``repeat``
    rounds after a warm-up round; and the last results."""
    outs = [fn() for fn in fns]
    times = [[] for _ in fns]
    for _ in range(repeat):
        for k, fn in enumerate(fns):
            t = time.perf_counter()
            outs[k] = fn()
            times[k].append(time.perf_counter() - t)
    return [np.array(t) for t in times], outs


def measure(repeat=30):
    """Rows for bench/run.py: the two loci (median ms) with their targets, the
    peer (BicycleParameters, median of the same rounds) as the baseline."""
    speeds = np.linspace(0.0, 10.0, 101)
    fns = [lambda: root_locus("whipple_benchmark", speeds), lambda: root_locus("sl2001", np.linspace(5.0, 60.0, 60))]
    try:
        from bicycleparameters.models import Meijaard2007Model
        from bicycleparameters.parameter_sets import Meijaard2007ParameterSet
        par = json.loads((ROOT / "tests" / "data" / "meijaard2007_benchmark.json").read_text())["parameters"]
        peer = Meijaard2007Model(Meijaard2007ParameterSet({**par, "v": 0.0}, True))
        fns.append(lambda: peer.calc_eigen(v=speeds)[0])
    except ImportError:
        peer = None
    times, _ = interleaved(fns, repeat)
    rows = []
    if peer is not None:
        ratio = np.median(times[0] / times[2])
        rows.append({"name": "root locus whipple 101 speeds / BicycleParameters (per-round median)", "value": ratio,
                     "unit": "x peer", "target": 3.0,
                     "note": f"(ours {np.median(times[0]) * 1e3:.1f} ms, peer {np.median(times[2]) * 1e3:.1f} ms)"})
    rows.append({"name": "root locus whipple 101 speeds", "value": float(np.median(times[0])), "unit": "s",
                 "target": 0.035, "baseline": float(np.median(times[2])) if peer is not None else None})
    rows.append({"name": "root locus sl2001 60 speeds", "value": float(np.median(times[1])), "unit": "s",
                 "target": 0.1})
    return rows


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=30)
    args = ap.parse_args(argv)
    speeds = np.linspace(0.0, 10.0, 101)
    names, fns = [], []
    try:
        from bicycleparameters.models import Meijaard2007Model
        from bicycleparameters.parameter_sets import Meijaard2007ParameterSet
        par = json.loads((ROOT / "tests" / "data" / "meijaard2007_benchmark.json").read_text())["parameters"]
        model = Meijaard2007Model(Meijaard2007ParameterSet({**par, "v": 0.0}, True))
        names.append("BicycleParameters, benchmark bicycle, 101 speeds")
        fns.append(lambda: model.calc_eigen(v=speeds)[0])
        have_peer = True
    except ImportError:
        have_peer = False
        print("BicycleParameters not installed (pip install bicycleparameters): peer column skipped")
    names += ["cycle_sim root_locus, whipple_benchmark, 101 speeds", "cycle_sim root_locus, sl2001, 60 speeds"]
    fns += [lambda: root_locus("whipple_benchmark", speeds), lambda: root_locus("sl2001", np.linspace(5.0, 60.0, 60))]
    times, outs = interleaved(fns, args.repeat)
    print(f"{args.repeat} interleaved rounds")
    print(f"{'figure':58s} {'best ms':>8s} {'median':>8s} {'target':>8s}")
    t_peer = times[0] if have_peer else None
    targets = ([None] if have_peer else []) + [35.0, 100.0]
    for name, t, tgt in zip(names, times, targets):
        print(f"{name:58s} {t.min() * 1e3:8.2f} {np.median(t) * 1e3:8.2f} " + (f"{tgt:8.1f}" if tgt else ""))
    if have_peer:
        ratio = times[1] / t_peer
        print(f"whipple root locus / BicycleParameters: best/best {times[1].min() / t_peer.min():.2f}, "
              f"median/median {np.median(times[1]) / np.median(t_peer):.2f}, "
              f"per round best {ratio.min():.2f} median {np.median(ratio):.2f} (target <= 3)")
        # each of the peer's four eigenvalues against the nearest of ours (ours
        # has one more state: the multibody model keeps a zero root)
        peer_eigs, locus = outs[0], outs[1]
        diff = max(np.min(np.abs(locus.tracks[i][None, :] - np.asarray(e, complex)[:, None]), axis=1).max()
                   for i, e in enumerate(peer_eigs))
        print(f"largest eigenvalue difference to BicycleParameters: {diff:.2e}")


if __name__ == "__main__":
    main()
