"""The compiled right-hand side: generated C for ``dynamics.evaluate``.

``compile_rhs(model)`` traces the numpy right-hand side once on symbols
(``codegen.tracer``) and emits C (``codegen.emit_c``) in three separately
built parts: ``rhs`` (dx/dt, an RK4 stepper and a whole-run RK4 with held
inputs), ``outs`` (the output vector of ``evaluate(..., want_outputs=True)``)
and ``cs`` (a complex-step twin of dx/dt and the batched Jacobian: every
column in one call, exact as the numpy complex step).  They are compiled with
the system C compiler (``$CC``, default ``gcc``; ``-O2``/``-O1`` with
``-fno-math-errno``, which changes no value; ``-mavx2 -mfma`` where the CPU
has them, see ``host_cflags``; ``$CYCLE_SIM_CFLAGS`` appended)
into a cache and loaded with ctypes.  The numpy code stays the single source
of truth: the cache key covers the model's whole content, every source file
of ``cycle_sim/model``, the generator version and the flags, so any edit
regenerates the kernels.

Switch ``CYCLE_SIM_FAST`` (or the ``fast=`` argument of ``simulate``,
``rk4_step``, ``xdot``):

- ``0``: numpy everywhere, bit for bit as before;
- ``1``: the kernel everywhere it is wired in (compiled on first use);
- unset (``auto``): ``simulate`` compiles for runs of at least
  ``AUTO_MIN_EVALUATIONS`` right-hand sides (a compile costs about 1 s) and
  uses a cached kernel for shorter ones; trims (``xdot``) and ``linearise``
  use kernels built or cached, and build them once
  ``AUTO_BUILD_EVALUATIONS`` numpy evaluations were spent on the same model
  (rent or buy: a sweep over one machine pays at most about twice the best
  choice; a machine rebuilt per speed, as the Sharp models, stays on numpy);
  a single ``rk4_step`` stays numpy.  Both paths agree to rounding (tests:
  1e-10), not bit for bit, so for bitwise-reproducible results whatever the
  cache and the process history, set 0 or 1.

Without a working compiler, or for model code that cannot be traced (a Python
branch on the state: TracingError names file:line), callers get numpy after a
one-line warning.  ``python -m cycle_sim.model.compiled [MACHINE...]`` fills
the cache.

Cache: ``$CYCLE_SIM_CACHE``, else ``$XDG_CACHE_HOME/cycle_sim``, else
``~/.cache/cycle_sim`` (never inside the repository); entries are
``<key>_<part>.so`` + ``.json`` (output names and the library's sha256, so a
truncated or corrupt library is detected and rebuilt; written by atomic
rename, so concurrent builders and loaded libraries are safe), kept under
256 MB (``$CYCLE_SIM_CACHE_MB``) by dropping the least recently used.
"""
from __future__ import annotations

import ctypes
import hashlib
import json
import os
import pickle
import shutil
import subprocess
import tempfile
import warnings
import weakref
from pathlib import Path

import numpy as np

from cycle_sim.errors import ModelError, NumericalError
from cycle_sim.model.codegen import emit_c
from cycle_sim.model.codegen.tracer import Trace, TracingError, as_outputs

CFLAGS = ["-shared", "-fPIC", "-fno-math-errno"]
# per part: the RK4 kernel at -O2; the output vector and the complex-step twin
# (used once per linearisation) at -O1, which compiles several times faster
PART_FLAGS = {"rhs": ["-O2"], "outs": ["-O1"], "poses": ["-O1"], "cs": ["-O1", "-fcx-limited-range"]}
# the ensemble stepper (rhs + rk4_batch in one library, built on first use);
# no contraction into fused multiply-adds, so that a vector lane equals the
# scalar loop bit for bit (the vector loop, the one used, loses nothing by it)
PART_FLAGS["batch"] = ["-O2", "-ffp-contract=off"]
# the whole-run lockstep loop (rhs + rk4 as the rhs part, the contact points of
# the poses part, the controllers and roads of codegen/loop_c.py), built on first use
PART_FLAGS["loop"] = ["-O2"]
_MODEL_DIR = Path(__file__).resolve().parent


class CompileError(ModelError):
    """The generated code could not be compiled or loaded."""


def fast_mode():
    """CYCLE_SIM_FAST: 'off' ('0', 'false', 'no'), 'on' ('1', 'true', 'yes':
    compile whenever a kernel is asked for) or 'auto' (unset: compile for
    runs long enough to repay the compile time, else use a cached kernel or
    numpy)."""
    v = os.environ.get("CYCLE_SIM_FAST", "auto").strip().lower()
    if v in ("0", "false", "no", "off"):
        return "off"
    if v in ("1", "true", "yes", "on"):
        return "on"
    return "auto"


def fast_enabled():
    return fast_mode() != "off"


# 'auto': a compile (about 1 s for SL2001) repays itself after this many
# numpy evaluations (about 1.5 ms each)
AUTO_MIN_EVALUATIONS = 800


def kernel_for_run(model, evaluations, fast=None):
    """The kernel for a run of about ``evaluations`` right-hand sides, or None.

    ``fast``: True (compile if needed), False (numpy), None (CYCLE_SIM_FAST).
    """
    if fast is None:
        mode = fast_mode()
        if mode == "off":
            return None
        if mode == "auto" and evaluations < AUTO_MIN_EVALUATIONS and not is_cached(model):
            return None
        fast = True
    return kernel_for(model, fast)


def cache_dir():
    env = os.environ.get("CYCLE_SIM_CACHE")
    if env:
        return Path(env)
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "cycle_sim"


def compiler():
    return os.environ.get("CC") or "gcc"


def extra_cflags():
    """$CYCLE_SIM_CFLAGS, appended to every compile (part of the cache key);
    e.g. '-march=native' (about 25 % faster on the machine of bench/README.md,
    not portable: keep such a cache to one kind of CPU)."""
    return os.environ.get("CYCLE_SIM_CFLAGS", "").split()


