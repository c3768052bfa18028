/* lce_scene.h: the lce-fem scene ("key = value" file), shared by the drivers that read or write
   scenes (lce-fem runs them, lce-cell writes and checks them, lce-frames reads their meshes).
   ONE key table (name, field, type, default, range, one-line doc) drives parsing, defaults, range
   checks and -h; keys that depend on each other are checked once, after parsing, in
   scene_resolve(); a key that would have no effect is an error. Include after lce.h and
   lce_cli.h in a driver (static functions: each driver has its own copy). */
#ifndef LCE_SCENE_H
#define LCE_SCENE_H
#include <stddef.h>
#if defined(__GNUC__) || defined(__clang__)
#define SCENE_MAYBE_UNUSED __attribute__((unused)) /* not every driver needs every helper */
#else
#define SCENE_MAYBE_UNUSED
#endif

/* ==== the scene ================================================================================ */
enum { RAMP_NONE = 0, RAMP_LAMBDA_S, RAMP_F };
enum { SOLVER_AUTO = -1 };
#define PATH_MAX_SCENE 1024
#define MAX_STAGES 100000      /* loading + unloading stages */
#define MAX_NODES 20000000.0   /* nx ny nz (about 2 GB of mesh and solver state) */

typedef struct scene {
    double L[3];
    int n[3];
    int top, split, volumetric;
    double vol_element, contact;
    int law;
    double mu, bulk, lambda_s, alpha, f, n0[3];
    char table[PATH_MAX_SCENE];
    int ramp;
    double ramp_from, ramp_to, ramp_step;
    int unload;
    double unload_to;
    int solver;                  /* SOLVER_AUTO or an lce_fem_method */
    int precond;                 /* static solver: PRECOND_FOURIER, PRECOND_TANGENT (the exact tangent,
                                    lce.h 8.3b), PRECOND_AUTO (the tangent where a crease is) */
    int tangent_modes;           /* with the tangent in 3D: y-Fourier modes q < N in it (0: all) */
    int fourier;                 /* static solver's Fourier blocks: 0 the analytic model, 1 measured */
    int fourier_every;           /* measured blocks: taken at every N-th stage's material, kept between */
    int presolve;                /* 1: each stage solved first on the slab one cell thick in y (two on mirrored) */
    double rho, dt_factor, damping, ftol, ketol, etol;
    long etol_window;
    long max_steps;
    double fire_dtmax;
    double noise;
    int noise_each_stage;        /* 0 only at the start, 1 every loading stage, 2 every loading stage that starts flat */
    int stability;               /* 1: the lowest stiffness eigenvalue after each stage */
    double saddle_escape;        /* push along an unstable mode [units of hz] (0 = report only) */
    char wave[PATH_MAX_SCENE];   /* "A i1 j1 [i2 j2 ...]" as given; parsed into: */
    double wave_amp;             /*   amplitude [units of Lz] */
    int wave_ij[8], nwave;       /*   up to 4 integer wave vectors (i, j) of the box */
    unsigned long long seed;
    char start[PATH_MAX_SCENE];
    char out[PATH_MAX_SCENE];
    int vtk, height, svg, log, summary, checkpoint;
    double checkpoint_every;
    long log_every;
    int threads, progress;
    double pattern_threshold, director_far;
    long stop_after;
    long frame_every;            /* steps between height-map frames (0 = none) */
    double frame_range;          /* colour range +-frame_range of the frames [units of t] */
    int line[80];                /* line of each key in the file, 0 = not given */
    const char *name;            /* the scene file's name (messages) */
} scene_t;

enum { T_DBL, T_INT, T_LONG, T_U64, T_BOOL, T_ENUM, T_STR, T_VEC3, T_TEXT }; /* T_TEXT: words, checked in scene_resolve */
enum { OPEN_LO = 1, OPEN_HI = 2 };   /* range ends that are excluded */
typedef struct choice { const char *name; int value; } choice_t;
typedef struct key {
    const char *name;
    size_t off;
    int type;
    const char *def;             /* default, written as in a scene; NULL: see defdoc */
    const char *defdoc;          /* -h's default when def is NULL: "(required)" or how it is derived */
    double min, max;
    int open;
    const choice_t *choices;     /* T_ENUM: the values; T_DBL: words that stand for a number */
    const char *doc;
} key_t;

static const choice_t ch_top[] = {{"free", 0}, {"clamped", 1}, {NULL, 0}};
static const choice_t ch_split[] = {{"mirrored", LCE_FEM_SPLIT_MIRRORED}, {"kuhn", LCE_FEM_SPLIT_KUHN}, {NULL, 0}};
static const choice_t ch_vol[] = {{"nodal", LCE_FEM_VOL_NODAL}, {"element", LCE_FEM_VOL_ELEMENT}, {NULL, 0}};
static const choice_t ch_law[] = {{"nh", LCE_LAW_NH}, {"nh-spont", LCE_LAW_NH_SPONT}, {"ideal", LCE_LAW_IDEAL},
                                  {"ni", LCE_LAW_NI}, {"r1", LCE_LAW_R1}, {"r2", LCE_LAW_R2}, {NULL, 0}};
