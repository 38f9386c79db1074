"""C source from a traced expression graph (``tracer.Graph``).

One function per output set, ``int NAME(const double *x, const double *u,
double t, double *out)``, returning 0, or 1 when a linear solve met a zero
pivot (singular matrix: the caller reports it as the numpy path would).
Only the nodes the outputs need are emitted (dead-code elimination), in
creation order (a topological order), each as one ``const`` local; ``select``
nodes are ternaries, ``solve`` nodes call an in-place LU with partial
pivoting on the run-time values.

``complex_step=True`` emits the same graph in ``double complex`` arithmetic
(inputs and outputs as interleaved re/im pairs), with every comparison,
sign and |x| on real parts exactly as the numpy path treats complex states:
the complex-step derivative of the compiled kernel is then exact too.
"""
from __future__ import annotations

import math

GENERATOR_VERSION = "2"

PRELUDE = r"""
#include <math.h>
#include <complex.h>
#include <string.h>

static inline double cs_sign(double a) { return a > 0.0 ? 1.0 : (a < 0.0 ? -1.0 : 0.0); }

/* Solve A X = B in place (A n x n row-major, B n x k), partial pivoting. */
static int cs_lu_solve(int n, int k, double *A, double *B)
{
    for (int c = 0; c < n; ++c) {
        int p = c;
        double best = fabs(A[c * n + c]);
        for (int r = c + 1; r < n; ++r) {
            double v = fabs(A[r * n + c]);
            if (v > best) { best = v; p = r; }
        }
        if (best == 0.0) return 1;
        if (p != c) {
            for (int j = 0; j < n; ++j) { double s = A[c * n + j]; A[c * n + j] = A[p * n + j]; A[p * n + j] = s; }
            for (int j = 0; j < k; ++j) { double s = B[c * k + j]; B[c * k + j] = B[p * k + j]; B[p * k + j] = s; }
        }
        double inv = 1.0 / A[c * n + c];
        for (int r = c + 1; r < n; ++r) {
            double f = A[r * n + c] * inv;
            if (f == 0.0) continue;
            for (int j = c + 1; j < n; ++j) A[r * n + j] -= f * A[c * n + j];
            for (int j = 0; j < k; ++j) B[r * k + j] -= f * B[c * k + j];
        }
    }
    for (int c = n - 1; c >= 0; --c) {
        double inv = 1.0 / A[c * n + c];
        for (int j = 0; j < k; ++j) {
            double s = B[c * k + j];
            for (int r = c + 1; r < n; ++r) s -= A[c * n + r] * B[r * k + j];
            B[c * k + j] = s * inv;
        }
    }
    return 0;
}

typedef double complex cplx;
static inline double cs_csign(cplx a) { return cs_sign(creal(a)); }
static inline double cs_cabs1(cplx a) { return fabs(creal(a)) + fabs(cimag(a)); }

static int cs_lu_solve_c(int n, int k, cplx *A, cplx *B)
{
    for (int c = 0; c < n; ++c) {
        int p = c;
        double best = cs_cabs1(A[c * n + c]);
        for (int r = c + 1; r < n; ++r) {
            double v = cs_cabs1(A[r * n + c]);
            if (v > best) { best = v; p = r; }
        }
        if (best == 0.0) return 1;
        if (p != c) {
            for (int j = 0; j < n; ++j) { cplx s = A[c * n + j]; A[c * n + j] = A[p * n + j]; A[p * n + j] = s; }
            for (int j = 0; j < k; ++j) { cplx s = B[c * k + j]; B[c * k + j] = B[p * k + j]; B[p * k + j] = s; }
        }
        cplx inv = 1.0 / A[c * n + c];
        for (int r = c + 1; r < n; ++r) {
            cplx f = A[r * n + c] * inv;
            if (f == 0.0) continue;
            for (int j = c + 1; j < n; ++j) A[r * n + j] -= f * A[c * n + j];
            for (int j = 0; j < k; ++j) B[r * k + j] -= f * B[c * k + j];
        }
    }
    for (int c = n - 1; c >= 0; --c) {
        cplx inv = 1.0 / A[c * n + c];
        for (int j = 0; j < k; ++j) {
            cplx s = B[c * k + j];
            for (int r = c + 1; r < n; ++r) s -= A[c * n + r] * B[r * k + j];
            B[c * k + j] = s * inv;
        }
    }
    return 0;
}
"""