def host_cflags():
    """Flags for this CPU's fused multiply-add and AVX2, when it has them
    (x86-64 Linux): about 1.5x faster RK4 for SL2001 (bench/README.md), and
    part of the cache key, so a cache shared with a CPU without them keeps a
    kernel per kind.  ``CYCLE_SIM_PORTABLE=1`` turns them off (the FMU export
    never uses them: an FMU travels)."""
    global _host_flags
    if os.environ.get("CYCLE_SIM_PORTABLE", "").strip().lower() in ("1", "true", "yes", "on"):
        return []
    if _host_flags is None:
        _host_flags = []
        try:
            with open("/proc/cpuinfo") as f:
                for line in f:
                    if line.startswith("flags"):
                        have = set(line.split(":", 1)[1].split())
                        if {"avx2", "fma"} <= have:
                            _host_flags = ["-mavx2", "-mfma"]
                        break
        except OSError:
            pass
    return list(_host_flags)


def _part_flags(part):
    """PART_FLAGS[part], and for the ensemble stepper four runs per vector
    where AVX2 has the registers for them (``-DVW=4``: 1.4x the two-lane
    loop, measured; a function of the host flags, which the key holds)."""
    flags = list(PART_FLAGS[part])
    if part == "batch" and "-mavx2" in host_cflags():
        flags.append("-DVW=4")
    return flags


_host_flags = None
_source_hash = None


def _code_hash():
    """Hash of every source file of cycle_sim/model: a change of any formula
    must regenerate the kernels."""
    global _source_hash
    if _source_hash is None:
        h = hashlib.sha256()
        for p in sorted(_MODEL_DIR.rglob("*.py")):
            h.update(str(p.relative_to(_MODEL_DIR)).encode())
            h.update(p.read_bytes())
        _source_hash = h.hexdigest()
    return _source_hash


_keys = {}   # id(model) -> (weakref, key): one pickle per model object


def model_key(model):
    seen = _keys.get(id(model))
    if seen is not None and seen[0]() is model:
        return seen[1]
    key = _model_key(model)
    try:
        _keys[id(model)] = (weakref.ref(model, lambda _r, k=id(model): _keys.pop(k, None)), key)
    except TypeError:
        pass
    return key


def _model_key(model):
    h = hashlib.sha256()
    h.update(f"gen {emit_c.GENERATOR_VERSION} cc {compiler()} {CFLAGS} {PART_FLAGS} {host_cflags()} {extra_cflags()}\n".encode())
    h.update(_code_hash().encode())
    state = dict(model.__dict__)
    h.update(pickle.dumps(state, protocol=4))
    return h.hexdigest()[:32]


# --------------------------------------------------------------------------
# tracing and generation

def trace_model(model, outputs=True):
    """(graph, xdot list, output names, output list) of the traced RHS."""
    from cycle_sim.model.dynamics import evaluate

    with Trace() as g:
        x = g.input_array("x", model.n_states)
        u = g.input_array("u", len(model.inputs))
        t = g.node("in", (), ("t", 0))
        ev = evaluate(model, t, x, u, want_outputs=outputs)
        xdot = as_outputs([ev.xdot])
        names, outs = [], []
        if outputs:
            for k, v in ev.outputs.items():
                names.append(k)
                outs.extend(as_outputs([v]))
                if len(outs) != len(names):
                    raise TracingError(f"output {k} is not a scalar")
    return g, xdot, names, outs


def trace_poses(model):
    """(graph, names, output list) of ``poses.pose_vector`` (body poses and
    velocities, contact frames, full speeds: what a publisher needs)."""
    from cycle_sim.model.poses import pose_vector, pose_vector_names

    with Trace() as g:
        x = g.input_array("x", model.n_states)
        u = g.input_array("u", len(model.inputs))
        outs = as_outputs([np.array(pose_vector(model, x, u), dtype=object)])
    return g, pose_vector_names(model), outs


def generate_source(model, part="rhs"):
    """(C source of one part, output names, graph size)."""
    if part == "poses":
        g, names, outs = trace_poses(model)
        return emit_c.emit_part(part, g, model.n_states, len(model.inputs), [], outs), names, len(g.nodes)
    if part == "loop":
        return _loop_source(model)
    g, xdot, names, outs = trace_model(model, outputs=(part == "outs"))
    return emit_c.emit_part(part, g, model.n_states, len(model.inputs), xdot, outs), names, len(g.nodes)


def contact_rows(model):
    """Indices in ``poses.pose_vector`` of each wheel's contact point x and y (model axes)."""
    from cycle_sim.model.poses import BODY_SIZE, WHEEL_SIZE

    k0 = BODY_SIZE * len(model.bodies) + 3
    return [k0 + WHEEL_SIZE * w + j for w in range(len(model.wheels)) for j in range(2)]


def _loop_source(model):
    """The "loop" part: dx/dt and RK4 (the rhs part's code), ``contacts`` (the
    wheels' contact x, y from the traced poses, dead code left out) and the
    loop of ``codegen.loop_c``."""
    from cycle_sim.model.codegen import loop_c

    g, xdot, _, _ = trace_model(model, outputs=False)
    gp, _, pouts = trace_poses(model)
    nw = len(model.wheels)
    if nw > 8:
        raise CompileError(f"{model.name}: the compiled loop takes up to 8 wheels, the model has {nw}")
    rk4 = emit_c.RK4.split("/* Complex-step")[0]
    src = "\n".join([f"/* generated by cycle_sim.model.codegen (version {emit_c.GENERATOR_VERSION}); do not edit */",
                     emit_c.PRELUDE, f"#define NSTATES {model.n_states}", f"#define NINPUTS {len(model.inputs)}",
                     emit_c.emit_function(g, "rhs", xdot), rk4,
                     emit_c.emit_function(gp, "contacts", [pouts[r] for r in contact_rows(model)]),
                     loop_c.LOOP])
    return src, [], len(g.nodes) + len(gp.nodes)