static const choice_t ch_ramp[] = {{"none", RAMP_NONE}, {"lambda_s", RAMP_LAMBDA_S}, {"f", RAMP_F}, {NULL, 0}};
/* solvers by name: a new lce_fem_method is one line here */
static const choice_t ch_solver[] = {{"auto", SOLVER_AUTO}, {"damped", LCE_FEM_DAMPED}, {"fire", LCE_FEM_FIRE},
                                     {"static", LCE_FEM_STATIC}, {NULL, 0}};
enum { PRECOND_FOURIER = 0, PRECOND_TANGENT = 1, PRECOND_AUTO = 2 };
static const choice_t ch_precond[] = {{"fourier", PRECOND_FOURIER}, {"tangent", PRECOND_TANGENT}, {"auto", PRECOND_AUTO}, {NULL, 0}};
static const choice_t ch_fourier[] = {{"model", 0}, {"measured", 1}, {NULL, 0}};
static const choice_t ch_noise_each[] = {{"0", 0}, {"1", 1}, {"flat", 2}, {NULL, 0}};
static const choice_t ch_presolve[] = {{"none", 0}, {"y-mean", 1}, {NULL, 0}};
static const choice_t ch_vtk[] = {{"none", 0}, {"final", 1}, {"stages", 2}, {NULL, 0}};
static const choice_t ch_auto[] = {{"auto", -1}, {NULL, 0}};
static const choice_t ch_start[] = {{"reference", 0}, {NULL, 0}};

/* ranges keep every derived number (energies ~ mu L^3, forces squared ~ mu^2 h^4, Ls^-2) far
   inside double precision; the stages also stop on a non-finite residual */
#define BIG 1e100
#define LMIN 1e-30
#define LMAX 1e30
#define LS_MIN 1e-3
#define LS_MAX 1e3
#define K(name, field, type, def, defdoc, lo, hi, open, ch, doc) \
    {name, offsetof(scene_t, field), type, def, defdoc, lo, hi, open, ch, doc}