_C_REAL = {"sin": "sin", "cos": "cos", "tan": "tan", "arcsin": "asin", "arccos": "acos", "arctan": "atan",
           "sinh": "sinh", "cosh": "cosh", "tanh": "tanh", "sqrt": "sqrt", "exp": "exp", "log": "log"}
_C_CPLX = {k: "c" + v for k, v in _C_REAL.items()}
_CMP = {"lt": "<", "le": "<=", "gt": ">", "ge": ">=", "eq": "==", "ne": "!="}


def _const(v):
    if isinstance(v, bool):
        return "1" if v else "0"
    v = float(v)
    if math.isnan(v):
        return "NAN"
    if math.isinf(v):
        return "INFINITY" if v > 0 else "(-INFINITY)"
    r = repr(v)
    if "e" not in r and "." not in r and "inf" not in r:
        r += ".0"
    return r


def needed_nodes(graph, roots):
    """Ids of the nodes the roots depend on."""
    need = set()
    stack = [r for r in roots]
    nodes = graph.nodes
    while stack:
        i = stack.pop()
        if i in need:
            continue
        need.add(i)
        for a in nodes[i][1]:
            if a[0] == "s" and a[1] not in need:
                stack.append(a[1])
    return need


def emit_function(graph, name, outputs, input_names=("x", "u"), complex_step=False):
    """C text of ``int name(const double *x, const double *u, double t, double *out)``.

    ``outputs``: list of Sym-or-number, one per entry of ``out``.
    """
    from cycle_sim.model.codegen.tracer import Sym

    roots = [o.id for o in outputs if isinstance(o, Sym)]
    need = sorted(needed_nodes(graph, roots))
    T = "cplx" if complex_step else "double"
    fn = _C_CPLX if complex_step else _C_REAL
    re = (lambda s: f"creal({s})") if complex_step else (lambda s: s)
    lines = []
    if complex_step:
        lines.append(f"int {name}(const double *x_ri, const double *u_ri, double t, double *out_ri)\n{{")
        lines.append("    const cplx *x = (const cplx *)x_ri; const cplx *u = (const cplx *)u_ri; cplx *out = (cplx *)out_ri;")
    else:
        lines.append(f"int {name}(const double *x, const double *u, double t, double *out)\n{{")
    lines.append("    int status = 0;")
    nodes = graph.nodes
    solve_size = {}

    def a(arg):
        if arg[0] == "c":
            return _const(arg[1])
        i = arg[1]
        op = nodes[i][0]
        if op == "in":
            nm, k = nodes[i][2]
            return "t" if nm == "t" else f"{nm}[{k}]"
        return f"t{i}"

    for i in need:
        op, args, extra = nodes[i]
        if op == "in":
            continue
        if op in _CMP:
            expr = f"{re(a(args[0]))} {_CMP[op]} {re(a(args[1]))}"
            lines.append(f"    const int t{i} = {expr};")
            continue
        if op == "and":
            lines.append(f"    const int t{i} = {a(args[0])} && {a(args[1])};")
            continue
        if op == "or":
            lines.append(f"    const int t{i} = {a(args[0])} || {a(args[1])};")
            continue
        if op == "not":
            lines.append(f"    const int t{i} = !{a(args[0])};")
            continue
        if op == "isfinite":
            lines.append(f"    const int t{i} = isfinite({re(a(args[0]))});")
            continue
        if op == "solve":
            n, k = extra
            A = ", ".join(a(x) for x in args[:n * n])
            B = ", ".join(a(x) for x in args[n * n:])
            lines.append(f"    {T} SA{i}[{n * n}] = {{{A}}};")
            lines.append(f"    {T} SB{i}[{n * k}] = {{{B}}};")
            lu = "cs_lu_solve_c" if complex_step else "cs_lu_solve"
            lines.append(f"    status |= {lu}({n}, {k}, SA{i}, SB{i});")
            solve_size[i] = (n, k)
            continue
        if op == "solved":
            lines.append(f"    const {T} t{i} = SB{args[0][1]}[{extra[0]}];")
            continue
        if op == "select":
            lines.append(f"    const {T} t{i} = {a(args[0])} ? {a(args[1])} : {a(args[2])};")
            continue
        if op == "neg":
            expr = f"-{a(args[0])}"
        elif op == "add":
            expr = f"{a(args[0])} + {a(args[1])}"
        elif op == "sub":
            expr = f"{a(args[0])} - {a(args[1])}"
        elif op == "mul":
            expr = f"{a(args[0])} * {a(args[1])}"
        elif op == "div":
            expr = f"{a(args[0])} / {a(args[1])}"
        elif op == "pow":
            base, ex = a(args[0]), args[1]
            if ex[0] == "c" and ex[1] == 0.5:
                expr = f"{fn['sqrt']}({base})"
            elif ex[0] == "c" and ex[1] == -1.0:
                expr = f"1.0 / {base}"
            elif ex[0] == "c" and ex[1] == 3.0:
                expr = f"{base} * {base} * {base}"
            else:
                expr = f"{'cpow' if complex_step else 'pow'}({base}, {a(ex)})"
        elif op == "atan2":
            if complex_step:
                raise ValueError("arctan2 has no complex-step form (numpy refuses it too)")
            expr = f"atan2({a(args[0])}, {a(args[1])})"
        elif op in ("fmin", "fmax"):
            if complex_step:
                c = "<" if op == "fmin" else ">"
                expr = f"(creal({a(args[0])}) {c} creal({a(args[1])}) ? {a(args[0])} : {a(args[1])})"
            else:
                expr = f"{op}({a(args[0])}, {a(args[1])})"
        elif op == "sign":
            expr = f"cs_csign({a(args[0])})" if complex_step else f"cs_sign({a(args[0])})"
        elif op == "abs":
            expr = f"({a(args[0])} * cs_csign({a(args[0])}))" if complex_step else f"fabs({a(args[0])})"
        elif op in fn:
            expr = f"{fn[op]}({a(args[0])})"
        else:
            raise ValueError(f"no C form for node {op}")
        lines.append(f"    const {T} t{i} = {expr};")
    for k, o in enumerate(outputs):
        if isinstance(o, Sym):
            val = a(("s", o.id))
        else:
            val = _const(o)
        lines.append(f"    out[{k}] = {val};")
    lines.append("    return status;\n}\n")
    return "\n".join(lines)