def _build(model, key, part, directory):
    cc = compiler()
    if shutil.which(cc) is None:
        raise CompileError(f"C compiler {cc!r} not found")
    src, names, n_nodes = generate_source(model, part)
    directory.mkdir(parents=True, exist_ok=True)
    stem = f"{key}_{part}"
    with tempfile.TemporaryDirectory(dir=directory) as tmp:
        c_file = Path(tmp) / f"{stem}.c"
        c_file.write_text(src)
        so_tmp = Path(tmp) / f"{stem}.so"
        proc = subprocess.run([cc, *_part_flags(part), *CFLAGS, *host_cflags(), *extra_cflags(), "-o", str(so_tmp), str(c_file), "-lm"],
                              capture_output=True, text=True)
        if proc.returncode != 0:
            raise CompileError(f"{cc} failed on the generated code: {proc.stderr.strip()[:500]}")
        digest = hashlib.sha256(so_tmp.read_bytes()).hexdigest()
        meta = {"generator": emit_c.GENERATOR_VERSION, "model": model.name, "part": part,
                "n_states": model.n_states, "n_inputs": len(model.inputs), "outputs": names,
                "sha256": digest, "nodes": n_nodes}
        os.replace(so_tmp, directory / f"{stem}.so")
        meta_tmp = Path(tmp) / f"{stem}.json"
        meta_tmp.write_text(json.dumps(meta))
        os.replace(meta_tmp, directory / f"{stem}.json")
        if os.environ.get("CYCLE_SIM_KEEP_C"):
            shutil.copy(c_file, directory / f"{stem}.c")
    _prune(directory)


CACHE_MAX_BYTES = 256 * 2 ** 20


def _prune(directory, max_bytes=None):
    """Keep the cache under CACHE_MAX_BYTES ($CYCLE_SIM_CACHE_MB): every edit of
    the model code makes new keys, so the least recently used entries go (a
    load touches its .json)."""
    limit = max_bytes if max_bytes is not None else int(float(os.environ.get("CYCLE_SIM_CACHE_MB", 0)) * 2 ** 20) or CACHE_MAX_BYTES
    entries = []
    total = 0
    for js in directory.glob("*.json"):
        try:
            used = js.stat().st_mtime
            size = sum(p.stat().st_size for p in (js, js.with_suffix(".so"), js.with_suffix(".c")) if p.exists())
        except OSError:
            continue
        entries.append((used, size, js))
        total += size
    for used, size, js in sorted(entries):
        if total <= limit:
            break
        for p in (js.with_suffix(".so"), js.with_suffix(".c"), js):
            try:
                p.unlink()
            except OSError:
                pass
        total -= size


def _load(model, key, part, directory):
    stem = f"{key}_{part}"
    so, js = directory / f"{stem}.so", directory / f"{stem}.json"
    meta = json.loads(js.read_text())
    if (meta.get("generator") != emit_c.GENERATOR_VERSION or meta.get("n_states") != model.n_states
            or meta.get("n_inputs") != len(model.inputs) or meta.get("part") != part):
        raise CompileError("stale cache entry")
    if hashlib.sha256(so.read_bytes()).hexdigest() != meta.get("sha256"):
        raise CompileError("corrupt cache entry (checksum)")
    try:
        os.utime(js)               # last use, for _prune
    except OSError:
        pass
    return ctypes.CDLL(str(so)), meta


def load_part(model, key, part, rebuild=False, build=True):
    """(ctypes library, metadata) of one part, built on a cache miss.

    A cache entry that cannot be read, fails its checksum or does not load is
    rebuilt.  ``build=False`` returns None on a miss instead.
    """
    directory = cache_dir()
    memo = (str(directory), key, part)
    if not rebuild:
        if memo in _loaded:
            return _loaded[memo]
        try:
            _loaded[memo] = _load(model, key, part, directory)
            return _loaded[memo]
        except (OSError, ValueError, KeyError, AttributeError, CompileError):
            if not build:
                return None
    _build(model, key, part, directory)
    try:
        _loaded[memo] = _load(model, key, part, directory)
        return _loaded[memo]
    except (OSError, ValueError, KeyError, AttributeError) as err:
        raise CompileError(f"cannot load the compiled right-hand side: {err}") from None


_loaded = {}    # (cache dir, key, part) -> (library, metadata): checked and loaded once per process


def compile_rhs(model, rebuild=False, parts=("rhs",)):
    """The compiled right-hand side of ``model`` (a :class:`CompiledRHS`),
    with ``parts`` built now; the others ("outs", "cs") are built on first use.

    Raises TracingError (code that cannot be traced, naming file:line) or
    CompileError (no compiler, compile failure).
    """
    key = model_key(model)
    kern = CompiledRHS(model, key)
    for p in parts:
        kern._part(p, rebuild=rebuild)
    return kern


def is_cached(model):
    """True when the model's RK4 kernel is already in the cache (no compile needed)."""
    entry = _kernels.get(id(model))
    if entry is not None and entry[0]() is model:
        return entry[2] is not None
    seen = _cached_flags.get(id(model))
    if seen is not None and seen[0]() is model:
        return seen[1]
    try:
        found = load_part(model, model_key(model), "rhs", build=False) is not None
    except (TracingError, CompileError, OSError, pickle.PicklingError, TypeError, AttributeError):
        found = False
    try:
        _cached_flags[id(model)] = (weakref.ref(model, lambda _r, k=id(model): _cached_flags.pop(k, None)), found)
    except TypeError:
        pass
    return found


_cached_flags = {}   # id(model) -> (weakref, bool): the answer of is_cached, asked once per model


_kernels = {}      # id(model) -> (weakref to model, None, kernel or None)
_warned = set()


