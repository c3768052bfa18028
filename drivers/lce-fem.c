/* lce-fem: run a finite-element scene (a slab of LCE or rubber on a clamped foundation).
   Usage: lce-fem [-h] [-r] [-t threads] scene-file
     -h   print every scene key with its default and meaning
     -r   resume from <out>.ckpt (written periodically, at stage ends, on Ctrl-C or failure)
     -t   OpenMP threads (overrides the scene's 'threads')
   Exit status: 0 done, 1 bad arguments, 2 bad scene, 3 a failed element or I/O error,
   130 interrupted (checkpoint written: rerun with -r). */
#define _POSIX_C_SOURCE 200809L
#define LCE_IMPLEMENTATION
#include "lce.h"
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <signal.h>
#include <time.h>
#include <math.h>
#ifdef _OPENMP
#include <omp.h>
#endif
#if defined(__unix__) || defined(__APPLE__)
#include <unistd.h>
#include <sys/stat.h>
#include <errno.h>
#endif

/* create the directories of an output prefix such as "out/run1" (like mkdir -p of "out"), so a
   fresh checkout can run any scene; silently does nothing where POSIX mkdir is unavailable */
static void make_parent_dirs(const char *prefix)
{
#if defined(__unix__) || defined(__APPLE__)
    char dir[1100];
    size_t k, n = strlen(prefix);
    if (n >= sizeof dir) return;
    memcpy(dir, prefix, n + 1);
    for (k = 1; k < n; k++)
        if (dir[k] == '/') {
            dir[k] = '\0';
            if (mkdir(dir, 0777) != 0 && errno != EEXIST) return;
            dir[k] = '/';
        }
#else
    (void)prefix;
#endif
}

static volatile int g_stop = 0;
static void on_sigint(int sig)
{
    (void)sig;
    g_stop = 1;
    signal(SIGINT, SIG_DFL); /* a second Ctrl-C kills at once */
}