RK4 = r"""
/* nsteps classical RK4 steps of rhs with inputs u held; x updated in place.
   Returns 0, 1 (singular solve) or 2 (non-finite derivative or state); on a
   non-zero return x holds the state at the start of the failing step and
   *done the number of completed steps. */
int rk4(double t, double *x, const double *u, double dt, int nsteps, int *done)
{
    enum { N = NSTATES };
    double k1[N], k2[N], k3[N], k4[N], xt[N];
    for (int s = 0; s < nsteps; ++s) {
        double ts = t + s * dt;
        int st = rhs(x, u, ts, k1);
        for (int i = 0; i < N; ++i) { if (!isfinite(k1[i]) || !isfinite(x[i])) st |= 2; xt[i] = x[i] + 0.5 * dt * k1[i]; }
        st |= rhs(xt, u, ts + 0.5 * dt, k2);
        for (int i = 0; i < N; ++i) xt[i] = x[i] + 0.5 * dt * k2[i];
        st |= rhs(xt, u, ts + 0.5 * dt, k3);
        for (int i = 0; i < N; ++i) xt[i] = x[i] + dt * k3[i];
        st |= rhs(xt, u, ts + dt, k4);
        for (int i = 0; i < N; ++i) {
            xt[i] = x[i] + dt / 6 * (k1[i] + 2 * k2[i] + 2 * k3[i] + k4[i]);
            if (!isfinite(k4[i]) || !isfinite(xt[i])) st |= 2;
        }
        if (st) { *done = s; return st; }
        memcpy(x, xt, sizeof(xt));
    }
    *done = nsteps;
    return 0;
}

/* A whole run with inputs u held: nsteps RK4 steps from x, the state stored
   in traj (row-major, NSTATES per row) before step 0 and after every
   `every`-th step (row k = state after k*every steps), x updated in place.
   Returns as rk4; *done counts the completed steps. */
int rk4_traj(double t, double *x, const double *u, double dt, int nsteps, int every, double *traj, int *done)
{
    int rows = 0;
    memcpy(traj, x, sizeof(double) * NSTATES);
    rows = 1;
    for (int s = 0; s < nsteps; s += every) {
        int block = nsteps - s < every ? nsteps - s : every;
        int d = 0;
        int st = rk4(t + s * dt, x, u, dt, block, &d);
        if (st) { *done = s + d; return st; }
        if (block == every) { memcpy(traj + (size_t)rows * NSTATES, x, sizeof(double) * NSTATES); ++rows; }
    }
    *done = nsteps;
    return 0;
}

/* Complex-step Jacobian columns: for each of the m directions, perturb x (or
   u, for columns >= nx) by i*h and store Im(f)/h. */
int jac_cs(const double *x, const double *u, double t, double h, int nu, double *J)
{
    enum { N = NSTATES, NU = NINPUTS };
    cplx xc[N > 0 ? N : 1], uc[NU > 0 ? NU : 1], f[N > 0 ? N : 1];
    int st = 0;
    for (int i = 0; i < N; ++i) xc[i] = x[i];
    for (int i = 0; i < NU; ++i) uc[i] = u[i];
    for (int c = 0; c < N + nu; ++c) {
        if (c < N) xc[c] = x[c] + I * h; else uc[c - N] = u[c - N] + I * h;
        st |= rhs_c((const double *)xc, (const double *)uc, t, (double *)f);
        for (int r = 0; r < N; ++r) J[r * (N + nu) + c] = cimag(f[r]) / h;
        if (c < N) xc[c] = x[c]; else uc[c - N] = u[c - N];
    }
    return st;
}
"""