def _warn_once(msg):
    """One line on stderr (no source line: the 'file' is cycle_sim), once per message."""
    if msg not in _warned:
        _warned.add(msg)
        warnings.warn_explicit(msg, RuntimeWarning, "cycle_sim", 0, module="cycle_sim.model.compiled")


def kernel_for(model, fast=None):
    """The model's compiled kernel when the fast path is on and available, else None.

    Memoised per model object; the cache key covers the model's whole content
    and the model source code, so an edited model gets its own kernel.
    """
    if fast is None:
        fast = fast_enabled()
    if not fast:
        return None
    entry = _kernels.get(id(model))
    if entry is not None and entry[0]() is model:
        return entry[2]
    try:
        kern = compile_rhs(model)
    except TracingError as err:
        _warn_once(f"cycle_sim: {model.name}: right-hand side not compiled ({err}); using numpy")
        kern = None
    except (CompileError, OSError, pickle.PicklingError) as err:
        _warn_once(f"cycle_sim: compiled right-hand side unavailable ({err}); using numpy")
        kern = None
    try:
        ref = weakref.ref(model, lambda _r, k=id(model): _kernels.pop(k, None))
    except TypeError:
        return kern
    _kernels[id(model)] = (ref, None, kern)
    return kern


def batch_kernel(model, required=False):
    """A kernel with only its ensemble stepper (part "batch": dx/dt, RK4 and
    ``rk4_batch`` in one library) built or loaded, or None after a one-line
    warning (no compiler, untraceable model); ``required`` raises instead.
    A model variant (an ensemble's parameter draw) thus costs one compile,
    not two (the "rhs" part is not needed for it)."""
    entry = _kernels.get(id(model))
    kern = entry[2] if entry is not None and entry[0]() is model and entry[2] is not None else None
    try:
        if kern is None:
            kern = CompiledRHS(model, model_key(model))
        kern._part("batch")
        return kern
    except TracingError as err:
        if required:
            raise
        _warn_once(f"cycle_sim: {model.name}: ensemble stepper not compiled ({err}); using numpy")
    except (CompileError, OSError, pickle.PicklingError) as err:
        if required:
            raise
        _warn_once(f"cycle_sim: compiled ensemble stepper unavailable ({err}); using numpy")
    return None