static const key_t keys[] = {
    K("Lx", L[0], T_DBL, NULL, "(required)", LMIN, LMAX, 0, NULL, "slab length along x (periodic) [length]"),
    K("Ly", L[1], T_DBL, NULL, "(required)", LMIN, LMAX, 0, NULL, "slab length along y (periodic) [length]"),
    K("Lz", L[2], T_DBL, NULL, "(required)", LMIN, LMAX, 0, NULL, "slab thickness; the reference slab is -Lz < z < 0"),
    K("nx", n[0], T_INT, NULL, "(required)", 1, 100000, 0, NULL, "nodes along x per period"),
    K("ny", n[1], T_INT, NULL, "(required)", 1, 100000, 0, NULL, "nodes along y per period (1 = plane strain in x-z)"),
    K("nz", n[2], T_INT, NULL, "(required)", 2, 100000, 0, NULL, "nodes through the thickness (the paper needs >= 30)"),
    K("top", top, T_ENUM, "free", NULL, 0, 0, 0, ch_top, "top face z = 0 (the bottom z = -Lz is always clamped)"),
    K("split", split, T_ENUM, "mirrored", NULL, 0, 0, 0, ch_split, "tet split: mirrored (alternating Kuhn, no +-theta bias) or kuhn (biased)"),
    K("volumetric", volumetric, T_ENUM, "nodal", NULL, 0, 0, 0, ch_vol, "bulk term on nodal-averaged J (no locking) or per element (locks)"),
    K("vol_element", vol_element, T_DBL, "0", NULL, 0, 1, 0, NULL, "nodal: fraction beta of B/2 (J-1)^2 per element (0.02 makes relaxed-law solves well posed)"),
    K("contact", contact, T_DBL, "0", NULL, 0, 1000, 0, NULL, "self-contact of the free top surface: penalty factor kappa (0 = none; 0.5 keeps the step stable)"),
    K("law", law, T_ENUM, NULL, "(required)", 0, 0, 0, ch_law, "energy; r1, r2 are relaxed W_NI from a table (lce-relax)"),
    K("mu", mu, T_DBL, "1", NULL, LMIN, LMAX, 0, NULL, "shear modulus [stress]"),
    K("bulk", bulk, T_DBL, NULL, "100 mu", LMIN, LMAX, 0, NULL, "bulk modulus B of the wrapper W(F J^-1/3) + B/2 (J-1)^2 [stress]"),
    K("lambda_s", lambda_s, T_DBL, "1", NULL, LS_MIN, LS_MAX, 0, NULL, "spontaneous elongation (nh-spont, ideal, ni; r1/r2: must equal the table's)"),
    K("alpha", alpha, T_DBL, "0.05", NULL, 0, LS_MAX, 0, NULL, "non-ideality of W_NI (ni; r1/r2: must equal the table's)"),
    K("f", f, T_DBL, "1", NULL, 0, 1, 0, NULL, "mixture f W_LCE + (1-f) W_NH (ideal, ni, r1, r2)"),
    K("n0", n0, T_VEC3, "1 0 0", NULL, 0, 0, 0, NULL, "imprinted director (three numbers, normalised)"),
    K("table", table, T_STR, NULL, "(required for r1, r2)", 0, 0, 0, NULL, "relaxed-law table file (r1, r2 only)"),
    K("ramp", ramp, T_ENUM, "none", NULL, 0, 0, 0, ch_ramp, "quasi-static protocol: the parameter ramped over equilibrated stages"),
    K("ramp_from", ramp_from, T_DBL, NULL, "lambda_s|f, else 1|0", 0, LS_MAX, 0, NULL, "first value of the ramped parameter"),
    K("ramp_to", ramp_to, T_DBL, NULL, "(required with ramp)", 0, LS_MAX, 0, NULL, "last loading value"),
    K("ramp_step", ramp_step, T_DBL, NULL, "|to - from|/10", 0, BIG, OPEN_LO, NULL, "increment between equilibrated stages"),
    K("unload", unload, T_BOOL, "0", NULL, 0, 1, 0, NULL, "1: after reaching ramp_to, ramp back to unload_to"),
    K("unload_to", unload_to, T_DBL, NULL, "ramp_from", 0, LS_MAX, 0, NULL, "last unloading value (with unload = 1)"),
    K("solver", solver, T_ENUM, "auto", NULL, 0, 0, 0, ch_solver, "auto: static (L-BFGS on the energy) while the surface is flat, damped (the paper's) once patterned; static throughout with contact or precond = tangent or auto"),
    K("rho", rho, T_DBL, "1", NULL, LMIN, LMAX, 0, NULL, "density [mass/length^3] (sets the time scale only)"),
    K("dt_factor", dt_factor, T_DBL, "0.5", NULL, 0, 1, OPEN_LO, NULL, "c in dt = c h sqrt(rho/(B + 4 mu_eff/3))"),
    K("damping", damping, T_DBL, "auto", NULL, 0, BIG, 0, ch_auto, "gamma [1/time] of damped dynamics; auto = 2 omega_1 (critical, slowest mode)"),
    K("ftol", ftol, T_DBL, "1e-6", NULL, 0, 1, OPEN_LO, NULL, "converged when max nodal force / (mu hbar^2) < ftol (1e-8 near an instability)"),
    K("ketol", ketol, T_DBL, "1e-14", NULL, 0, 1, OPEN_LO, NULL, "... and kinetic energy / (mu V) < ketol"),
    K("precond", precond, T_ENUM, "fourier", NULL, 0, 0, 0, ch_precond, "static solver: fourier (the flat slab's stiffness), tangent (the exact tangent, in 3D on the y-invariant fields and Fourier on the rest; rebuilt when the state moves; not with contact; solver = auto then stays static) or auto (static throughout: tangent on a stage that starts patterned, fourier on one that starts flat and the tangent after its first 1000 evaluations)"),
    K("tangent_modes", tangent_modes, T_INT, "1", NULL, 0, 100000, 0, NULL, "with precond = tangent in 3D: the tangent on the y-Fourier modes q < N (1: the y-invariant fields, Fourier on the rest; 0: all ny/2 + 1 modes): more modes, fewer evaluations, each costlier (lce.h 8.3b)"),
    K("fourier", fourier, T_ENUM, "model", NULL, 0, 0, 0, ch_fourier, "static solver: the Fourier preconditioner's blocks from the analytic model of the flat slab (model) or from its stiffness stencil measured by force differences (measured: exact on split = kuhn, the mean over node parities on mirrored; 16 or 61 evaluations per stage, or per fourier_every stages, counted; lce.h 8.3b)"),
    K("fourier_every", fourier_every, T_INT, "1", NULL, 1, 100000, 0, NULL, "with fourier = measured: the blocks measured at the material of stages 1, N + 1, 2 N + 1, ... and kept for the stages between (a preconditioner of a nearby lambda_s or f: the same equilibria, fewer evaluations; docs/VALIDATION.md); 1: at every stage. Within a stage the blocks are measured once"),
    K("presolve", presolve, T_ENUM, "none", NULL, 0, 0, 0, ch_presolve, "y-mean: each stage is solved first on the slab one cell thick in y (two on the mirrored split, ny even), its state the mean over y, the mean replaced by that solution, then the full slab solved from there: the full slab's equilibrium at a fraction 1/ny of the cost where the state is uniform along y (creases along y), else a start the full solve corrects; static solver only"),
    K("etol", etol, T_DBL, "0", NULL, 0, 1, 0, NULL, "static: also converged when E fell by < etol |E| over etol_window evaluations (0 = off; relaxed laws at f = 1)"),
    K("etol_window", etol_window, T_LONG, "500", NULL, 1, 1e9, 0, NULL, "evaluations of the etol window"),
    K("max_steps", max_steps, T_LONG, "200000", NULL, 1, 1000000000, 0, NULL, "step limit per stage (then the stage is logged as not converged)"),
    K("fire_dtmax", fire_dtmax, T_DBL, "1.6", NULL, 0, 4, OPEN_LO, NULL, "largest FIRE step in units of the stable dt"),
    K("noise", noise, T_DBL, "1e-3", NULL, 0, 0.5, OPEN_HI, NULL, "seeded random perturbation of free nodes, in units of hz"),
    K("noise_each_stage", noise_each_stage, T_ENUM, "1", NULL, 0, 0, 0, ch_noise_each, "1: perturb at every loading stage; flat: at every loading stage that starts flat (the noise seeds the way off the flat branch; a patterned state has left it, and with presolve = y-mean its noise along y is what the full slab then spends its evaluations on); 0: only at the start"),
    K("stability", stability, T_BOOL, "0", NULL, 0, 1, 0, NULL, "1: after each stage the lowest eigenvalue of the stiffness (mu/t^2) in the log: negative = a saddle, not a minimum (lce.h 8.3b)"),
    K("saddle_escape", saddle_escape, T_DBL, "0", NULL, 0, 0.5, OPEN_HI, NULL, "with stability = 1: at a saddle push along the unstable mode by this much (units of hz) and solve again (0 = report only)"),
    K("wave", wave, T_TEXT, NULL, "none", 0, 0, 0, NULL, "A i1 j1 [i2 j2 ..]: seed u_z += A Lz cos(2pi(i X/Lx + j Y/Ly)) at the start (A 1 1 -1 1: cross-hatch)"),
    K("seed", seed, T_U64, "1", NULL, 0, 0, 0, NULL, "random seed (unsigned 64-bit integer)"),
    K("start", start, T_STR, "reference", NULL, 0, 0, 0, ch_start, "reference, or a checkpoint to start from (its u, not its protocol); of another mesh of the same thickness: interpolated"),
    K("out", out, T_STR, NULL, "<scene name>", 0, 0, 0, NULL, "output prefix: <out>.log, <out>_summary.txt, <out>_height.csv/.png, ..."),
    K("vtk", vtk, T_ENUM, "none", NULL, 0, 0, 0, ch_vtk, "VTK of the deformed mesh (ParaView) at the end or at every stage"),
    K("height", height, T_BOOL, "1", NULL, 0, 1, 0, NULL, "1: top-surface height map <out>_height.csv and .png at the end"),
    K("svg", svg, T_BOOL, "1", NULL, 0, 1, 0, NULL, "1: <out>_amplitude.svg, amplitude/thickness against the ramped parameter"),
    K("log", log, T_BOOL, "1", NULL, 0, 1, 0, NULL, "1: <out>.log, a trace per stage and one line per stage"),
    K("summary", summary, T_BOOL, "1", NULL, 0, 1, 0, NULL, "1: <out>_summary.txt (amplitude, wave vectors, energy per volume)"),
    K("checkpoint", checkpoint, T_BOOL, "1", NULL, 0, 1, 0, NULL, "1: <out>.ckpt at stage ends (a costly write only every checkpoint_every s or 20 write times), every checkpoint_every s, on failure or Ctrl-C"),
    K("checkpoint_every", checkpoint_every, T_DBL, "300", NULL, 0, BIG, OPEN_LO, NULL, "seconds of wall time between checkpoints"),
    K("log_every", log_every, T_LONG, "1000", NULL, 1, 1000000000, 0, NULL, "steps between trace lines in the log"),
    K("threads", threads, T_INT, "0", NULL, 0, 1024, 0, NULL, "OpenMP threads (0 = the runtime's default; -t overrides)"),
    K("progress", progress, T_BOOL, "1", NULL, 0, 1, 0, NULL, "1: progress and time left on stderr (-q overrides)"),
    K("pattern_threshold", pattern_threshold, T_DBL, "0.02", NULL, 0, BIG, OPEN_LO, NULL, "amplitude/thickness above which the surface counts as patterned"),
    K("director_far", director_far, T_DBL, "30", NULL, 0, 90, OPEN_LO | OPEN_HI, NULL, "degrees; a director further than this from n0 counts as microstructure"),
    K("frame_every", frame_every, T_LONG, "0", NULL, 0, 1000000000, 0, NULL, "steps between frames <out>_frame_NNNNN.png of the height map, rows in <out>_frames.csv (0 = none)"),
    K("frame_range", frame_range, T_DBL, "0.3", NULL, 0, BIG, OPEN_LO, NULL, "colour range +-R of the frames, in units of the thickness"),
    K("stop_after", stop_after, T_LONG, "0", NULL, 0, 2000000000, 0, NULL, "testing: behave as if interrupted (Ctrl-C) after this many steps of this process (0 = never)"),
    {NULL, 0, 0, NULL, NULL, 0, 0, 0, NULL, NULL}};