BATCH = r"""
/* An ensemble: nruns independent RK4 runs of nsteps steps from the rows of X
   (nruns x NSTATES, row-major; updated in place to each run's final state,
   or on failure to the state at the start of the failing step), each run's
   inputs held (row r of U, u_stride = NINPUTS; or one shared row,
   u_stride = 0).  The nsel state columns sel[] are
   - recorded in rec (nruns x rows x nsel, rows = nsteps / every + 1) before
     step 0 and after every `every`-th step (NAN after a failure; rec may be
     NULL),
   - tracked as peak |x| over every step in peak (nruns x nsel, may be NULL),
   - checked against the limits lim[] (|x| > lim stops the run with status 3
     after the step that passed it; lim may be NULL, INFINITY = none).
   status[r]: 0 ok, 1 singular solve, 2 non-finite, 3 limit; done[r]: steps
   completed.  Returns the number of runs with a non-zero status.  Each step
   is exactly rk4()'s, so a run equals the single-run stepper's.
   Time-varying inputs per run (a road profile of its own, say): the nr
   inputs rsel[] of step s of run r are R[(r * nsteps + s) * nr + j], held
   over that step (R may be NULL, nr = 0). */
int rk4_batch(int nruns, double t, double *X, const double *U, int u_stride, double dt, int nsteps, int every,
              int nsel, const int *sel, const double *lim, double *rec, double *peak, int *status, int *done,
              int nr, const int *rsel, const double *R)
{
    enum { N = NSTATES, NU = NINPUTS > 0 ? NINPUTS : 1 };
    int failed = 0;
    int rows = nsteps / every + 1;
    for (int r = 0; r < nruns; ++r) {
        double *x = X + (size_t)r * N;
        double u[NU];
        for (int i = 0; i < NU; ++i) u[i] = NINPUTS > 0 ? U[(size_t)r * u_stride + i] : 0.0;
        double *rr = rec ? rec + (size_t)r * rows * nsel : 0;
        double *pk = peak ? peak + (size_t)r * nsel : 0;
        int st = 0, s = 0, row = 0;
        for (int j = 0; j < nsel; ++j) {
            double v = x[sel[j]];
            if (rr) rr[j] = v;
            if (pk) pk[j] = fabs(v);
        }
        row = 1;
        for (s = 0; s < nsteps; ++s) {
            int d = 0;
            for (int j = 0; j < nr; ++j) u[rsel[j]] = R[((size_t)r * nsteps + s) * nr + j];
            st = rk4(t + s * dt, x, u, dt, 1, &d);
            if (st) break;
            for (int j = 0; j < nsel; ++j) {
                double a = fabs(x[sel[j]]);
                if (pk && a > pk[j]) pk[j] = a;
                if (lim && a > lim[j]) st = 3;
            }
            if (rr && (s + 1) % every == 0) {
                for (int j = 0; j < nsel; ++j) rr[(size_t)row * nsel + j] = x[sel[j]];
                ++row;
            }
            if (st) { ++s; break; }
        }
        if (rr)
            for (; row < rows; ++row)
                for (int j = 0; j < nsel; ++j) rr[(size_t)row * nsel + j] = NAN;
        status[r] = st;
        done[r] = s;
        failed += st != 0;
    }
    return failed;
}
"""