class CompiledRHS:
    """Callable ``f(t, x, inputs) -> xdot`` on the generated C.

    Also ``outputs(t, x, inputs)`` (the output dict of
    ``evaluate(..., want_outputs=True)`` without the speeds), ``rk4`` (fixed
    steps with held inputs, entirely in C) and ``jacobian`` (complex-step
    A, B from the C complex twin, every column in one call).
    """

    def __init__(self, model, key):
        self.model_name = model.name
        self.key = key
        self.n = model.n_states
        self.nu = len(model.inputs)
        self._model_ref = weakref.ref(model)
        self._libs = {}
        self._x = np.zeros(max(self.n, 1))
        self._u = np.zeros(max(self.nu, 1))
        self._f = np.zeros(max(self.n, 1))
        self._done = np.zeros(1, dtype=np.intc)
        self._px, self._pu, self._pf = (a.ctypes.data for a in (self._x, self._u, self._f))
        self._pdone = self._done.ctypes.data
        self.output_names = None
        self._rhs = self._rk4 = self._outs = self._jac = self._poses = None

    def _part(self, part, rebuild=False):
        if part in self._libs:
            return self._libs[part]
        model = self._model_ref()
        if model is None:
            raise CompileError("the model of this kernel no longer exists")
        lib, meta = load_part(model, self.key, part, rebuild=rebuild)
        vp, dbl, ci = ctypes.c_void_p, ctypes.c_double, ctypes.c_int
        if part == "rhs":
            lib.rhs.argtypes = [vp, vp, dbl, vp]
            lib.rhs.restype = ci
            lib.rk4.argtypes = [dbl, vp, vp, dbl, ci, vp]
            lib.rk4.restype = ci
            self._rhs, self._rk4 = lib.rhs, lib.rk4
        elif part == "outs":
            lib.outs.argtypes = [vp, vp, dbl, vp]
            lib.outs.restype = ci
            self._outs = lib.outs
            self.output_names = list(meta["outputs"])
            self._y = np.zeros(max(len(self.output_names), 1))
            self._py = self._y.ctypes.data
        elif part == "poses":
            lib.poses.argtypes = [vp, vp, dbl, vp]
            lib.poses.restype = ci
            self._poses = lib.poses
            self._p = np.zeros(max(len(meta["outputs"]), 1))
            self._pp = self._p.ctypes.data
        elif part == "loop":
            ll = ctypes.c_longlong
            lib.loop_run.argtypes = [vp] * 6 + [ll, ci, ll, ll, dbl, ci] + [vp] * 6
            lib.loop_run.restype = ci
        elif part == "batch":
            lib.rk4_batch.argtypes = [ci, dbl, vp, vp, ci, dbl, ci, ci, ci, vp, vp, vp, vp, vp, vp, ci, vp, vp]
            lib.rk4_batch.restype = ci
            lib.rk4_batch_v.argtypes = lib.rk4_batch.argtypes
            lib.rk4_batch_v.restype = ci
            self._batch, self._batch_v = lib.rk4_batch, lib.rk4_batch_v
        else:
            lib.jac_cs.argtypes = [vp, vp, dbl, dbl, ci, vp]
            lib.jac_cs.restype = ci
            self._jac = lib.jac_cs
        self._libs[part] = lib
        return lib

    def _set(self, x, inputs):
        self._x[:self.n] = x
        if inputs is not None and self.nu:
            self._u[:self.nu] = inputs
        else:
            self._u[:] = 0.0

    def __call__(self, t, x, inputs=None):
        self._set(x, inputs)
        if self._rhs(self._px, self._pu, float(t), self._pf):
            raise np.linalg.LinAlgError("singular matrix in the compiled right-hand side")
        return self._f[:self.n].copy()

    def outputs(self, t, x, inputs=None):
        if self._outs is None:
            self._part("outs")
        self._set(x, inputs)
        self._outs(self._px, self._pu, float(t), self._py)
        return dict(zip(self.output_names, self._y.tolist()))

    def poses(self, x, inputs=None):
        """``poses.pose_vector`` at (x, inputs) (a new array)."""
        if self._poses is None:
            self._part("poses")
        self._set(x, inputs)
        self._poses(self._px, self._pu, 0.0, self._pp)
        return self._p.copy()

    def outputs_batch(self, times, states, inputs=None):
        """(output names, array (len(times), n_outputs)) at many states with
        the same inputs: one C call per row, no dict per row."""
        if self._outs is None:
            self._part("outs")
        X = np.ascontiguousarray(states, dtype=float)
        Y = np.empty((len(X), len(self.output_names)))
        self._set(X[0] if len(X) else np.zeros(self.n), inputs)
        px, stride_x, py, stride_y = X.ctypes.data, X.strides[0], Y.ctypes.data, Y.strides[0]
        f, pu = self._outs, self._pu
        for i, t in enumerate(times):
            f(px + i * stride_x, pu, float(t), py + i * stride_y)
        return self.output_names, Y

    def _outs_rows_fn(self):
        """The part's ``outs_rows`` (all rows in one call), typed once; None in an older library."""
        if not hasattr(self, "_rows_fn"):
            fn = getattr(self._libs["outs"], "outs_rows", None)
            if fn is not None:
                fn.argtypes = [ctypes.c_void_p] * 3 + [ctypes.c_int, ctypes.c_void_p]
                fn.restype = ctypes.c_int
            self._rows_fn = fn
        return self._rows_fn

    def outputs_rows(self, times, states, inputs):
        """(output names, array) at many states, each with its own inputs row
        (the manoeuvre runner's checks, ``cycle-sim simulate``): one C call
        for all rows (``outs_rows``)."""
        if self._outs is None:
            self._part("outs")
        X = np.ascontiguousarray(states, dtype=float)
        U = np.ascontiguousarray(inputs, dtype=float)
        Y = np.empty((len(X), len(self.output_names)))
        rows = self._outs_rows_fn()
        if rows is not None and len(X):
            if U.shape != (len(X), self.nu) or X.shape != (len(X), self.n):
                raise ValueError(f"outputs_rows: states {X.shape}, inputs {U.shape}: expected ({len(X)}, {self.n}), "
                                 f"({len(X)}, {self.nu})")
            T = np.ascontiguousarray(times, dtype=float)
            rows(X.ctypes.data, U.ctypes.data if self.nu else self._pu, T.ctypes.data, len(X), Y.ctypes.data)
            return self.output_names, Y
        px, sx, py, sy = X.ctypes.data, X.strides[0], Y.ctypes.data, Y.strides[0]
        f, pu, u = self._outs, self._pu, self._u
        for i, t in enumerate(times):
            if self.nu:
                u[:self.nu] = U[i]
            f(px + i * sx, pu, float(t), py + i * sy)
        return self.output_names, Y

    def rk4(self, t, x, dt, inputs, nsteps=1):
        """(x after nsteps RK4 steps, status, steps done); status 0 = ok,
        1 singular solve, 2 non-finite (x is then the state before the
        failing step)."""
        self._set(x, inputs)
        st = self._rk4(float(t), self._px, self._pu, float(dt), int(nsteps), self._pdone)
        return self._x[:self.n].copy(), st, int(self._done[0])

    def rk4_batch(self, t, X, U, dt, nsteps, every=1, sel=(), limits=None, record=True, simd=True,
                  row_inputs=(), R=None):
        """An ensemble in one C call (part "batch", built on first use):
        ``X`` (runs x n, updated in place), inputs ``U`` held per run (runs x
        nu) or shared (nu,).  Returns (rec (runs x rows x len(sel)) or None,
        peak |x| (runs x len(sel)), status (0 ok, 1 singular, 2 non-finite,
        3 limit), done steps); see ``emit_c.BATCH``.  The C loop runs
        without the GIL (ctypes), so threads may run chunks in parallel.
        ``simd``: VW runs at a time on vectors (``rk4_batch_v``, VW = 4 with
        AVX2, else 2; each run bit for bit as with ``simd=False``, the
        scalar loop).  ``row_inputs``
        (input indices) and ``R`` (runs x nsteps x len(row_inputs)): those
        inputs per run and step, held over the step (a road per run)."""
        if "batch" not in self._libs:
            self._part("batch")
        X = np.asarray(X)
        if X.dtype != np.float64 or not X.flags.c_contiguous or X.ndim != 2 or X.shape[1] != self.n:
            raise ValueError(f"X: expected a C-contiguous float array (runs, {self.n})")
        runs = len(X)
        U = np.ascontiguousarray(np.zeros(self.nu) if U is None else U, dtype=float)
        if U.ndim == 1:
            stride = 0
            U = np.concatenate([U, [0.0]]) if U.size == 0 else U
        else:
            if U.shape != (runs, self.nu):
                raise ValueError(f"U: expected shape ({runs}, {self.nu}) or ({self.nu},)")
            stride = self.nu
            U = U if U.size else np.zeros((runs, 1))
        every = max(1, int(every))
        nsteps = int(nsteps)
        sel_a = np.ascontiguousarray(sel, dtype=np.intc)
        k = len(sel_a)
        sel_p = sel_a if k else np.zeros(1, dtype=np.intc)
        lim = None if limits is None else np.ascontiguousarray(limits, dtype=float)
        rows = nsteps // every + 1
        rec = np.empty((runs, rows, k)) if record and k else None
        peak = np.zeros((runs, max(k, 1)))
        status = np.zeros(runs, dtype=np.intc)
        done = np.zeros(runs, dtype=np.intc)
        rsel = np.ascontiguousarray(row_inputs, dtype=np.intc)
        nr = len(rsel)
        if nr:
            R = np.ascontiguousarray(R, dtype=float)
            if R.shape != (runs, nsteps, nr) or rsel.min() < 0 or rsel.max() >= self.nu:
                raise ValueError(f"R: expected shape ({runs}, {nsteps}, {nr}) for inputs {list(rsel)} of {self.nu}")
        (self._batch_v if simd else self._batch)(runs, float(t), X.ctypes.data, U.ctypes.data, stride, float(dt), nsteps, every, k,
                    sel_p.ctypes.data, None if lim is None else lim.ctypes.data,
                    None if rec is None else rec.ctypes.data, peak.ctypes.data, status.ctypes.data, done.ctypes.data,
                    nr, rsel.ctypes.data if nr else None, R.ctypes.data if nr else None)
        return rec, peak[:, :k], status, done

    def loop_ready(self, build=True):
        """True when the whole-run loop (part "loop") is loaded; ``build=False``
        only loads a cached one."""
        if "loop" in self._libs:
            return True
        if not build:
            model = self._model_ref()
            if model is None or load_part(model, self.key, "loop", build=False) is None:
                return False
        self._part("loop")
        return True

    def loop(self, P, I, M, x, u_prev, u0, k0, n, last, exchange_ns, dt, substeps, X, U, CMD, RD):
        """Exchanges k0 .. k0 + n - 1 of the lockstep loop in one C call (``codegen.loop_c``):
        X, U, CMD, RD (n rows each, C-contiguous) filled, x, u_prev and the
        memory M updated in place; (status, rows recorded, steps done)."""
        lib = self._libs["loop"] if "loop" in self._libs else self._part("loop")
        arrs = (P, I, M, x, u_prev, u0, X, U, CMD, RD)
        for a in arrs:
            if not a.flags.c_contiguous:
                raise ValueError("loop: expected C-contiguous arrays")
        if len(X) < n or len(U) < n or len(RD) < n or len(CMD) < n:
            raise ValueError(f"loop: record arrays shorter than {n} rows")
        rows = np.zeros(1, dtype=np.intc)
        done = np.zeros(1, dtype=np.intc)
        st = lib.loop_run(P.ctypes.data, I.ctypes.data, M.ctypes.data, x.ctypes.data, u_prev.ctypes.data,
                          u0.ctypes.data, int(k0), int(n), int(last), int(exchange_ns), float(dt), int(substeps),
                          X.ctypes.data, U.ctypes.data, CMD.ctypes.data, RD.ctypes.data, rows.ctypes.data,
                          done.ctypes.data)
        return int(st), int(rows[0]), int(done[0])

    def call_complex(self, t, x, inputs=None):
        """dx/dt at complex (x, inputs) on the complex twin (for complex step)."""
        if self._jac is None:
            self._part("cs")
        if not hasattr(self, "_rhs_c"):
            lib = self._libs["cs"]
            lib.rhs_c.argtypes = [ctypes.c_void_p, ctypes.c_void_p, ctypes.c_double, ctypes.c_void_p]
            lib.rhs_c.restype = ctypes.c_int
            self._rhs_c = lib.rhs_c
            self._xc = np.zeros(max(self.n, 1), dtype=complex)
            self._uc = np.zeros(max(self.nu, 1), dtype=complex)
            self._fc = np.zeros(max(self.n, 1), dtype=complex)
            self._pxc, self._puc, self._pfc = (a.ctypes.data for a in (self._xc, self._uc, self._fc))
        self._xc[:self.n] = x
        self._uc[:] = 0.0
        if inputs is not None and self.nu:
            self._uc[:self.nu] = inputs
        if self._rhs_c(self._pxc, self._puc, float(np.real(t)), self._pfc):
            raise np.linalg.LinAlgError("singular matrix in the compiled right-hand side")
        return self._fc[:self.n].copy()

    def trajectory(self, t, x, dt, inputs, nsteps, every=1):
        """RK4 run with held inputs in C: (states at steps 0, every, 2 every, ...
        (rows), status, steps done).  ``last_state()`` is then the final state,
        or on failure (status 1 singular, 2 non-finite) the state before the
        failing step."""
        if not hasattr(self, "_traj"):
            lib = self._libs["rhs"]
            lib.rk4_traj.argtypes = [ctypes.c_double, ctypes.c_void_p, ctypes.c_void_p, ctypes.c_double,
                                     ctypes.c_int, ctypes.c_int, ctypes.c_void_p, ctypes.c_void_p]
            lib.rk4_traj.restype = ctypes.c_int
            self._traj = lib.rk4_traj
        every = max(1, int(every))
        rows = int(nsteps) // every + 1
        out = np.empty((rows, self.n))
        self._set(x, inputs)
        st = self._traj(float(t), self._px, self._pu, float(dt), int(nsteps), every, out.ctypes.data, self._pdone)
        return out, st, int(self._done[0])

    def rk4_rows(self, t, x, dt, inputs_rows):
        """RK4 with one inputs row per step held over it (zero-order hold, as
        the step-by-step loop holds them), in one C call: (states before step
        0 and after every step (rows), status, steps done); status as
        :meth:`rk4`, on a failure the rows up to ``done`` are the run."""
        if not hasattr(self, "_rows"):
            lib = self._part("rhs")
            lib.rk4_rows.argtypes = [ctypes.c_double, ctypes.c_void_p, ctypes.c_void_p, ctypes.c_double,
                                     ctypes.c_int, ctypes.c_void_p, ctypes.c_void_p]
            lib.rk4_rows.restype = ctypes.c_int
            self._rows = lib.rk4_rows
        U = np.ascontiguousarray(inputs_rows, dtype=float).reshape(-1, self.nu)
        nsteps = len(U)
        out = np.empty((nsteps + 1, self.n))
        self._set(x, None)
        st = self._rows(float(t), self._px, U.ctypes.data if self.nu else self._pu, float(dt), nsteps,
                        out.ctypes.data, self._pdone)
        done = int(self._done[0])
        return (out if st == 0 else out[:done + 1]), st, done

    def last_state(self):
        return self._x[:self.n].copy()

    def jacobian(self, t, x, inputs=None, h=1e-30, wrt_inputs=True):
        """Complex-step (df/dx, df/du) at (t, x, inputs), exact to rounding."""
        if self._jac is None:
            self._part("cs")
        n, nu = self.n, (self.nu if wrt_inputs else 0)
        J = np.zeros((n, n + nu))
        self._set(x, inputs)
        if self._jac(self._px, self._pu, float(t), float(h), nu, J.ctypes.data):
            raise np.linalg.LinAlgError("singular matrix in the compiled right-hand side")
        return J[:, :n], J[:, n:]

    def jacobians(self, t, X, U=None, h=1e-30, wrt_inputs=False):
        """:meth:`jacobian` at every row of X (and U): (N, n, n [+ nu]) stacked
        [df/dx | df/du], each point the same C call on the rows in place (a
        sweep pays no per-point array set-up)."""
        if self._jac is None:
            self._part("cs")
        n, nu = self.n, self.nu
        X = np.ascontiguousarray(X, dtype=float).reshape(-1, n)
        npts = len(X)
        U = (np.zeros((npts, max(nu, 1))) if U is None or not nu
             else np.ascontiguousarray(U, dtype=float).reshape(npts, nu))
        m = n + (nu if wrt_inputs else 0)
        J = np.empty((npts, n, m))
        px, pu, pj = X.ctypes.data, U.ctypes.data, J.ctypes.data
        sx, su, sj = X.strides[0], U.strides[0], J.strides[0]
        jac, t, h, ncol = self._jac, float(t), float(h), m - n
        for k in range(npts):
            if jac(px + k * sx, pu + k * su, t, h, ncol, pj + k * sj):
                raise np.linalg.LinAlgError("singular matrix in the compiled right-hand side")
        return J

    def jacobian_columns(self, t, X, cols, U=None, h=1e-30):
        """Only the columns ``cols`` of [df/dx | df/du] (indices >= n are
        inputs) at every row of X (and U): (N, n, len(cols)), the values of
        :meth:`jacobian`'s columns (the same complex step x_c + i h through
        the same C twin), for callers that need fewer columns than all."""
        if self._jac is None:
            self._part("cs")
        lib = self._libs["cs"]
        lib.rhs_c.argtypes = [ctypes.c_void_p, ctypes.c_void_p, ctypes.c_double, ctypes.c_void_p]
        lib.rhs_c.restype = ctypes.c_int
        n, nu = self.n, self.nu
        X = np.asarray(X, dtype=float).reshape(-1, n)
        cols = np.asarray(cols, dtype=np.intp)
        npts, m = len(X), len(cols)
        if np.any((cols < 0) | (cols >= n + nu)):
            raise IndexError(f"jacobian_columns: columns {cols.tolist()} outside 0..{n + nu - 1}")
        XC = np.repeat(X.astype(complex)[:, None, :], m, axis=1)       # (N, m, n): one perturbed point per column
        UC = np.zeros((npts, m, max(nu, 1)), dtype=complex)
        if U is not None and nu:
            UC[:, :, :nu] = np.asarray(U, dtype=float).reshape(npts, 1, nu)
        on_x = np.flatnonzero(cols < n)
        on_u = np.flatnonzero(cols >= n)
        XC[:, on_x, cols[on_x]] += 1j * h
        UC[:, on_u, cols[on_u] - n] += 1j * h
        F = np.empty((npts, m, n), dtype=complex)
        px, pu, pf = XC.ctypes.data, UC.ctypes.data, F.ctypes.data
        row, urow, rhs_c, t = 16 * n, 16 * max(nu, 1), lib.rhs_c, float(t)
        for k in range(npts * m):
            if rhs_c(px + k * row, pu + k * urow, t, pf + k * row):
                raise np.linalg.LinAlgError("singular matrix in the compiled right-hand side")
        return np.swapaxes(F.imag, 1, 2) / h


