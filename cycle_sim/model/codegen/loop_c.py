"""C of the whole-run lockstep loop (part "loop", issue 19): the thesis
controllers of ``cycle_sim.world.controllers`` (speed PI with its ramp and
brake split, lean PID, the open-loop excitations), the closed-form roads of
``cycle_sim.world.road`` at the contact points (the path coordinate as
``RoadSurface.coordinates`` tracks it) and RK4, one exchange after the other
in one C call.  A hand-written template (kept here as a Python string, so the
kernel cache key, which hashes cycle_sim/model/**/*.py, covers it); the part
adds the generated ``rhs``/``rk4`` and ``contacts`` (the contact points of
the traced ``poses`` part) in front of it.

Every formula repeats the Python's operations in the Python's order (and the
template is compiled without fused multiply-adds), so the commands and road
heights equal the Python loop's to rounding (tests/test_compiled_loop.py).
``P`` (doubles), ``IP`` (ints; ``I`` is complex.h's imaginary unit) and ``M`` (the controller and road memory
carried from one call to the next) are laid out by the names below, which
``cycle_sim.run.offline`` fills.
"""
from __future__ import annotations

P_NAMES = ("sp_on", "v0", "acc", "ramp_start", "v_ref_min", "s_kp", "s_ki", "split", "s_ff", "s_max",
           "ln_on", "roll_ref", "l_kp", "l_ki", "l_kd", "l_ff", "l_max",
           "ex_kind", "ex_amp", "ex_start", "ex_dur", "ex_f0", "ex_f1", "ex_base",
           "road_kind", "r_start", "r_amp", "r_wavelength", "r_height", "r_length", "r_tan", "r_coord_x",
           "sgn_speed", "sgn_roll", "sgn_rate")
I_NAMES = ("nw", "nc", "i_speed", "i_roll", "i_rate", "c_rear", "c_front", "c_steer", "c_ex")
# then IP: the input slot of command c at IP[I_COUNT + c], the road input of wheel w at IP[I_COUNT + nc + w]
# (-1 = none); P: the topic-to-model sign of command c at P[P_COUNT + c]
M_NAMES = ("s_int", "l_int", "t_last", "have_t", "road_init")   # then s[w], x[w], y[w]
EXCITATION_KINDS = ("none", "pulse", "step", "sine", "chirp")
ROAD_KINDS = ("flat", "incline", "sine", "bump", "step")

_enum = lambda prefix, names: "enum { " + ", ".join(f"{prefix}{n.upper()}" for n in names) + \
    f", {prefix}COUNT }};"