#undef K
#define NKEYS ((int)(sizeof keys / sizeof keys[0]) - 1)
typedef char keys_fit_line_array[NKEYS <= (int)(sizeof ((scene_t *)0)->line / sizeof(int)) ? 1 : -1];

static int key_index(const char *name)
{
    int i;
    for (i = 0; keys[i].name; i++) if (!strcmp(keys[i].name, name)) return i;
    return -1;
}
/* line of key `name` in the scene (0: not given) */
static int given(const scene_t *s, const char *name)
{
    int i = key_index(name);
    return i >= 0 ? s->line[i] : 0;
}

static const char *choice_name(const choice_t *c, int v)
{
    for (; c && c->name; c++) if (c->value == v) return c->name;
    return "?";
}

/* the range of key k in words, for messages and -h */
static void key_range(const key_t *k, char *b, size_t n)
{
    const choice_t *c;
    size_t u = 0;
    b[0] = 0;
    if (k->type == T_ENUM || (k->type == T_STR && k->choices)) {
        for (c = k->choices; c->name && u < n; c++)
            u += (size_t)snprintf(b + u, n - u, "%s%s", c == k->choices ? "" : " | ", c->name);
        if (k->type == T_STR && u < n) snprintf(b + u, n - u, " | a path");
        return;
    }
    switch (k->type) {
    case T_BOOL: snprintf(b, n, "0 | 1"); return;
    case T_U64: snprintf(b, n, "integer >= 0"); return;
    case T_STR: snprintf(b, n, "a path"); return;
    case T_TEXT: snprintf(b, n, "see meaning"); return;
    case T_VEC3: snprintf(b, n, "x y z, not all 0"); return;
    default: break;
    }
    if (k->choices) u += (size_t)snprintf(b, n, "%s | ", k->choices[0].name);
    if (u >= n) return;
    if (k->type == T_INT || k->type == T_LONG) {
        if (k->max >= 1e9) snprintf(b + u, n - u, "integer >= %.0f", k->min);
        else snprintf(b + u, n - u, "integer in [%.0f, %.0f]", k->min, k->max);
    } else if (k->min <= -BIG && k->max >= BIG) snprintf(b + u, n - u, "a number");
    else if (k->max >= BIG) snprintf(b + u, n - u, "%s %g", k->open & OPEN_LO ? ">" : ">=", k->min);
    else snprintf(b + u, n - u, "%c%g, %g%c", k->open & OPEN_LO ? '(' : '[', k->min, k->max, k->open & OPEN_HI ? ')' : ']');
}