# ---------------------------------------------------------------------------
# SIMD across runs: the same graph on GCC vectors of VW states (one run per
# lane).  Every lane computes exactly what the scalar function computes (the
# same IEEE operations; libm calls and the LU per lane), so a lane equals the
# scalar kernel bit for bit; masks (-1/0 per lane) stand for the int booleans.

VEC_PRELUDE = r"""
#ifndef VW
#define VW 2
#endif
typedef double vd __attribute__((vector_size(8 * VW)));
typedef long vl __attribute__((vector_size(8 * VW)));   /* the element type of a double comparison (LP64) */
#define VC(c) (((vd){0}) + (c))
#define VM(c) ((c) ? ~((vl){0}) : ((vl){0}))
#define VSEL(m, a, b) ((vd)(((m) & (vl)(a)) | (~(m) & (vl)(b))))
#define VB2D(m) VSEL(m, VC(1.0), VC(0.0))
#define VLANE1(name, f) static inline vd name(vd a) { vd r; for (int l = 0; l < VW; ++l) r[l] = f(a[l]); return r; }
#define VLANE2(name, f) static inline vd name(vd a, vd b) { vd r; for (int l = 0; l < VW; ++l) r[l] = f(a[l], b[l]); return r; }
VLANE1(v_sin, sin) VLANE1(v_cos, cos) VLANE1(v_tan, tan) VLANE1(v_asin, asin) VLANE1(v_acos, acos)
VLANE1(v_atan, atan) VLANE1(v_sinh, sinh) VLANE1(v_cosh, cosh) VLANE1(v_tanh, tanh) VLANE1(v_sqrt, sqrt)
VLANE1(v_exp, exp) VLANE1(v_log, log) VLANE1(v_fabs, fabs) VLANE1(v_sign, cs_sign)
VLANE2(v_pow, pow) VLANE2(v_atan2, atan2) VLANE2(v_fmin, fmin) VLANE2(v_fmax, fmax)
static inline vl v_isfinite(vd a) { vl r; for (int l = 0; l < VW; ++l) r[l] = isfinite(a[l]) ? -1 : 0; return r; }
"""

_V_FN = {k: "v_" + v for k, v in _C_REAL.items()}