# 'auto' for trims and linearisations: numpy evaluations spent per model key
# before its kernel is built (a rent-or-buy rule: a sweep over one machine
# pays at most about twice the optimum; a machine rebuilt per speed, as the
# Sharp models, never reaches it)
AUTO_BUILD_EVALUATIONS = 1500
_spent = {}


def _part_available(model, part):
    entry = _kernels.get(id(model))
    if entry is not None and entry[0]() is model and entry[2] is not None and part in entry[2]._libs:
        return True
    try:
        return load_part(model, model_key(model), part, build=False) is not None
    except (TracingError, CompileError, OSError, pickle.PicklingError, TypeError, AttributeError):
        return False


def _auto_allows(model, part, evaluations):
    """'auto': use (and, once enough numpy work was spent on this model, build) ``part``."""
    if part == "rhs" and is_cached(model):
        return True
    if part != "rhs" and is_cached(model) and _part_available(model, part):
        return True
    try:
        key = model_key(model)
    except (pickle.PicklingError, TypeError, AttributeError):
        return False
    _spent[key] = _spent.get(key, 0) + evaluations
    return _spent[key] >= AUTO_BUILD_EVALUATIONS


def jacobian_kernel(model, fast=None):
    """A kernel whose complex-step twin (part "cs") is ready, or None.

    'on' (or fast=True) builds it if needed; 'auto' uses it when it is built
    or cached, and builds it once AUTO_BUILD_EVALUATIONS numpy evaluations
    were spent on the same model; 'off' never.
    """
    mode = ("on" if fast else "off") if fast is not None else fast_mode()
    if mode == "off":
        return None
    if mode == "auto" and not _auto_allows(model, "cs", model.n_states + len(model.inputs)):
        return None
    kern = kernel_for(model, True)
    if kern is None or not _cs_ready(kern):
        return None
    return kern