/* parse value v of key k into s; 0, or -1 with a message in err */
static int key_parse(scene_t *s, const key_t *k, const char *v, char *err, size_t en)
{
    char *dst = (char *)s + k->off, rng[160];
    const choice_t *c;
    key_range(k, rng, sizeof rng);
    for (c = k->choices; c && c->name; c++)
        if (!strcmp(v, c->name)) {
            if (k->type == T_DBL) *(double *)dst = c->value;
            else if (k->type == T_ENUM) *(int *)dst = c->value;
            else if (k->type == T_STR) dst[0] = 0;
            return 0;
        }
    switch (k->type) {
    case T_DBL: {
        double x;
        int ok = cli_num(v, &x);
        if (ok) ok = (k->open & OPEN_LO ? x > k->min : x >= k->min) && (k->open & OPEN_HI ? x < k->max : x <= k->max);
        if (!ok) { snprintf(err, en, "%s = '%.200s': expected %s", k->name, v, rng); return -1; }
        *(double *)dst = x;
        return 0;
    }
    case T_INT: case T_LONG: case T_BOOL: {
        long x;
        if (!cli_long(v, (long)k->min, (long)k->max, &x)) { snprintf(err, en, "%s = '%.200s': expected %s", k->name, v, rng); return -1; }
        if (k->type == T_LONG) *(long *)dst = x; else *(int *)dst = (int)x;
        return 0;
    }
    case T_U64: {
        unsigned long long x;
        if (!cli_u64(v, &x)) { snprintf(err, en, "%s = '%.200s': expected an unsigned 64-bit integer", k->name, v); return -1; }
        *(unsigned long long *)dst = x;
        return 0;
    }
    case T_STR: case T_TEXT:
        if (strlen(v) >= PATH_MAX_SCENE - 64) {
            snprintf(err, en, "%s: %s longer than %d characters", k->name, k->type == T_STR ? "path" : "value", PATH_MAX_SCENE - 64);
            return -1;
        }
        strcpy(dst, v);
        return 0;
    case T_VEC3: {
        double x[3], nn;
        int q;
        if (cli_list(v, x, 3) != 3 || !((nn = sqrt(x[0] * x[0] + x[1] * x[1] + x[2] * x[2])) > 0) || !(nn - nn == 0)) {
            snprintf(err, en, "%s = '%.200s': expected three numbers, not all zero", k->name, v);
            return -1;
        }
        for (q = 0; q < 3; q++) ((double *)dst)[q] = x[q] / nn;
        return 0;
    }
    default: /* T_ENUM without a match */
        snprintf(err, en, "%s = '%.200s': expected %s", k->name, v, rng);
        return -1;
    }
}

/* every key at its default (the derived ones are set by scene_resolve) */
static void scene_default(scene_t *s)
{
    int i;
    char err[256];
    memset(s, 0, sizeof *s);
    for (i = 0; keys[i].name; i++)
        if (keys[i].def && key_parse(s, &keys[i], keys[i].def, err, sizeof err) != 0) {
            cli_err("internal: default of key %s: %s", keys[i].name, err); /* caught by make test */
            abort();
        }
}

#define SCENE_ERR(line, ...) do { int n_ = snprintf(err, en, "%s:%d: ", s->name, line); \
    if (n_ >= 0 && (size_t)n_ < en) { snprintf(err + n_, en - (size_t)n_, __VA_ARGS__); } return -1; } while (0)

static int law_has(int law, const char *what)
{
    if (!strcmp(what, "lambda_s")) return law != LCE_LAW_NH;
    if (!strcmp(what, "alpha")) return law == LCE_LAW_NI || law == LCE_LAW_R1 || law == LCE_LAW_R2;
    if (!strcmp(what, "f")) return law != LCE_LAW_NH && law != LCE_LAW_NH_SPONT;
    return 0;
}

/* number of steps of size st from a to b, the last one possibly shorter (ends exactly at b);
   -1 if more than MAX_STAGES */
static long stage_count(double a, double b, double st)
{
    double q = fabs(b - a) / st, nq = floor(q + 1e-9);
    if (!(q <= MAX_STAGES)) return -1;
    return (long)nq + (fabs(q - nq) > 1e-9 ? 1 : 0);
}