static double now_s(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

/* one record per equilibrated stage */
typedef struct stage_rec {
    double param, amp, epv, steps, conv, fres;
} stage_rec;
#define REC_N 6
#define EXTRA_HEAD 8

typedef struct run {
    lce_fem_scene_t sc;
    const char *scene_path;
    lce_fem_t fem;
    lce_material_t mat;
    lce_table_t *table;
    double *params;        /* stage values */
    int nstages, nload;    /* stages, of which loading */
    int stage;             /* current stage */
    stage_rec *rec;
    int nrec;
    long total_steps;      /* over all stages, including before a resume */
    double t_start, elapsed_before, t_last_ckpt, t_last_prog, t_stage0;
    FILE *log;
    char path[1100];
    int tty;
    long steps_at_start;   /* total steps when this process started (for stop_after) */
    long prog_step;        /* step and log residual at the last progress line */
    double prog_lres;
} run;

static const char *param_name(const run *R)
{
    return R->sc.ramp == LCE_FEM_RAMP_F ? "f" : "lambda_s";
}

static void set_param(run *R, double v)
{
    if (R->sc.ramp == LCE_FEM_RAMP_F) R->mat.f = v;
    else if (R->sc.ramp == LCE_FEM_RAMP_LAMBDA_S) R->mat.lambda_s = v;
}

static char *outp(run *R, const char *suffix)
{
    snprintf(R->path, sizeof R->path, "%.1000s%.60s", R->sc.out, suffix);
    return R->path;
}

static double amplitude_over_t(const run *R, double *hbuf)
{
    long n = (long)R->fem.nx * R->fem.ny, a;
    double mn, mx;
    lce_fem_height(&R->fem, hbuf);
    mn = mx = hbuf[0];
    for (a = 1; a < n; a++) { if (hbuf[a] < mn) mn = hbuf[a]; if (hbuf[a] > mx) mx = hbuf[a]; }
    return (mx - mn) / R->fem.L[2];
}

static lce_result save_ckpt(run *R, int mid_stage)
{
    int n = EXTRA_HEAD + REC_N * R->nrec, i;
    double *ex = (double *)malloc(n * sizeof(double));
    lce_result r;
    if (!ex) return LCE_ERR_NOMEM;
    ex[0] = 1; ex[1] = R->stage; ex[2] = mid_stage; ex[3] = (double)R->total_steps;
    ex[4] = R->elapsed_before + (now_s() - R->t_start); ex[5] = R->nstages; ex[6] = R->nrec;
    ex[7] = R->sc.solve.method; /* the stage's solver (auto picks it at the stage start) */
    for (i = 0; i < R->nrec; i++) memcpy(ex + EXTRA_HEAD + REC_N * i, &R->rec[i], REC_N * sizeof(double));
    r = lce_fem_save(&R->fem, outp(R, ".ckpt"), ex, n);
    free(ex);
    R->t_last_ckpt = now_s();
    return r;
}

static void fmt_time(char *b, size_t n, double s)
{
    if (!(s >= 0) || s > 1e7) snprintf(b, n, "?");
    else if (s < 60) snprintf(b, n, "%.0fs", s);
    else if (s < 3600) snprintf(b, n, "%dm%02ds", (int)(s / 60), (int)fmod(s, 60));
    else snprintf(b, n, "%dh%02dm", (int)(s / 3600), (int)fmod(s / 60, 60));
}

typedef struct mon_ctx { run *R; double *hbuf; } mon_ctx;

static int monitor(void *ctx, lce_fem_t *fem, const lce_fem_stats_t *st)
{
    mon_ctx *M = (mon_ctx *)ctx;
    run *R = M->R;
    double t = now_s();
    long tot = R->total_steps + fem->steps;
    if (R->log && R->sc.log && fem->steps % R->sc.log_every == 0)
        fprintf(R->log, "  %3d %10.6f %8ld %.12e %.4e %.4e %.6f\n", R->stage, R->params[R->stage],
                fem->steps, st->energy, st->kinetic, st->fres, amplitude_over_t(R, M->hbuf));
    if (R->sc.progress && t - R->t_last_prog > (R->tty ? 0.5 : 10.0)) {
        /* time left: the current stage from the decay rate of the residual towards ftol (or
           its step limit), the remaining stages from the mean cost of the finished ones */
        char el[32], left[32];
        double per_stage = -1, cur_left = -1, sps, lr = log(st->fres > 0 ? st->fres : 1e-300);
        if (R->nrec > 0) per_stage = (R->elapsed_before + (R->t_stage0 - R->t_start)) / R->nrec;
        if (R->prog_step >= 0 && fem->steps > R->prog_step && t > R->t_last_prog) {
            double rate = (lr - R->prog_lres) / (double)(fem->steps - R->prog_step), rem;
            sps = (double)(fem->steps - R->prog_step) / (t - R->t_last_prog);
            rem = (double)(R->sc.solve.max_steps - fem->steps);
            if (rate < 0) {
                double need = (lr - log(R->sc.solve.ftol)) / -rate;
                if (need < rem) rem = need > 0 ? need : 0;
            }
            cur_left = rem / sps;
        }
        fmt_time(el, sizeof el, R->elapsed_before + t - R->t_start);
        fmt_time(left, sizeof left, cur_left >= 0 && (per_stage > 0 || R->stage == R->nstages - 1)
                                        ? cur_left + (per_stage > 0 ? per_stage : 0) * (R->nstages - R->stage - 1) : -1);
        fprintf(stderr, "%sstage %d/%d %s=%.4f step %ld  res %.2e  ke %.1e  elapsed %s  left ~%s   %s",
                R->tty ? "\r" : "", R->stage + 1, R->nstages, param_name(R), R->params[R->stage],
                fem->steps, st->fres, st->keres, el, left, R->tty ? "" : "\n");
        fflush(stderr);
        R->t_last_prog = t;
        R->prog_step = fem->steps;
        R->prog_lres = lr;
    }
    if (R->sc.checkpoint && t - R->t_last_ckpt > R->sc.checkpoint_every) save_ckpt(R, 1);
    if (R->sc.stop_after > 0 && tot - R->steps_at_start >= R->sc.stop_after) g_stop = 1;
    return g_stop;
}

static void usage(FILE *fp)
{
    const lce_fem_scene_key_t *k = lce_fem_scene_keys();
    fprintf(fp,
            "usage: lce-fem [-h] [-r] [-t threads] scene-file\n"
            "  Explicit tetrahedral finite elements for a slab Lx x Ly x Lz (-Lz < z < 0), periodic\n"
            "  in x and y, clamped at z = -Lz, free (or clamped) at z = 0 (lce.h section 8).\n"
            "  -h  this help   -r  resume from <out>.ckpt   -t N  OpenMP threads\n"
            "  Ctrl-C writes <out>.ckpt and exits with 130; rerun with -r to continue.\n\n"
            "Scene file: one 'key = value' per line, '#' starts a comment. Keys:\n");
    for (; k->key; k++) fprintf(fp, "  %-18s %-22s %s\n", k->key, k->def, k->doc);
    fprintf(fp, "\nOutputs (as the scene asks): <out>.log (trace and one line per stage),\n"
                "  <out>_summary.txt, <out>_height.csv/.png (top surface z(x, y), colour bar),\n"
                "  <out>_amplitude.svg (amplitude/thickness vs the ramped parameter),\n"
                "  <out>.vtk or <out>_stageNNN.vtk (ParaView: J, energy density, director), <out>.ckpt.\n");
}

static double microstructure_fraction(run *R, double far_deg)
{
    long t, nf = 0;
    double *dir, c = cos(far_deg * 3.14159265358979323846 / 180.0), nn = lce_v3_norm(R->mat.n0);
    if (!lce_law_has_director(&R->mat)) return -1;
    dir = (double *)malloc(3 * R->fem.ntets * sizeof(double));
    if (!dir) return -1;
    lce_fem_element_fields(&R->fem, &R->mat, NULL, NULL, dir);
    for (t = 0; t < R->fem.ntets; t++)
        if (fabs(lce_v3_dot(dir + 3 * t, R->mat.n0)) / nn < c) nf++;
    free(dir);
    return (double)nf / (double)R->fem.ntets;
}

static int write_outputs(run *R, double *hbuf, lce_fem_pattern_t *pat)
{
    int nx = R->fem.nx, ny = R->fem.ny, i, j, bad = 0;
    if (R->sc.height) {
        FILE *fp = fopen(outp(R, "_height.csv"), "w");
        double *img = (double *)malloc((size_t)nx * ny * sizeof(double));
        lce_fem_height(&R->fem, hbuf);
        if (fp) {
            fprintf(fp, "# top surface height z (reference z = 0) at reference (x, y); thickness %g\nx,y,z\n", R->fem.L[2]);
            for (j = 0; j < ny; j++)
                for (i = 0; i < nx; i++)
                    fprintf(fp, "%.9g,%.9g,%.9e\n", i * R->fem.h[0], j * R->fem.h[1], hbuf[i + (long)nx * j]);
            if (fclose(fp)) bad = 1;
        } else bad = 1;
        if (bad) fprintf(stderr, "lce-fem: cannot write %s\n", R->path);
        if (img) {
            int scale = 600 / (nx > ny ? nx : ny);
            if (scale < 1) scale = 1;
            for (j = 0; j < ny; j++) /* row 0 of the picture is the top: +y up */
                for (i = 0; i < nx; i++) img[i + (long)nx * (ny - 1 - j)] = hbuf[i + (long)nx * j] / R->fem.L[2];
            if (lce_png_write_field(outp(R, "_height.png"), nx, ny, img, 0, 0, scale) != LCE_OK) {
                fprintf(stderr, "lce-fem: cannot write %s\n", R->path); bad = 1;
            }
            free(img);
        }
    }
    if (R->sc.svg && R->nrec > 0) {
        double *x = (double *)malloc(2 * R->nrec * sizeof(double)), *y = x ? x + R->nrec : NULL;
        lce_svg_series_t ser[2];
        lce_svg_plot_t pl;
        int nl = 0, q, ns = 0;
        char title[256];
        if (x) {
            for (q = 0; q < R->nrec; q++) { x[q] = R->rec[q].param; y[q] = R->rec[q].amp; }
            nl = R->nrec < R->nload ? R->nrec : R->nload;
            memset(ser, 0, sizeof ser);
            memset(&pl, 0, sizeof pl);
            ser[0].x = x; ser[0].y = y; ser[0].n = nl; ser[0].label = "loading"; ser[0].style = 2;
            ns = 1;
            if (R->nrec > nl) {
                /* unloading starts from the last loading point so the curve is continuous */
                ser[1].x = x + nl - 1; ser[1].y = y + nl - 1; ser[1].n = R->nrec - nl + 1;
                ser[1].label = "unloading"; ser[1].style = 2; ns = 2;
            }
            snprintf(title, sizeof title, "%s: surface amplitude (law %s, %dx%dx%d nodes)",
                     R->scene_path, lce_law_name(R->mat.law), nx, ny, R->fem.nz);
            pl.title = title; pl.xlabel = param_name(R); pl.ylabel = "amplitude / thickness";
            pl.series = ser; pl.nseries = ns;
            if (lce_svg_plot_write(outp(R, "_amplitude.svg"), &pl) != LCE_OK) {
                fprintf(stderr, "lce-fem: cannot write %s\n", R->path); bad = 1;
            }
            free(x);
        }
    }
    if (R->sc.vtk) {
        if (lce_fem_write_vtk(outp(R, ".vtk"), &R->fem, &R->mat) != LCE_OK) {
            fprintf(stderr, "lce-fem: cannot write %s\n", R->path); bad = 1;
        }
    }
    (void)pat;
    return bad;
}

/* where the pattern appears on loading and vanishes on unloading */
static void onset_report(const run *R, FILE *fp, const char *pre)
{
    int q;
    double th = R->sc.pattern_threshold;
    for (q = 1; q < R->nrec && q < R->nload; q++)
        if (R->rec[q].amp > th && R->rec[q - 1].amp <= th) {
            fprintf(fp, "%spattern appears on loading between %s = %.4f (amp/t %.4f) and %.4f (amp/t %.4f)\n", pre,
                    param_name(R), R->rec[q - 1].param, R->rec[q - 1].amp, R->rec[q].param, R->rec[q].amp);
            break;
        }
    for (q = R->nload; q < R->nrec; q++)
        if (R->rec[q].amp <= th && R->rec[q - 1].amp > th) {
            fprintf(fp, "%spattern vanishes on unloading between %s = %.4f (amp/t %.4f) and %.4f (amp/t %.4f)\n", pre,
                    param_name(R), R->rec[q - 1].param, R->rec[q - 1].amp, R->rec[q].param, R->rec[q].amp);
            break;
        }
}

int main(int argc, char **argv)
{
    run Rr, *R = &Rr;
    char err[1400];
    int resume = 0, threads = -1, a, s, mid = 0, rc = 0;
    double *hbuf = NULL, E = 0;
    lce_result r;
    lce_fem_pattern_t pat;
    mon_ctx M;
    memset(R, 0, sizeof *R);
    for (a = 1; a < argc; a++) {
        if (!strcmp(argv[a], "-h") || !strcmp(argv[a], "--help")) { usage(stdout); return 0; }
        else if (!strcmp(argv[a], "-r") || !strcmp(argv[a], "--resume")) resume = 1;
        else if (!strcmp(argv[a], "-t") && a + 1 < argc) threads = atoi(argv[++a]);
        else if (argv[a][0] == '-') { fprintf(stderr, "lce-fem: unknown option '%s' (-h for help)\n", argv[a]); return 1; }
        else if (!R->scene_path) R->scene_path = argv[a];
        else { fprintf(stderr, "lce-fem: more than one scene file given\n"); return 1; }
    }
    if (!R->scene_path) { usage(stderr); return 1; }
    r = lce_fem_scene_load(&R->sc, R->scene_path, err, sizeof err);
    if (r != LCE_OK) { fprintf(stderr, "%s\n", err); return 2; }
    if (threads >= 0) R->sc.threads = threads;
#ifdef _OPENMP
    if (R->sc.threads > 0) omp_set_num_threads(R->sc.threads);
#endif
    R->mat = R->sc.mat;
    if (R->mat.law == LCE_LAW_R1 || R->mat.law == LCE_LAW_R2) {
        lce_law_kind want = R->mat.law;
        if (R->sc.ramp == LCE_FEM_RAMP_LAMBDA_S) {
            fprintf(stderr, "%s: law %s has lambda_s fixed by its table: ramp f instead\n", R->scene_path, lce_law_name(want));
            return 2;
        }
        r = lce_tab_load(&R->table, R->sc.table, err, sizeof err);
        if (r != LCE_OK) { fprintf(stderr, "%s: table '%s': %s (%s)\n", R->scene_path, R->sc.table, lce_result_string(r), err); return 2; }
        r = lce_tab_material(&R->mat, R->table, 0);
        if (r != LCE_OK) { fprintf(stderr, "%s: table '%s': %s\n", R->scene_path, R->sc.table, lce_result_string(r)); return 2; }
        if (R->mat.law != want)
            fprintf(stderr, "lce-fem: note: table '%s' is of order %s; the scene said %s\n", R->sc.table,
                    lce_law_name(R->mat.law), lce_law_name(want));
    }
    /* stages */
    if (R->sc.ramp == LCE_FEM_RAMP_NONE) {
        R->nstages = R->nload = 1;
        R->params = (double *)malloc(sizeof(double));
        R->params[0] = R->sc.ramp == LCE_FEM_RAMP_F ? R->mat.f : R->mat.lambda_s;
    } else {
        double fr = R->sc.ramp_from, to = R->sc.ramp_to, st = R->sc.ramp_step;
        int nl = (int)floor(fabs(to - fr) / st + 1e-9), nu = 0, q;
        if (fabs(fr + (to > fr ? 1 : -1) * nl * st - to) > 1e-9 * st) nl++; /* end exactly at ramp_to */
        if (R->sc.unload) {
            nu = (int)floor(fabs(to - R->sc.unload_to) / st + 1e-9);
            if (fabs(to - (to > R->sc.unload_to ? 1 : -1) * nu * st - R->sc.unload_to) > 1e-9 * st) nu++;
        }
        R->nload = nl + 1;
        R->nstages = nl + 1 + nu;
        R->params = (double *)malloc(R->nstages * sizeof(double));
        for (q = 0; q <= nl; q++) {
            double v = fr + (to > fr ? 1 : -1) * q * st;
            R->params[q] = (to > fr ? v > to : v < to) || q == nl ? to : v;
        }
        for (q = 1; q <= nu; q++) {
            double v = to + (R->sc.unload_to > to ? 1 : -1) * q * st;
            R->params[nl + q] = (R->sc.unload_to > to ? v > R->sc.unload_to : v < R->sc.unload_to) || q == nu ? R->sc.unload_to : v;
        }
    }
    R->rec = (stage_rec *)calloc(R->nstages, sizeof(stage_rec));
    r = lce_fem_create(&R->fem, &R->sc.mesh);
    if (r != LCE_OK || !R->rec || !R->params) { fprintf(stderr, "lce-fem: cannot create the mesh: %s\n", lce_result_string(r)); return 3; }
    hbuf = (double *)malloc((size_t)R->fem.nx * R->fem.ny * sizeof(double));
    if (!hbuf) { fprintf(stderr, "lce-fem: out of memory\n"); return 3; }
    R->tty = 0;
#if defined(__unix__) || defined(__APPLE__)
    R->tty = isatty(2);
#endif
    R->t_start = now_s(); R->t_last_ckpt = R->t_start; R->t_last_prog = 0;
    if (resume) {
        double ex[EXTRA_HEAD];
        int nex = 0;
        double *all;
        r = lce_fem_load(&R->fem, outp(R, ".ckpt"), ex, EXTRA_HEAD, &nex);
        if (r != LCE_OK || nex < EXTRA_HEAD || ex[0] != 1 || (int)ex[5] != R->nstages) {
            fprintf(stderr, "lce-fem: cannot resume from %s: %s\n", R->path,
                    r != LCE_OK ? lce_result_string(r) : "written by a different scene/protocol");
            return 3;
        }
        all = (double *)malloc(nex * sizeof(double));
        lce_fem_load(&R->fem, R->path, all, nex, &nex);
        R->stage = (int)ex[1]; mid = (int)ex[2]; R->total_steps = (long)ex[3];
        R->elapsed_before = ex[4]; R->nrec = (int)ex[6];
        R->sc.solve.method = ex[7] == LCE_FEM_FIRE ? LCE_FEM_FIRE : LCE_FEM_DAMPED;
        for (a = 0; a < R->nrec && a < R->nstages; a++) memcpy(&R->rec[a], all + EXTRA_HEAD + REC_N * a, REC_N * sizeof(double));
        free(all);
        if (R->stage >= R->nstages) fprintf(stderr, "lce-fem: %s: the run was complete; writing its outputs again\n", R->path);
        else fprintf(stderr, "lce-fem: resuming %s at stage %d/%d%s\n", R->path, R->stage + 1, R->nstages, mid ? " (mid-stage)" : "");
    } else if (R->sc.start[0]) {
        r = lce_fem_load(&R->fem, R->sc.start, NULL, 0, NULL);
        if (r != LCE_OK) { fprintf(stderr, "%s: start checkpoint '%s': %s (mesh must match)\n", R->scene_path, R->sc.start, lce_result_string(r)); return 3; }
        lce_fem_solver_reset(&R->fem);
    }
    make_parent_dirs(R->sc.out);
    if (R->sc.log) {
        R->log = fopen(outp(R, ".log"), resume ? "a" : "w");
        if (!R->log) { fprintf(stderr, "lce-fem: cannot write %s\n", R->path); return 3; }
        fprintf(R->log, "# lce-fem %s %s: law %s mu %g bulk %g alpha %g f %g, mesh %dx%dx%d (%ld tets), %s top, solver %s\n",
                resume ? "resume" : "run", R->scene_path, lce_law_name(R->mat.law), R->mat.mu, R->mat.bulk,
                R->mat.alpha, R->mat.f, R->fem.nx, R->fem.ny, R->fem.nz, R->fem.ntets,
                R->fem.clamp_top ? "clamped" : "free", R->sc.solver_auto ? "auto" : R->sc.solve.method == LCE_FEM_FIRE ? "fire" : "damped");
        fprintf(R->log, "# trace:  stage %s step energy kinetic max_force/(mu h^2) amplitude/thickness\n", param_name(R));
    }
    signal(SIGINT, on_sigint);
    R->steps_at_start = R->total_steps + R->fem.steps;
    M.R = R; M.hbuf = hbuf;
    R->sc.solve.stop = &g_stop;
    R->sc.solve.monitor = monitor;
    R->sc.solve.monitor_ctx = &M;
    R->sc.solve.monitor_every = R->sc.log_every < 100 ? R->sc.log_every : 100;
    if (R->sc.solve.monitor_every < 1) R->sc.solve.monitor_every = 1;
    for (s = R->stage; s < R->nstages; s++) {
        lce_fem_stats_t st;
        double t0 = now_s(), ampt;
        R->stage = s;
        R->t_stage0 = t0;
        R->prog_step = -1;
        set_param(R, R->params[s]);
        if (!mid) {
            lce_fem_solver_reset(&R->fem);
            if (R->sc.noise > 0 && (s == 0 || (R->sc.noise_each_stage && s < R->nload))) {
                lce_rng_t rng;
                lce_rng_split(&rng, R->sc.seed, (uint64_t)s);
                lce_fem_perturb(&R->fem, R->sc.noise * R->fem.h[2], &rng);
            }
        }
        if (R->sc.solver_auto && !mid) /* FIRE grows patterns out of a flat state fastest, damped dynamics
                                  converges patterned states far faster (make bench) */
            R->sc.solve.method = amplitude_over_t(R, hbuf) <= R->sc.pattern_threshold ? LCE_FEM_FIRE : LCE_FEM_DAMPED;
        mid = 0;
        r = lce_fem_relax(&R->fem, &R->mat, &R->sc.solve, &st);
        if (R->sc.progress && R->tty) fprintf(stderr, "\n");
        if (r == LCE_ERR_INTERRUPTED) {
            R->total_steps += 0; /* the stage's steps are in fem.steps (saved) */
            if (R->sc.checkpoint || 1) {
                lce_result w = save_ckpt(R, 1);
                fprintf(stderr, "lce-fem: interrupted at stage %d/%d (%s = %.4f, step %ld); %s %s; resume with: lce-fem -r %s\n",
                        s + 1, R->nstages, param_name(R), R->params[s], R->fem.steps,
                        w == LCE_OK ? "checkpoint written to" : "COULD NOT WRITE", R->path, R->scene_path);
            }
            if (R->log) { fprintf(R->log, "# interrupted at stage %d step %ld\n", s, R->fem.steps); fclose(R->log); }
            return 130;
        }
        if (r == LCE_ERR_INVERTED || r == LCE_ERR_NAN || r == LCE_ERR_RANGE) {
            const lce_fem_failure_t *fl = &R->fem.fail;
            lce_result w = save_ckpt(R, 1);
            fprintf(stderr, "lce-fem: stage %d (%s = %.4f) step %ld: element %ld (cuboid %d,%d,%d; nodes %d %d %d %d) failed: %s, J = %.6g\n"
                            "  %s written to %s%s\n",
                    s + 1, param_name(R), R->params[s], R->fem.steps, fl->tet, fl->cell[0], fl->cell[1], fl->cell[2],
                    fl->node[0], fl->node[1], fl->node[2], fl->node[3], lce_result_string(fl->why), fl->J,
                    R->fem.steps > 0 ? "last good state" : "the starting state (it fails already: no earlier state)",
                    R->path, w == LCE_OK ? "" : " (FAILED)");
            if (lce_fem_write_vtk(outp(R, "_fail.vtk"), &R->fem, &R->mat) == LCE_OK)
                fprintf(stderr, "  and %s (ParaView)\n", R->path);
            fprintf(stderr, "  try a smaller dt_factor, a smaller ramp_step, or solver = damped\n");
            if (R->log) { fprintf(R->log, "# FAILED at stage %d step %ld: element %ld %s J=%g\n", s, R->fem.steps, fl->tet, lce_result_string(fl->why), fl->J); fclose(R->log); }
            return 3;
        }
        if (r != LCE_OK && r != LCE_ERR_NOCONV) {
            fprintf(stderr, "lce-fem: stage %d: %s\n", s + 1, lce_result_string(r));
            return 3;
        }
        R->total_steps += R->fem.steps;
        ampt = amplitude_over_t(R, hbuf);
        R->rec[R->nrec].param = R->params[s];
        R->rec[R->nrec].amp = ampt;
        R->rec[R->nrec].epv = st.energy / (R->fem.L[0] * R->fem.L[1] * R->fem.L[2]);
        R->rec[R->nrec].steps = (double)R->fem.steps;
        R->rec[R->nrec].conv = r == LCE_OK;
        R->rec[R->nrec].fres = st.fres;
        R->nrec++;
        lce_fem_pattern(&pat, hbuf, R->fem.nx, R->fem.ny, R->fem.L[0], R->fem.L[1], R->mat.n0);
        if (R->log) {
            fprintf(R->log, "stage %d %s=%.6f %s %s steps=%ld E/V=%.12e amp/t=%.6f res=%.2e wave: lambda/t=%.3f angle=%.1f deg (%d,%d) time=%.1fs\n",
                    s, param_name(R), R->params[s], R->sc.solve.method == LCE_FEM_FIRE ? "fire" : "damped",
                    r == LCE_OK ? "converged" : "NOT-CONVERGED", R->fem.steps,
                    R->rec[R->nrec - 1].epv, ampt, st.fres, pat.mode[0].wavelength / R->fem.L[2], pat.mode[0].angle,
                    pat.mode[0].mx, pat.mode[0].my, now_s() - t0);
            fflush(R->log);
        }
        if (r == LCE_ERR_NOCONV)
            fprintf(stderr, "lce-fem: stage %d (%s = %.4f) not converged in %ld steps (res %.2e)\n", s + 1,
                    param_name(R), R->params[s], R->fem.steps, st.fres);
        if (R->sc.vtk == 2) {
            char suf[32];
            snprintf(suf, sizeof suf, "_stage%03d.vtk", s);
            if (lce_fem_write_vtk(outp(R, suf), &R->fem, &R->mat) != LCE_OK) fprintf(stderr, "lce-fem: cannot write %s\n", R->path);
        }
        R->stage = s + 1;
        if (R->sc.checkpoint) {
            lce_fem_solver_reset(&R->fem); /* the next stage starts from rest */
            if (save_ckpt(R, 0) != LCE_OK) fprintf(stderr, "lce-fem: cannot write %s\n", R->path);
        }
        if (g_stop) {
            save_ckpt(R, 0);
            fprintf(stderr, "lce-fem: interrupted after stage %d; checkpoint %s; resume with -r\n", s + 1, R->path);
            return 130;
        }
    }
    /* final outputs */
    lce_fem_forces(&R->fem, &R->mat, R->fem.u, NULL, &E);
    amplitude_over_t(R, hbuf);
    lce_fem_pattern(&pat, hbuf, R->fem.nx, R->fem.ny, R->fem.L[0], R->fem.L[1], R->mat.n0);
    rc = write_outputs(R, hbuf, &pat) ? 3 : 0;
    {
        double frac = -1, tt = R->elapsed_before + now_s() - R->t_start;
        FILE *fp = R->sc.summary ? fopen(outp(R, "_summary.txt"), "w") : NULL;
        FILE *outs[2];
        int q, o;
        if (lce_law_has_director(&R->mat)) frac = microstructure_fraction(R, R->sc.director_far);
        outs[0] = stdout; outs[1] = fp;
        for (o = 0; o < 2; o++) {
            FILE *u = outs[o];
            if (!u) continue;
            fprintf(u, "scene: %s\nlaw: %s  mu %g  bulk %g  alpha %g  n0 (%g %g %g)\n", R->scene_path,
                    lce_law_name(R->mat.law), R->mat.mu, R->mat.bulk, R->mat.alpha, R->mat.n0[0], R->mat.n0[1], R->mat.n0[2]);
            fprintf(u, "mesh: %g x %g x %g, %d x %d x %d nodes, %ld tets, top %s\n", R->fem.L[0], R->fem.L[1],
                    R->fem.L[2], R->fem.nx, R->fem.ny, R->fem.nz, R->fem.ntets, R->fem.clamp_top ? "clamped" : "free");
            fprintf(u, "final %s: %.6f\n", param_name(R), R->nrec ? R->rec[R->nrec - 1].param : 0);
            fprintf(u, "amplitude/thickness: %.6f\n", pat.amplitude / R->fem.L[2]);
            fprintf(u, "rms height/thickness: %.6f\n", pat.rms / R->fem.L[2]);
            for (q = 0; q < 2; q++)
                if (pat.mode[q].power > 0)
                    fprintf(u, "wave vector %d: (mx, my) = (%d, %d)  wavelength/thickness %.4f  angle to n0 %.2f deg  power %.3e\n",
                            q + 1, pat.mode[q].mx, pat.mode[q].my, pat.mode[q].wavelength / R->fem.L[2],
                            pat.mode[q].angle, pat.mode[q].power);
            fprintf(u, "energy per reference volume: %.12e\n", E / (R->fem.L[0] * R->fem.L[1] * R->fem.L[2]));
            if (frac >= 0) fprintf(u, "director microstructure: fraction of tets with director > %g deg from n0: %.4f\n", R->sc.director_far, frac);
            onset_report(R, u, "");
            fprintf(u, "stages: %d, steps: %ld, wall time: %.1f s\n", R->nrec, R->total_steps, tt);
            for (q = 0; q < R->nrec && o == 1; q++)
                fprintf(u, "stage %3d %s %.6f amp/t %.6f E/V %.10e steps %.0f %s\n", q, param_name(R), R->rec[q].param,
                        R->rec[q].amp, R->rec[q].epv, R->rec[q].steps, R->rec[q].conv ? "converged" : "not-converged");
        }
        if (fp) fclose(fp);
        if (R->log) { onset_report(R, R->log, "# "); fclose(R->log); }
    }
    free(hbuf); free(R->params); free(R->rec);
    lce_fem_free(&R->fem);
    if (R->table) lce_tab_free(R->table);
    return rc;
}