def _cs_ready(kern):
    if "cs" in kern._libs:
        return True
    try:
        kern._part("cs")
        return True
    except (TracingError, CompileError, OSError) as err:
        _warn_once(f"cycle_sim: {kern.model_name}: complex-step kernel unavailable ({err}); using numpy")
        return False


def xdot(model, t, x, inputs=None, fast=None):
    """dx/dt of ``model`` (``evaluate(...).xdot``), on the compiled kernel when
    it is available: real states on ``rhs``, complex (complex-step) ones on
    the complex twin.  'auto' as ``jacobian_kernel``; a singular or
    non-finite case is left to numpy, which reports it."""
    from cycle_sim.model.dynamics import evaluate

    mode = ("on" if fast else "off") if fast is not None else fast_mode()
    cplx = np.iscomplexobj(x) or np.iscomplexobj(inputs)
    entry = _kernels.get(id(model))
    if mode != "off" and entry is not None and entry[0]() is model and entry[2] is not None:
        kern = entry[2]                 # the common case in a Newton loop: ready, no look-ups
        if "cs" in kern._libs or not cplx:
            try:
                return kern.call_complex(t, x, inputs) if cplx else kern(t, x, inputs)
            except np.linalg.LinAlgError:
                return evaluate(model, t, x, inputs).xdot
    if mode != "off" and (mode == "on" or _auto_allows(model, "cs" if cplx else "rhs", 1)):
        kern = kernel_for(model, True)
        if kern is not None:
            try:
                if not cplx:
                    return kern(t, x, inputs)
                if _cs_ready(kern):
                    return kern.call_complex(t, x, inputs)
            except np.linalg.LinAlgError:
                pass
    return evaluate(model, t, x, inputs).xdot