/* the rules between keys, once, after every key is read; each error names the line */
static int scene_resolve(scene_t *s, int last_line, char *err, size_t en)
{
    static const char *req[] = {"Lx", "Ly", "Lz", "nx", "ny", "nz", "law", NULL};
    static const char *lawkeys[] = {"lambda_s", "alpha", "f", NULL};
    static const char *rampkeys[] = {"ramp_from", "ramp_to", "ramp_step", "unload", "unload_to", NULL};
    int q, lr = given(s, "ramp"), ll = given(s, "law");
    const char *lname = choice_name(ch_law, s->law);
    for (q = 0; req[q]; q++)
        if (!given(s, req[q])) SCENE_ERR(last_line, "missing required key '%s'", req[q]);
    if ((double)s->n[0] * s->n[1] * s->n[2] > MAX_NODES)
        SCENE_ERR(given(s, "nz"), "mesh of %d x %d x %d nodes: more than %.0f nodes", s->n[0], s->n[1], s->n[2], MAX_NODES);
    if (!given(s, "bulk")) s->bulk = 100.0 * s->mu;
    /* the law's parameters: a key the law does not read is an error */
    for (q = 0; lawkeys[q]; q++)
        if (given(s, lawkeys[q]) && !law_has(s->law, lawkeys[q]))
            SCENE_ERR(given(s, lawkeys[q]), "law %s has no parameter %s (the key would have no effect)", lname, lawkeys[q]);
    if (s->law == LCE_LAW_R1 || s->law == LCE_LAW_R2) {
        if (!given(s, "table")) SCENE_ERR(ll, "law %s needs 'table = <file>'", lname);
    } else if (given(s, "table"))
        SCENE_ERR(given(s, "table"), "table is read only for laws r1 and r2, not %s", lname);
    /* the ramp */
    if (s->ramp == RAMP_NONE) {
        for (q = 0; rampkeys[q]; q++)
            if (given(s, rampkeys[q])) SCENE_ERR(given(s, rampkeys[q]), "%s has no effect without 'ramp = lambda_s | f'", rampkeys[q]);
        if (given(s, "noise_each_stage")) SCENE_ERR(given(s, "noise_each_stage"), "noise_each_stage has no effect without a ramp");
    } else {
        const char *pn = s->ramp == RAMP_F ? "f" : "lambda_s";
        double lo = s->ramp == RAMP_F ? 0.0 : LS_MIN, hi = s->ramp == RAMP_F ? 1.0 : LS_MAX;
        long nl, nu = 0;
        if (!law_has(s->law, pn)) SCENE_ERR(lr, "ramp = %s: law %s has no parameter %s", pn, lname, pn);
        if (s->ramp == RAMP_LAMBDA_S && (s->law == LCE_LAW_R1 || s->law == LCE_LAW_R2))
            SCENE_ERR(lr, "ramp = lambda_s: law %s has lambda_s fixed by its table (ramp f instead)", lname);
        if (!given(s, "ramp_to")) SCENE_ERR(lr, "ramp needs ramp_to");
        if (given(s, pn) && given(s, "ramp_from"))
            SCENE_ERR(given(s, pn), "%s is the start of the ramp: give %s or ramp_from, not both", pn, pn);
        if (!given(s, "ramp_from")) s->ramp_from = given(s, pn) ? (s->ramp == RAMP_F ? s->f : s->lambda_s) : (s->ramp == RAMP_F ? 0.0 : 1.0);
        if (given(s, "unload_to") && !s->unload) SCENE_ERR(given(s, "unload_to"), "unload_to has no effect without unload = 1");
        if (!given(s, "unload_to")) s->unload_to = s->ramp_from;
        {
            static const char *vk[] = {"ramp_from", "ramp_to", "unload_to"};
            double v[3];
            v[0] = s->ramp_from; v[1] = s->ramp_to; v[2] = s->unload_to;
            for (q = 0; q < 3; q++)
                if (!(v[q] >= lo && v[q] <= hi))
                    SCENE_ERR(given(s, vk[q]) ? given(s, vk[q]) : lr, "%s = %g is outside the range of %s (%s)", vk[q], v[q], pn,
                              s->ramp == RAMP_F ? "[0, 1]" : "[1e-3, 1e3]");
        }
        if (s->ramp_to == s->ramp_from) SCENE_ERR(given(s, "ramp_to"), "ramp_to equals ramp_from: nothing to ramp");
        if (!given(s, "ramp_step")) s->ramp_step = fabs(s->ramp_to - s->ramp_from) / 10.0;
        nl = stage_count(s->ramp_from, s->ramp_to, s->ramp_step);
        if (s->unload) {
            if (s->unload_to == s->ramp_to) SCENE_ERR(given(s, "unload_to") ? given(s, "unload_to") : given(s, "unload"), "unload_to equals ramp_to: nothing to unload");
            nu = stage_count(s->ramp_to, s->unload_to, s->ramp_step);
        }
        if (nl < 0 || nu < 0 || nl + nu + 1 > MAX_STAGES)
            SCENE_ERR(given(s, "ramp_step") ? given(s, "ramp_step") : lr, "ramp_step = %g gives more than %d stages", s->ramp_step, MAX_STAGES);
    }
    /* the solver's options */
    if ((s->solver == LCE_FEM_FIRE || s->solver == LCE_FEM_STATIC) && given(s, "damping"))
        SCENE_ERR(given(s, "damping"), "damping has no effect with solver = %s", s->solver == LCE_FEM_FIRE ? "fire" : "static");
    if (given(s, "saddle_escape") && !s->stability)
        SCENE_ERR(given(s, "saddle_escape"), "saddle_escape has no effect without stability = 1");
    if ((s->solver == LCE_FEM_DAMPED || s->solver == LCE_FEM_FIRE) && given(s, "etol"))
        SCENE_ERR(given(s, "etol"), "etol has no effect with solver = %s (only the static solver tests the energy)", s->solver == LCE_FEM_FIRE ? "fire" : "damped");
    if (!(s->etol > 0) && given(s, "etol_window")) SCENE_ERR(given(s, "etol_window"), "etol_window has no effect without etol > 0");
    if (s->solver == LCE_FEM_STATIC && given(s, "fire_dtmax")) SCENE_ERR(given(s, "fire_dtmax"), "fire_dtmax has no effect with solver = static");
    if (s->solver == LCE_FEM_DAMPED && given(s, "fire_dtmax")) SCENE_ERR(given(s, "fire_dtmax"), "fire_dtmax has no effect with solver = damped");
    if (s->top && s->contact > 0)
        SCENE_ERR(given(s, "contact"), "contact has no effect with top = clamped (no free surface)");
    if (s->precond && (s->solver == LCE_FEM_DAMPED || s->solver == LCE_FEM_FIRE))
        SCENE_ERR(given(s, "precond"), "precond has no effect with solver = %s (only the static solver is preconditioned)", s->solver == LCE_FEM_FIRE ? "fire" : "damped");
    if (s->fourier && (s->solver == LCE_FEM_DAMPED || s->solver == LCE_FEM_FIRE))
        SCENE_ERR(given(s, "fourier"), "fourier has no effect with solver = %s (only the static solver is preconditioned)", s->solver == LCE_FEM_FIRE ? "fire" : "damped");
    if (s->fourier && s->precond == PRECOND_TANGENT && s->tangent_modes == 0)
        SCENE_ERR(given(s, "fourier"), "fourier has no effect with precond = tangent and tangent_modes = 0 (the tangent takes every mode)");
    if (!s->fourier && given(s, "fourier_every"))
        SCENE_ERR(given(s, "fourier_every"), "fourier_every has no effect without fourier = measured");
    if (!s->precond && given(s, "tangent_modes"))
        SCENE_ERR(given(s, "tangent_modes"), "tangent_modes has no effect without precond = tangent");
    if (s->presolve && (s->solver == LCE_FEM_DAMPED || s->solver == LCE_FEM_FIRE))
        SCENE_ERR(given(s, "presolve"), "presolve = y-mean needs the static solver (solver = static or auto), not solver = %s", s->solver == LCE_FEM_FIRE ? "fire" : "damped");
    if (s->presolve && s->n[1] < 2)
        SCENE_ERR(given(s, "presolve"), "presolve = y-mean has no effect with ny = %d (the slab is one cell thick in y already)", s->n[1]);
    if (s->presolve && s->split != LCE_FEM_SPLIT_KUHN && (s->n[1] % 2 || s->n[1] < 4))
        SCENE_ERR(given(s, "presolve"), "presolve = y-mean on the mirrored split needs an even ny >= 4 (its cells repeat every two planes; ny = %d)", s->n[1]);
    if (s->precond && s->contact > 0)
        SCENE_ERR(given(s, "precond"), "precond = tangent does not combine with contact (the contacts' coupling is not local)");
    if (s->volumetric == LCE_FEM_VOL_ELEMENT && s->vol_element > 0)
        SCENE_ERR(given(s, "vol_element"), "vol_element has no effect with volumetric = element (all of the bulk term is per element)");
    if (given(s, "wave")) { /* amplitude, then 1 to 4 integer pairs */
        const char *c = s->wave;
        char *e;
        int m = 0;
        s->wave_amp = strtod(c, &e);
        if (e == c || !(fabs(s->wave_amp) < 0.5)) SCENE_ERR(given(s, "wave"), "wave = '%.100s': the first number is the amplitude in units of Lz, |A| < 0.5", s->wave);
        for (c = e;;) {
            long v;
            while (*c == ' ') c++;
            if (!*c) break;
            v = strtol(c, &e, 10);
            if (e == c || (*e && *e != ' ') || v < -1000 || v > 1000 || m >= 8)
                SCENE_ERR(given(s, "wave"), "wave = '%.100s': after the amplitude, 1 to 4 pairs of integers i j in [-1000, 1000]", s->wave);
            s->wave_ij[m++] = (int)v;
            c = e;
        }
        if (m == 0 || m % 2) SCENE_ERR(given(s, "wave"), "wave = '%.100s': after the amplitude, 1 to 4 pairs of integers i j", s->wave);
        s->nwave = m / 2;
        if (s->n[1] == 1) for (m = 0; m < s->nwave; m++)
            if (s->wave_ij[2 * m + 1]) SCENE_ERR(given(s, "wave"), "wave: j = %d with ny = 1 (plane strain has no y-variation)", s->wave_ij[2 * m + 1]);
    }
    if (!s->checkpoint && given(s, "checkpoint_every")) SCENE_ERR(given(s, "checkpoint_every"), "checkpoint_every has no effect with checkpoint = 0");
    if (!s->log && given(s, "log_every")) SCENE_ERR(given(s, "log_every"), "log_every has no effect with log = 0");
    if (!s->out[0]) {
        const char *b = strrchr(s->name, '/'), *d;
        size_t n;
        b = b ? b + 1 : s->name;
        d = strrchr(b, '.');
        n = d && d > b ? (size_t)(d - b) : strlen(b);
        if (n > 900) n = 900;
        memcpy(s->out, b, n); s->out[n] = 0;
        if (!s->out[0]) strcpy(s->out, "lce-fem");
    }
    return 0;
}