def emit_function_vec(graph, name, outputs):
    """C text of ``int name(const vd *x, const vd *u, vd t, vd *out)``: the
    graph on VW lanes; returns a bit mask of the lanes whose solve met a zero
    pivot."""
    from cycle_sim.model.codegen.tracer import Sym

    roots = [o.id for o in outputs if isinstance(o, Sym)]
    need = sorted(needed_nodes(graph, roots))
    nodes = graph.nodes
    boolean = set()
    lines = [f"int {name}(const vd *x, const vd *u, vd t, vd *out)\n{{", "    int status = 0;"]

    def num(arg):
        if arg[0] == "c":
            return f"VC({_const(arg[1])})"
        i = arg[1]
        if nodes[i][0] == "in":
            nm, k = nodes[i][2]
            return "t" if nm == "t" else f"{nm}[{k}]"
        return f"VB2D(t{i})" if i in boolean else f"t{i}"

    def mask(arg):
        if arg[0] == "c":
            return f"VM({_const(arg[1])} != 0.0)"
        i = arg[1]
        if i in boolean:
            return f"t{i}"
        return f"(({num(arg)}) != VC(0.0))"

    for i in need:
        op, args, extra = nodes[i]
        if op == "in":
            continue
        if op in _CMP:
            lines.append(f"    const vl t{i} = {num(args[0])} {_CMP[op]} {num(args[1])};")
            boolean.add(i)
            continue
        if op in ("and", "or"):
            c = "&" if op == "and" else "|"
            lines.append(f"    const vl t{i} = {mask(args[0])} {c} {mask(args[1])};")
            boolean.add(i)
            continue
        if op == "not":
            lines.append(f"    const vl t{i} = ~{mask(args[0])};")
            boolean.add(i)
            continue
        if op == "isfinite":
            lines.append(f"    const vl t{i} = v_isfinite({num(args[0])});")
            boolean.add(i)
            continue
        if op == "solve":
            n, k = extra
            lines.append(f"    double SA{i}[VW][{n * n}], SB{i}[VW][{n * k}];")
            lines.append("    for (int l = 0; l < VW; ++l) {")
            for j, x in enumerate(args[:n * n]):
                lines.append(f"        SA{i}[l][{j}] = {_const(x[1]) if x[0] == 'c' else num(x) + '[l]'};")
            for j, x in enumerate(args[n * n:]):
                lines.append(f"        SB{i}[l][{j}] = {_const(x[1]) if x[0] == 'c' else num(x) + '[l]'};")
            lines.append(f"        status |= cs_lu_solve({n}, {k}, SA{i}[l], SB{i}[l]) << l;")
            lines.append("    }")
            continue
        if op == "solved":
            lines.append(f"    vd t{i}; for (int l = 0; l < VW; ++l) t{i}[l] = SB{args[0][1]}[l][{extra[0]}];")
            continue
        if op == "select":
            lines.append(f"    const vd t{i} = VSEL({mask(args[0])}, {num(args[1])}, {num(args[2])});")
            continue
        a = [num(x) for x in args]
        if op == "neg":
            expr = f"-{a[0]}"
        elif op in ("add", "sub", "mul", "div"):
            expr = f"{a[0]} {'+-*/'[('add', 'sub', 'mul', 'div').index(op)]} {a[1]}"
        elif op == "pow":
            ex = args[1]
            if ex[0] == "c" and ex[1] == 0.5:
                expr = f"v_sqrt({a[0]})"
            elif ex[0] == "c" and ex[1] == -1.0:
                expr = f"VC(1.0) / {a[0]}"
            elif ex[0] == "c" and ex[1] == 3.0:
                expr = f"{a[0]} * {a[0]} * {a[0]}"
            else:
                expr = f"v_pow({a[0]}, {a[1]})"
        elif op == "atan2":
            expr = f"v_atan2({a[0]}, {a[1]})"
        elif op in ("fmin", "fmax"):
            expr = f"v_{op}({a[0]}, {a[1]})"
        elif op == "sign":
            expr = f"v_sign({a[0]})"
        elif op == "abs":
            expr = f"v_fabs({a[0]})"
        elif op in _V_FN:
            expr = f"{_V_FN[op]}({a[0]})"
        else:
            raise ValueError(f"no C form for node {op}")
        lines.append(f"    const vd t{i} = {expr};")
    for k, o in enumerate(outputs):
        val = num(("s", o.id)) if isinstance(o, Sym) else f"VC({_const(o)})"
        lines.append(f"    out[{k}] = {val};")
    lines.append("    return status;\n}\n")
    return "\n".join(lines)