LOOP = ("\n#pragma GCC push_options\n#pragma GCC optimize (\"fp-contract=off\")\n"
        + _enum("P_", P_NAMES) + "\n" + _enum("I_", I_NAMES) + "\n" + _enum("M_", M_NAMES) + "\n" + r"""
#define NWMAX 8
/* Python's max(a, b) and min(a, b) on floats: the first unless the second is larger (smaller) */
static inline double py_max(double a, double b) { return b > a ? b : a; }
static inline double py_min(double a, double b) { return b < a ? b : a; }
static inline double py_clip(double v, double lim) { return py_max(-lim, py_min(lim, v)); }

static double road_height(const double *P, double s)
{
    int kind = (int)P[P_ROAD_KIND];
    double s0 = P[P_R_START];
    if (kind == 1) return s >= s0 ? (s - s0) * P[P_R_TAN] : 0.0;                      /* incline */
    if (kind == 2) return s >= s0 ? P[P_R_AMP] * sin(2 * M_PI * (s - s0) / P[P_R_WAVELENGTH]) : 0.0;
    if (kind == 3) {                                                                  /* bump */
        double L = P[P_R_LENGTH];
        int inside = (s >= s0) && (s <= s0 + L);
        double ph = 2 * M_PI * (s - s0) / L;
        return inside ? 0.5 * P[P_R_HEIGHT] * (1 - cos(ph)) : 0.0;
    }
    if (kind == 4) {                                                                  /* step */
        double L = P[P_R_LENGTH];
        if (L <= 0) return s >= s0 ? P[P_R_HEIGHT] : 0.0;
        double r = (s - s0) / L;
        r = r < 0.0 ? 0.0 : (r > 1.0 ? 1.0 : r);
        return P[P_R_HEIGHT] * r;
    }
    return 0.0;
}

static double excitation(const double *P, double t)
{
    int kind = (int)P[P_EX_KIND];
    double tau = t - P[P_EX_START], a = P[P_EX_AMP], dur = P[P_EX_DUR];
    if (kind == 0 || tau < 0) return 0.0;
    if (kind == 1) return tau < dur ? a : 0.0;
    if (kind == 2) return a;
    if (kind == 3) {
        if (dur > 0 && tau >= dur) return 0.0;
        return a * sin(2 * M_PI * P[P_EX_F0] * tau);
    }
    if (tau >= dur) return 0.0;
    double rate = (P[P_EX_F1] - P[P_EX_F0]) / dur;
    return a * sin(2 * M_PI * (P[P_EX_F0] * tau + 0.5 * rate * tau * tau));
}

/* The commands (topic signs) of Controller.command at t for the state x: cmd[nc]. */
static void command(const double *P, const int *IP, double *M, double t, const double *x, double *cmd)
{
    double dt = M[M_HAVE_T] ? t - M[M_T_LAST] : 0.0;
    M[M_T_LAST] = t; M[M_HAVE_T] = 1.0;
    if (P[P_SP_ON] != 0.0) {
        double speed = P[P_SGN_SPEED] * x[IP[I_I_SPEED]];
        double ramp = P[P_V0] + P[P_ACC] * py_max(0.0, t - P[P_RAMP_START]);
        double ref = P[P_ACC] < 0 ? py_max(P[P_V_REF_MIN], ramp) : ramp;
        double error = ref - speed;
        double kp = P[P_S_KP], ki = P[P_S_KI], ff = P[P_S_FF], lim = P[P_S_MAX];
        double unclipped = ff + kp * error + M[M_S_INT] + ki * error * dt;
        if (fabs(unclipped) < lim || (unclipped > 0) != (error > 0)) M[M_S_INT] += ki * error * dt;
        double drive = py_clip(ff + kp * error + M[M_S_INT], lim);
        cmd[IP[I_C_REAR]] = py_max(drive, drive * (1.0 - P[P_SPLIT]));
        cmd[IP[I_C_FRONT]] = py_min(0.0, drive * P[P_SPLIT]);
    }
    if (P[P_LN_ON] != 0.0) {
        double roll = P[P_SGN_ROLL] * x[IP[I_I_ROLL]], rate = P[P_SGN_RATE] * x[IP[I_I_RATE]];
        double error = P[P_ROLL_REF] - roll;
        double kp = P[P_L_KP], ki = P[P_L_KI], kd = P[P_L_KD], ff = P[P_L_FF], lim = P[P_L_MAX];
        double raw = ff + kp * error + M[M_L_INT] + ki * error * dt - kd * rate;
        if (fabs(raw) < lim || (raw > 0) != (error > 0)) M[M_L_INT] += ki * error * dt;
        cmd[IP[I_C_STEER]] = py_clip(ff + kp * error + M[M_L_INT] - kd * rate, lim);
    }
    if ((int)P[P_EX_KIND] != 0) {
        int c = IP[I_C_EX];
        /* the base: the controller's own command of that input, else the initial input */
        int own = (P[P_SP_ON] != 0.0 && (c == IP[I_C_REAR] || c == IP[I_C_FRONT]))
                  || (P[P_LN_ON] != 0.0 && c == IP[I_C_STEER]);
        cmd[c] = (own ? cmd[c] : P[P_EX_BASE]) + excitation(P, t);
    }
}

/* Exchanges k0 .. k0 + n - 1 of a run whose last exchange is `last`: per
   exchange the state (X), the contact points at (x_k, u_prev) and the road
   heights there (RD), the commands (CMD), the inputs (U), then (unless
   k == last) RK4 over `substeps` steps of h with the inputs held.  x and
   u_prev are updated in place, M carries the controller and road memory.
   *rows = exchanges recorded; returns 0, or rk4's status (1 singular, 2
   non-finite) of the failing exchange (*rows - 1) with *done its completed
   steps. */
int loop_run(const double *P, const int *IP, double *M, double *x, double *u_prev, const double *u0,
             long long k0, int n, long long last, long long exchange_ns, double h, int substeps,
             double *X, double *U, double *CMD, double *RD, int *rows, int *done)
{
    enum { N = NSTATES, NU = NINPUTS > 0 ? NINPUTS : 1 };
    const int nw = IP[I_NW], nc = IP[I_NC];
    const int *slot = IP + I_COUNT, *road_slot = IP + I_COUNT + nc;
    const double *sgn = P + P_COUNT;
    double *S = M + M_COUNT, *LX = S + nw, *LY = LX + nw;
    double pts[2 * NWMAX], hts[NWMAX], cmd[16];
    int flat = (int)P[P_ROAD_KIND] == 0;
    *rows = 0; *done = 0;
    for (int j = 0; j < n; ++j) {
        long long k = k0 + j;
        double t = (double)(k * exchange_ns) / 1e9;
        double *u = U + (size_t)j * NINPUTS;
        memcpy(X + (size_t)j * N, x, sizeof(double) * N);
        if (flat) {
            for (int w = 0; w < nw; ++w) hts[w] = 0.0;
        } else {
            contacts(x, u_prev, t, pts);
            for (int w = 0; w < nw; ++w) {
                double px = pts[2 * w], py = -pts[2 * w + 1];     /* REP-103: C = diag(1, -1, -1) */
                double s;
                if (P[P_R_COORD_X] != 0.0) s = px;
                else {
                    s = M[M_ROAD_INIT] != 0.0 ? S[w] + hypot(px - LX[w], py - LY[w]) : px;
                    S[w] = s; LX[w] = px; LY[w] = py;
                }
                hts[w] = road_height(P, s);
            }
            M[M_ROAD_INIT] = 1.0;
        }
        memcpy(RD + (size_t)j * nw, hts, sizeof(double) * nw);
        memcpy(u, u0, sizeof(double) * NINPUTS);
        if (nc) {
            command(P, IP, M, t, x, cmd);
            for (int c = 0; c < nc; ++c) {
                CMD[(size_t)j * nc + c] = cmd[c];
                u[slot[c]] = cmd[c] * sgn[c];
            }
        }
        for (int w = 0; w < nw; ++w) if (road_slot[w] >= 0) u[road_slot[w]] = hts[w];
        memcpy(u_prev, u, sizeof(double) * NINPUTS);
        *rows = j + 1;
        if (k == last) return 0;
        int st = rk4(t, x, u, h, substeps, done);
        if (st) return st;
    }
    return 0;
}
#pragma GCC pop_options
""")