def main(argv=None):
    """``python -m cycle_sim.model.compiled [MACHINE ...]``: build (or check) the
    kernels of machines into the cache, e.g. once after an install, so that the
    'auto' mode finds them for trims, linearisations and short runs.
    ``--build-shipped``: the setup step's build (scripts/env.sh): the parts
    rhs, outs and cs of the shipped machines (SHIPPED), compiles in parallel,
    one line per machine; without a compiler one line saying so (exit 0: the
    numpy path then runs, after a one-line warning)."""
    import argparse
    import time

    from cycle_sim.model.machine import load_machine

    ap = argparse.ArgumentParser(description=main.__doc__.splitlines()[0])
    ap.add_argument("machines", nargs="*", help="machine names or paths (default: every shipped machine)")
    ap.add_argument("--build-shipped", action="store_true",
                    help=f"build the parts {', '.join(SHIPPED_PARTS)} of {', '.join(SHIPPED)} (the setup step)")
    args = ap.parse_args(argv)
    if args.build_shipped:
        return build_shipped(args.machines or SHIPPED)
    from cycle_sim.files.config import list_names
    names = args.machines or list_names("machines")
    status = 0
    for name in names:
        t0 = time.perf_counter()
        try:
            model = load_machine(name)
            compile_rhs(model, parts=PARTS_ALL)
            print(f"{name}: ok ({time.perf_counter() - t0:.1f} s) in {cache_dir()}")
        except (TracingError, CompileError, ModelError, OSError) as err:
            print(f"{name}: not compiled: {err}")
            status = 1
    return status


# the machines whose kernels the setup step builds, and the parts: dx/dt and
# RK4 (simulations, trims), outputs (recorded runs), complex step (Jacobians:
# trims, linearisations, root loci), the whole-run lockstep loop (cycle-sim run
# --offline, which builds it itself only for long runs); poses (ROS publishers)
# are left to first use
SHIPPED = ("sl2001", "sharp1971", "sharp1994", "whipple_benchmark")
SHIPPED_PARTS = ("rhs", "outs", "cs", "loop")


def build_shipped(names=SHIPPED, parts=SHIPPED_PARTS, workers=None):
    """Build ``parts`` of the machines ``names`` (as ``load_machine`` gives
    them) into the cache: tracing in this thread, the compiles (gcc
    processes) in parallel.  Prints one line per machine; returns 0, or 1 if
    a machine failed for another reason than a missing compiler."""
    import time
    from concurrent.futures import ThreadPoolExecutor

    from cycle_sim.model.machine import load_machine

    if shutil.which(compiler()) is None:
        print(f"cycle_sim kernels: C compiler {compiler()!r} not found: nothing built; simulations, trims and "
              f"linearisations use the numpy path (after a one-line warning)")
        return 0
    t0 = time.perf_counter()
    jobs, status = [], 0
    workers = workers or max(1, os.cpu_count() or 1)
    with ThreadPoolExecutor(workers) as ex:
        for name in names:
            try:
                model = load_machine(name)
                key = model_key(model)
            except (ModelError, OSError) as err:
                print(f"{name}: not compiled: {err}")
                status = 1
                continue
            # a cached part is loaded, not rebuilt (load_part), so a second run is quick
            jobs.append((name, time.perf_counter(), [ex.submit(load_part, model, key, p) for p in parts]))
        for name, t1, futs in jobs:
            try:
                for f in futs:
                    f.result()
                print(f"{name}: {', '.join(parts)} ready ({time.perf_counter() - t0:.1f} s) in {cache_dir()}")
            except (TracingError, CompileError, OSError) as err:
                print(f"{name}: not compiled: {err}")
                status = 1
    return status


PARTS_ALL = ("rhs", "outs", "poses", "cs", "loop")

if __name__ == "__main__":
    raise SystemExit(main())