BATCH_VEC = r"""
/* rk4_batch on VW runs at a time (rhs_v: one run per lane), the same
   arguments and results: each lane's step is rk4()'s, bit for bit.  A lane
   that fails or passes a limit is frozen (its state no longer updated) while
   the others go on; the last group is padded with copies of its last run. */
int rk4_batch_v(int nruns, double t, double *X, const double *U, int u_stride, double dt, int nsteps, int every,
                int nsel, const int *sel, const double *lim, double *rec, double *peak, int *status, int *done,
                int nr, const int *rsel, const double *R)
{
    enum { N = NSTATES, NU = NINPUTS > 0 ? NINPUTS : 1 };
    int failed = 0;
    int rows = nsteps / every + 1;
    for (int r0 = 0; r0 < nruns; r0 += VW) {
        int lr[VW];
        vd x[N], xt[N], k1[N], k2[N], k3[N], k4[N], u[NU];
        int st[VW], dn[VW], live[VW], row = 1;
        for (int l = 0; l < VW; ++l) {
            lr[l] = r0 + l < nruns ? r0 + l : nruns - 1;
            st[l] = 0; dn[l] = 0; live[l] = r0 + l < nruns;
            for (int i = 0; i < N; ++i) x[i][l] = X[(size_t)lr[l] * N + i];
            for (int i = 0; i < NU; ++i) u[i][l] = NINPUTS > 0 ? U[(size_t)lr[l] * u_stride + i] : 0.0;
            if (live[l]) {
                double *rr = rec ? rec + (size_t)lr[l] * rows * nsel : 0;
                for (int j = 0; j < nsel; ++j) {
                    double v = x[sel[j]][l];
                    if (rr) rr[j] = v;
                    if (peak) peak[(size_t)lr[l] * nsel + j] = fabs(v);
                }
            }
        }
        int active = 0;
        for (int l = 0; l < VW; ++l) active += live[l];
        const vd h = VC(dt), hh = VC(0.5 * dt), h6 = VC(dt / 6);
        for (int s = 0; s < nsteps && active; ++s) {
            double ts = t + s * dt;
            for (int l = 0; l < VW; ++l)
                for (int j = 0; j < nr; ++j) u[rsel[j]][l] = R[((size_t)lr[l] * nsteps + s) * nr + j];
            int sm = rhs_v(x, u, VC(ts), k1);
            for (int i = 0; i < N; ++i) xt[i] = x[i] + hh * k1[i];
            sm |= rhs_v(xt, u, VC(ts + 0.5 * dt), k2);
            for (int i = 0; i < N; ++i) xt[i] = x[i] + hh * k2[i];
            sm |= rhs_v(xt, u, VC(ts + 0.5 * dt), k3);
            for (int i = 0; i < N; ++i) xt[i] = x[i] + h * k3[i];
            sm |= rhs_v(xt, u, VC(ts + dt), k4);
            for (int i = 0; i < N; ++i) xt[i] = x[i] + h6 * (k1[i] + VC(2.0) * k2[i] + VC(2.0) * k3[i] + k4[i]);
            for (int l = 0; l < VW; ++l) {
                if (!live[l]) continue;
                int e = (sm >> l) & 1;
                for (int i = 0; i < N; ++i)
                    if (!isfinite(k1[i][l]) || !isfinite(x[i][l]) || !isfinite(k4[i][l]) || !isfinite(xt[i][l])) e |= 2;
                if (e) { st[l] = e; dn[l] = s; live[l] = 0; --active; continue; }
                for (int i = 0; i < N; ++i) x[i][l] = xt[i][l];
                dn[l] = s + 1;
                double *pk = peak ? peak + (size_t)lr[l] * nsel : 0;
                for (int j = 0; j < nsel; ++j) {
                    double a = fabs(x[sel[j]][l]);
                    if (pk && a > pk[j]) pk[j] = a;
                    if (lim && a > lim[j]) e = 3;
                }
                if (rec && (s + 1) % every == 0) {
                    double *rr = rec + (size_t)lr[l] * rows * nsel + (size_t)((s + 1) / every) * nsel;
                    for (int j = 0; j < nsel; ++j) rr[j] = x[sel[j]][l];
                }
                if (e) { st[l] = e; live[l] = 0; --active; }
            }
            (void)row;
        }
        for (int l = 0; l < VW && r0 + l < nruns; ++l) {
            int r = r0 + l;
            for (int i = 0; i < N; ++i) X[(size_t)r * N + i] = x[i][l];
            if (rec)
                for (int q = dn[r - r0] / every + 1; q < rows; ++q)
                    for (int j = 0; j < nsel; ++j) rec[(size_t)r * rows * nsel + (size_t)q * nsel + j] = NAN;
            status[r] = st[l];
            done[r] = dn[l];
            failed += st[l] != 0;
        }
    }
    return failed;
}
"""