/* parse scene text (NUL-terminated, length n); 0, or -1 with "name:line: message" in err */
static int scene_parse(scene_t *s, const char *text, size_t len, const char *name, char *err, size_t en)
{
    const char *p = text, *end = text + len;
    int line = 0, ki;
    char buf[2048], msg[512];
    scene_default(s);
    s->name = name;
    if (strlen(text) != len) {
        const char *z = text + strlen(text), *c;
        for (c = text, line = 1; c < z; c++) line += *c == '\n';
        SCENE_ERR(line, "NUL byte in the scene (not a text file)");
    }
    while (p < end) {
        const char *e = memchr(p, '\n', (size_t)(end - p));
        size_t n = e ? (size_t)(e - p) : (size_t)(end - p);
        char *key, *val, *eq, *c;
        line++;
        if (n >= sizeof buf) SCENE_ERR(line, "line longer than %d characters", (int)sizeof buf - 1);
        memcpy(buf, p, n); buf[n] = 0;
        p += n + (e ? 1 : 0);
        if ((c = strchr(buf, '#')) != NULL) *c = 0;
        for (c = buf; *c; c++) if (*c == '\r' || *c == '\t') *c = ' ';
        key = buf;
        while (*key == ' ') key++;
        if (!*key) continue;
        eq = strchr(key, '=');
        if (!eq) SCENE_ERR(line, "expected 'key = value', got '%.200s'", key);
        *eq = 0; val = eq + 1;
        for (c = eq - 1; c >= key && *c == ' '; c--) *c = 0;
        while (*val == ' ') val++;
        for (c = val + strlen(val) - 1; c >= val && *c == ' '; c--) *c = 0;
        ki = key_index(key);
        if (ki < 0) SCENE_ERR(line, "unknown key '%.200s' (lce-fem -h lists the keys)", key);
        if (s->line[ki]) SCENE_ERR(line, "key '%.200s' repeated (first on line %d)", key, s->line[ki]);
        if (!*val) SCENE_ERR(line, "key '%.200s' has no value", key);
        if (key_parse(s, &keys[ki], val, msg, sizeof msg) != 0) SCENE_ERR(line, "%s", msg);
        s->line[ki] = line;
    }
    return scene_resolve(s, line, err, en);
}

/* read a scene file; 0, or the exit status with a message in err */
static int scene_load(scene_t *s, const char *path, char *err, size_t en)
{
    FILE *fp;
    char *txt = NULL;
    size_t n = 0, cap = 0;
    int rc;
    scene_default(s);
    s->name = path;
    fp = fopen(path, "rb");
    if (!fp) { snprintf(err, en, "%s: cannot open: %s", path, strerror(errno)); return CLI_INPUT; }
    for (;;) {
        size_t got;
        if (n + 4096 + 1 > cap) {
            char *t;
            if (cap >= (1u << 24)) { free(txt); fclose(fp); snprintf(err, en, "%s: larger than 16 MB: not a scene file", path); return CLI_INPUT; }
            cap = cap ? 2 * cap : 8192;
            t = (char *)realloc(txt, cap);
            if (!t) { free(txt); fclose(fp); snprintf(err, en, "%s: out of memory", path); return CLI_FAIL; }
            txt = t;
        }
        got = fread(txt + n, 1, cap - n - 1, fp);
        n += got;
        if (got == 0) break;
    }
    if (ferror(fp)) { rc = errno; free(txt); fclose(fp); snprintf(err, en, "%s: read error: %s", path, strerror(rc)); return CLI_INPUT; }
    fclose(fp);
    txt[n] = 0;
    rc = scene_parse(s, txt, n, path, err, en) == 0 ? CLI_OK : CLI_INPUT;
    free(txt);
    return rc;
}
#undef SCENE_ERR

/* the mesh options of a parsed scene */
SCENE_MAYBE_UNUSED static lce_fem_mesh_options_t scene_mesh_options(const scene_t *s)
{
    lce_fem_mesh_options_t o = lce_fem_mesh_options_default();
    int a;
    for (a = 0; a < 3; a++) { o.L[a] = s->L[a]; o.n[a] = s->n[a]; }
    o.clamp_top = s->top; o.split = s->split; o.volumetric = s->volumetric;
    o.vol_element = s->vol_element;
    o.contact = s->contact;
    return o;
}
/* the material of a parsed scene without its table (law, mu, bulk, lambda_s, alpha, f, n0) */
SCENE_MAYBE_UNUSED static lce_material_t scene_material(const scene_t *s)
{
    lce_material_t m = lce_material_default((lce_law_kind)s->law);
    m.mu = s->mu; m.bulk = s->bulk; m.lambda_s = s->lambda_s; m.alpha = s->alpha; m.f = s->f;
    memcpy(m.n0, s->n0, sizeof s->n0);
    return m;
}
#endif /* LCE_SCENE_H */