# Inputs as data (issue 19): a whole run with one input row per RK4 step
# (zero-order hold, as the Python loop holds them), and the outputs of many
# rows in one call.  Additive: the functions above are unchanged.
RK4_ROWS = r"""
/* nsteps RK4 steps from x, step s holding the inputs U[s] (row-major,
   NINPUTS per row); traj gets the state before step 0 and after every step
   (nsteps + 1 rows); x updated in place.  Returns as rk4 (on a failure
   traj holds done + 1 rows, x the state before the failing step). */
int rk4_rows(double t, double *x, const double *U, double dt, int nsteps, double *traj, int *done)
{
    memcpy(traj, x, sizeof(double) * NSTATES);
    for (int s = 0; s < nsteps; ++s) {
        int d = 0;
        int st = rk4(t + s * dt, x, U + (size_t)s * NINPUTS, dt, 1, &d);
        if (st) { *done = s; return st; }
        memcpy(traj + (size_t)(s + 1) * NSTATES, x, sizeof(double) * NSTATES);
    }
    *done = nsteps;
    return 0;
}
"""

OUTS_ROWS = r"""
/* The output vector at n rows (X: NSTATES, U: NINPUTS, Y: NOUTPUTS per row). */
int outs_rows(const double *X, const double *U, const double *T, int n, double *Y)
{
    int st = 0;
    for (int i = 0; i < n; ++i)
        st |= outs(X + (size_t)i * NSTATES, U + (size_t)i * NINPUTS, T[i], Y + (size_t)i * NOUTPUTS);
    return st;
}
"""

PARTS = ("rhs", "outs", "cs")


def emit_part(part, graph, n_states, n_inputs, xdot, outs):
    """C file of one separately compiled part: ``rhs`` (dx/dt and the RK4
    stepper), ``outs`` (output vector), ``cs`` (complex-step twin and the
    batched Jacobian) or ``batch`` (``rhs`` plus ``rk4_batch``, the ensemble
    stepper)."""
    head = [f"/* generated by cycle_sim.model.codegen (version {GENERATOR_VERSION}); do not edit */",
            PRELUDE, f"#define NSTATES {n_states}", f"#define NINPUTS {n_inputs}"]
    rk4, jac = RK4.split("/* Complex-step")
    if part == "rhs":
        body = [emit_function(graph, "rhs", xdot), rk4, RK4_ROWS]
    elif part == "batch":
        # its own library, so that the rhs part (and the FMU sources built
        # from it) stay as they were: dx/dt, the RK4 steppers and rk4_batch
        body = [emit_function(graph, "rhs", xdot), rk4, BATCH, VEC_PRELUDE, emit_function_vec(graph, "rhs_v", xdot),
                BATCH_VEC]
    elif part in ("outs", "poses"):
        body = [emit_function(graph, part, outs)]
        if part == "outs":
            body += [f"#define NOUTPUTS {len(outs)}", OUTS_ROWS]
    elif part == "cs":
        body = [emit_function(graph, "rhs_c", xdot, complex_step=True), "/* Complex-step" + jac]
    else:
        raise ValueError(part)
    return "\n".join(head + body)
