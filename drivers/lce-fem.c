/* lce-fem: run a finite-element scene (a slab of LCE or rubber on a clamped foundation).
   Usage: lce-fem [-h] [-n] [-r] [-q] [-t N] SCENE
     -h, --help       every scene key with its default, range and meaning
     -n, --check      check the scene and exit
     -r, --resume     resume from <out>.ckpt (written periodically, at stage ends, on Ctrl-C or failure)
     -t, --threads N  OpenMP threads (overrides the scene's 'threads')
     -q, --quiet      no progress on stderr (overrides the scene's 'progress')
   Exit status: 0 done, 1 bad scene, 2 usage, 3 a failed element, a non-finite result or an I/O
   error, 130 interrupted (checkpoint written: rerun with -r).

   The scene (a "key = value" file) belongs to this driver: ONE key table below (name, field,
   type, default, range, one-line doc) drives parsing, defaults, range checks and -h. Keys that
   depend on each other (the ramp, the law's parameters, the solver's) are checked once, after
   parsing, in scene_resolve(); a key that would have no effect is an error. */
#define _POSIX_C_SOURCE 200809L
#ifndef LCE_LINKED /* make links one shared build of the implementation, build/lce.o */
#define LCE_IMPLEMENTATION
#endif
#include "lce.h"
#include "lce_cli.h"
#include <stddef.h>
#include <signal.h>
#include <time.h>
#ifdef _OPENMP
#include <omp.h>
#endif
#if defined(__unix__) || defined(__APPLE__)
#include <unistd.h>
#include <sys/stat.h>
#define HAVE_POSIX 1
#endif

#include "lce_scene.h"

static void usage_short(FILE *fp)
{
    fprintf(fp, "usage: lce-fem [-h] [-n] [-r] [-q] [-t N] SCENE   (-h: options and every scene key)\n");
}

static void usage(FILE *fp)
{
    const key_t *k;
    char rng[160];
    fprintf(fp,
            "usage: lce-fem [-h] [-n] [-r] [-q] [-t N] SCENE\n"
            "  Explicit tetrahedral finite elements for a slab Lx x Ly x Lz (-Lz < z < 0), periodic\n"
            "  in x and y, clamped at z = -Lz, free (or clamped) at z = 0 (lce.h section 8).\n"
            "  -h, --help        this help\n"
            "  -n, --check       check the scene (keys, ranges, table, start checkpoint) and exit\n"
            "  -r, --resume      resume from <out>.ckpt\n"
            "  -t, --threads N   OpenMP threads (default: the scene's 'threads')\n"
            "  -q, --quiet       no progress on stderr (default: the scene's 'progress')\n"
            "  Ctrl-C writes <out>.ckpt and exits with 130; rerun with -r to continue.\n"
            "  Exit status: 0 done, 1 bad scene, 2 usage, 3 failed element, non-finite result or I/O error,\n"
            "  130 interrupted.\n\n"
            "Scene file: one 'key = value' per line, '#' starts a comment; a key that would have no\n"
            "effect (a ramp key without a ramp, a parameter the law does not have) is an error.\n"
            "  %-18s %-22s %-24s %s\n", "key", "default", "range", "meaning");
    for (k = keys; k->name; k++) {
        key_range(k, rng, sizeof rng);
        fprintf(fp, "  %-18s %-22s %-24s %s\n", k->name, k->def ? k->def : k->defdoc, rng, k->doc);
    }
    fprintf(fp, "\nOutputs (as the scene asks): <out>.log (trace and one line per stage),\n"
                "  <out>_summary.txt, <out>_height.csv/.png (top surface z(x, y), colour bar),\n"
                "  <out>_amplitude.svg (amplitude/thickness vs the ramped parameter),\n"
                "  <out>.vtk or <out>_stageNNN.vtk (ParaView: J, energy density, director), <out>.ckpt.\n");
}

/* ==== the run =================================================================================== */
static volatile int g_stop = 0;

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

/* precond = auto: evaluations a stage that starts flat gets on the Fourier preconditioner before it
   goes on with the tangent (flat stages take 22-460 on the meshes here, a crease nucleating
   3000-19,000 on the Fourier blocks: docs/VALIDATION.md, "measured Fourier blocks") */
#define AUTO_TANGENT_AFTER 1000

#ifndef EIG_ITERS
/* LOBPCG iterations of the stability check (lce_fem_lowest_mode): 80-320 on flat NH slabs, ~4100
   on a relaxed-law cell near its onset (docs/VALIDATION.md) */
#define EIG_ITERS 5000
#endif

#define RECENT_N 5   /* stages whose median cost stands for the remaining ones in the time left */
typedef struct run {
    scene_t sc;
    const char *scene_path;
    lce_fem_t fem;
    int fem_ok;
    lce_material_t mat;
    lce_material_t fourier_mat; /* fourier = measured: the material its blocks are measured at (fourier_every) */
    lce_table_t *table;
    lce_fem_solve_options_t solve;
    int method;            /* the current stage's lce_fem_method */
    int tangent_on;        /* the current stage uses the tangent preconditioner (precond = tangent, or auto on a patterned start) */
    double *params;        /* stage values */
    int nstages, nload;    /* stages, of which loading */
    int stage;             /* current stage */
    stage_rec *rec;
    int nrec;
    long total_steps;      /* over all finished stages, including before a resume */
    double t_start, elapsed_before, t_last_ckpt, t_last_prog, t_stage0;
    double ckpt_cost;   /* wall time of the last checkpoint write */
    FILE *log;
    char path[1100];
    int tty;
    long steps_at_start;   /* total steps when this process started (for stop_after) */
    long prog_step;        /* step and log residual at the last progress line */
    double prog_lres;
    double *hbuf;
    int nonfinite;         /* the monitor saw a non-finite energy or residual */
    int ckpt_failed;       /* a periodic checkpoint could not be written (exit 3 at the end) */
    int frame_failed;      /* a frame could not be written (exit 3 at the end) */
    int interpolated[3];   /* start = a checkpoint of another mesh: its nodes (else 0) */
    double *mode;          /* stability = 1: the lowest mode of the last check (3 nnodes) */
    lce_fem_t fem_y;       /* presolve = y-mean: the slab one cell thick in y */
    int fem_y_ok;
    double *ymean;         /* 3 nx nyt nz: the state's mean over y (by plane parity with nyt = 2) before the presolve */
    long pre_evals;        /* the current stage's presolve: evaluations (on fem_y), -1 = none */
    double pre_fres;       /*   and its final residual */
    double recent[RECENT_N]; /* wall times of the last stages finished by this process (a ring) */
    int nrecent;
} run;

/* the stage parameter: the ramped one, or without a ramp f when the scene gives it (a mixture's
   or a relaxed cell's f), else lambda_s */
static int param_is_f(const run *R)
{
    return R->sc.ramp == RAMP_F || (R->sc.ramp == RAMP_NONE && given(&R->sc, "f"));
}

static const char *param_name(const run *R)
{
    return param_is_f(R) ? "f" : "lambda_s";
}

static void set_param_of(const run *R, lce_material_t *m, double v)
{
    if (R->sc.ramp == RAMP_F) m->f = v;
    else if (R->sc.ramp == RAMP_LAMBDA_S) m->lambda_s = v;
}

static void set_param(run *R, double v) { set_param_of(R, &R->mat, v); }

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

/* A frame of the coarsening movie: <out>_frame_NNNNN.png (frame = total steps / frame_every, so a
   resumed run continues the numbering) and a row of <out>_frames.csv: amplitude, rms and the two
   strongest Fourier modes of the height map at that moment. */
static void write_frame(run *R, long tot)
{
    const long k = tot / R->sc.frame_every, n = (long)R->fem.nx * R->fem.ny;
    const double t = R->fem.L[2];
    lce_fem_pattern_t pat;
    lce_image_map_t mp;
    char title[160], name[64];
    double mean = 0, *img = (double *)malloc((size_t)n * sizeof(double));
    long a;
    FILE *fp;
    if (!img) { R->frame_failed = 1; return; }
    lce_fem_height(&R->fem, R->hbuf);
    for (a = 0; a < n; a++) mean += R->hbuf[a] / n;
    for (a = 0; a < n; a++) img[a] = (R->hbuf[a] - mean) / t;
    memset(&mp, 0, sizeof mp);
    snprintf(title, sizeof title, "height - mean, stage %d, step %ld (total %ld)", R->stage + 1, R->fem.steps, tot);
    mp.v = img; mp.nx = R->fem.nx; mp.ny = R->fem.ny;
    mp.x1 = R->fem.L[0] / t; mp.y1 = R->fem.L[1] / t;
    mp.vmin = -R->sc.frame_range; mp.vmax = R->sc.frame_range;
    mp.title = title; mp.xlabel = "x / t"; mp.ylabel = "y / t"; mp.vlabel = "height / t";
    mp.arrow[0] = R->sc.n0[0]; mp.arrow[1] = R->sc.n0[1]; mp.arrow_label = "director n0";
    snprintf(name, sizeof name, "_frame_%05ld.png", k);
    if (lce_png_write_map(outp(R, name), &mp) != LCE_OK) R->frame_failed = 1;
    if (lce_fem_pattern(&pat, R->hbuf, R->fem.nx, R->fem.ny, R->fem.L[0], R->fem.L[1], R->sc.n0) == LCE_OK &&
        (fp = fopen(outp(R, "_frames.csv"), "a")) != NULL) {
        if (ftell(fp) == 0)
            fprintf(fp, "frame,stage,step,total_step,amplitude_over_t,rms_over_t,mx1,my1,wavelength1_over_t,angle1_deg,"
                        "mx2,my2,wavelength2_over_t,angle2_deg\n");
        fprintf(fp, "%ld,%d,%ld,%ld,%.6g,%.6g,%d,%d,%.6g,%.4g,%d,%d,%.6g,%.4g\n", k, R->stage + 1, R->fem.steps, tot,
                pat.amplitude / t, pat.rms / t, pat.mode[0].mx, pat.mode[0].my, pat.mode[0].wavelength / t,
                pat.mode[0].angle, pat.mode[1].mx, pat.mode[1].my, pat.mode[1].wavelength / t, pat.mode[1].angle);
        if (fclose(fp) != 0) R->frame_failed = 1;
    } else R->frame_failed = 1;
    free(img);
}

static lce_result save_ckpt(run *R, int mid_stage)
{
    int n = EXTRA_HEAD + REC_N * R->nrec, i;
    double t0 = now_s(), *ex = (double *)malloc((size_t)n * sizeof(double));
    lce_result r;
    if (!ex) return LCE_ERR_NOMEM;
    ex[0] = 1; ex[1] = R->stage; ex[2] = mid_stage; ex[3] = (double)R->total_steps;
    ex[4] = R->elapsed_before + (now_s() - R->t_start); ex[5] = R->nstages; ex[6] = R->nrec;
    /* the stage's solver (auto picks it at the stage start), + 100 if precond = auto took the tangent */
    ex[7] = R->method + (R->sc.precond == PRECOND_AUTO && R->tangent_on ? 100 : 0);
    for (i = 0; i < R->nrec; i++) memcpy(ex + EXTRA_HEAD + REC_N * i, &R->rec[i], REC_N * sizeof(double));
    r = lce_fem_save(&R->fem, outp(R, ".ckpt"), ex, n);
    free(ex);
    R->ckpt_cost = now_s() - t0;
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

/* the cost of a remaining stage for the time left: the median of the last RECENT_N stages this
   process finished, else the mean of all finished ones (after a resume), else unknown (-1). A
   protocol's phases differ in cost by orders (flat stages, the nucleation, creased stages; with
   the presolve the nucleation alone is most of the run): the recent stages say more about the
   next ones than all of them, and their median passes over a single outlier such as the
   nucleation (on the paper's slab the mean of all stages said 18-38 minutes after it for 13) */
static double stage_cost(const run *R)
{
    int a, b, n = R->nrecent < RECENT_N ? R->nrecent : RECENT_N;
    double v[RECENT_N];
    if (n > 0) {
        for (a = 0; a < n; a++) {   /* insertion sort of the few recent costs */
            double x = R->recent[a];
            for (b = a; b > 0 && v[b - 1] > x; b--) v[b] = v[b - 1];
            v[b] = x;
        }
        return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
    }
    return R->nrec > 0 ? (R->elapsed_before + (R->t_stage0 - R->t_start)) / R->nrec : -1;
}

static int monitor(void *ctx, lce_fem_t *fem, const lce_fem_stats_t *st)
{
    run *R = (run *)ctx;
    double t = now_s();
    long tot = R->total_steps + fem->steps;
    if (!(st->energy - st->energy == 0) || !(st->fres - st->fres == 0)) { R->nonfinite = 1; return 1; }
    if (R->log && fem->steps % R->sc.log_every == 0)
        fprintf(R->log, "  %3d %10.6f %8ld %.12e %.4e %.4e %.6f\n", R->stage + 1, R->params[R->stage],
                fem->steps, st->energy, st->kinetic, st->fres, amplitude_over_t(R, R->hbuf));
    if (R->sc.progress && t - R->t_last_prog > (R->tty ? 0.5 : 10.0)) {
        /* time left: the current stage from the decay rate of the residual towards ftol (or
           its step limit), the remaining stages at stage_cost's cost each */
        char el[32], left[32];
        double per_stage = stage_cost(R), cur_left = -1, sps, lr = log(st->fres > 0 ? st->fres : 1e-300);
        if (R->prog_step >= 0 && fem->steps > R->prog_step && t > R->t_last_prog) {
            double rate = (lr - R->prog_lres) / (double)(fem->steps - R->prog_step), rem;
            sps = (double)(fem->steps - R->prog_step) / (t - R->t_last_prog);
            rem = (double)(R->sc.max_steps - fem->steps);
            if (R->method == LCE_FEM_STATIC && fem->static_state && fem->static_state->eta_evals >= 0) {
                /* the static solver's own estimate (linear convergence of its best residual),
                   in evaluations, which are its steps */
                if (fem->static_state->eta_evals < rem) rem = fem->static_state->eta_evals;
            } else if (rate < 0) {
                double need = (lr - log(R->sc.ftol)) / -rate;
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
    if (R->sc.checkpoint && t - R->t_last_ckpt > R->sc.checkpoint_every) {
        errno = 0;
        if (save_ckpt(R, 1) != LCE_OK) { /* keep running; the exit status reports it */
            cli_err("warning: cannot write the periodic checkpoint %s: %s", R->path, strerror(errno ? errno : EIO));
            R->ckpt_failed = 1;
        }
    }
    if (R->sc.frame_every > 0 && tot % R->sc.frame_every == 0) write_frame(R, tot);
    if (R->sc.stop_after > 0 && tot - R->steps_at_start >= R->sc.stop_after) g_stop = 1;
    return g_stop;
}

static double microstructure_fraction(run *R, double far_deg)
{
    long t, nf = 0;
    double *dir, c = cos(far_deg * 3.14159265358979323846 / 180.0), nn = lce_v3_norm(R->mat.n0);
    if (!lce_law_has_director(&R->mat)) return -1;
    dir = (double *)malloc(3 * (size_t)R->fem.ntets * sizeof(double));
    if (!dir) return -2;
    if (lce_fem_element_fields(&R->fem, &R->mat, NULL, NULL, dir) != LCE_OK) { free(dir); return -2; }
    for (t = 0; t < R->fem.ntets; t++)
        if (fabs(lce_v3_dot(dir + 3 * t, R->mat.n0)) / nn < c) nf++;
    free(dir);
    return (double)nf / (double)R->fem.ntets;
}

/* range of the element volume changes J and (nodal bulk term) of the nodal ones, jr[0..3];
   0, or -2 when out of memory or an element fails. Wide element J with nodal J near 1 are the element-volume modes
   of lce.h section 8.2 (vol_element suppresses them). */
static int volume_ranges(run *R, double jr[4])
{
    long t;
    double *J = (double *)malloc((size_t)R->fem.ntets * sizeof(double));
    jr[0] = jr[2] = 1e300; jr[1] = jr[3] = -1e300;
    if (!J) return -2;
    if (lce_fem_element_fields(&R->fem, &R->mat, J, NULL, NULL) != LCE_OK) { free(J); return -2; }
    for (t = 0; t < R->fem.ntets; t++) { if (J[t] < jr[0]) jr[0] = J[t]; if (J[t] > jr[1]) jr[1] = J[t]; }
    free(J);
    if (R->fem.volumetric == LCE_FEM_VOL_NODAL && R->mat.bulk > 0)
        for (t = 0; t < R->fem.nnodes; t++) {
            if (lce_fem_node_fixed(&R->fem, t)) continue;
            if (R->fem.Jn[t] < jr[2]) jr[2] = R->fem.Jn[t];
            if (R->fem.Jn[t] > jr[3]) jr[3] = R->fem.Jn[t];
        }
    return 0;
}

static int write_fail(run *R)
{
    cli_err("cannot write %s: %s", R->path, strerror(errno ? errno : EIO));
    return 1;
}

/* the final files; 0, or 1 after a message naming each file that could not be written */
static int write_outputs(run *R)
{
    int nx = R->fem.nx, ny = R->fem.ny, i, j, bad = 0;
    double *hbuf = R->hbuf;
    if (R->sc.height) {
        cli_file cf;
        double *img = (double *)malloc((size_t)nx * ny * sizeof(double));
        lce_fem_height(&R->fem, hbuf);
        errno = 0;
        if (cli_file_open(&cf, outp(R, "_height.csv")) == 0) {
            /* one header line naming the columns: reference position and current height of the top
               surface (reference z = 0), all in the scene's length unit */
            fprintf(cf.fp, "x,y,z\n");
            for (j = 0; j < ny; j++)
                for (i = 0; i < nx; i++)
                    fprintf(cf.fp, "%.9g,%.9g,%.9e\n", i * R->fem.h[0], j * R->fem.h[1], hbuf[i + (long)nx * j]);
            if (cli_file_commit(&cf) != 0) bad |= write_fail(R);
        } else bad |= write_fail(R);
        if (!img) { cli_err("out of memory for the height map"); bad = 1; }
        else {
            /* height / t with axes in units of t, the in-plane director as an arrow */
            lce_image_map_t mp;
            char title[200];
            const double t = R->fem.L[2];
            memset(&mp, 0, sizeof mp);
            for (j = 0; j < ny; j++)
                for (i = 0; i < nx; i++) img[i + (long)nx * j] = hbuf[i + (long)nx * j] / t;
            snprintf(title, sizeof title, "top-surface height, law %s, %s = %.4g", lce_law_name(R->mat.law),
                     param_name(R), R->nrec > 0 ? R->rec[R->nrec - 1].param : (param_is_f(R) ? R->sc.f : R->sc.lambda_s));
            mp.v = img; mp.nx = nx; mp.ny = ny;
            mp.x0 = 0; mp.x1 = R->fem.L[0] / t; mp.y0 = 0; mp.y1 = R->fem.L[1] / t;
            mp.title = title; mp.xlabel = "x / t"; mp.ylabel = "y / t"; mp.vlabel = "height / t";
            mp.arrow[0] = R->sc.n0[0]; mp.arrow[1] = R->sc.n0[1]; mp.arrow_label = "director n0";
            errno = 0;
            if (lce_png_write_map(outp(R, "_height.png"), &mp) != LCE_OK) bad |= write_fail(R);
            free(img);
        }
    }
    if (R->sc.svg && R->nrec > 0) {
        double *x = (double *)malloc(2 * (size_t)R->nrec * sizeof(double)), *y = x ? x + R->nrec : NULL;
        lce_svg_series_t ser[2];
        lce_svg_plot_t pl;
        int nl, q, ns;
        char title[256];
        if (!x) { cli_err("out of memory for the amplitude plot"); bad = 1; }
        else {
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
            errno = 0;
            if (lce_svg_plot_write(outp(R, "_amplitude.svg"), &pl) != LCE_OK) bad |= write_fail(R);
            free(x);
        }
    }
    if (R->sc.vtk) {
        errno = 0;
        if (lce_fem_write_vtk(outp(R, ".vtk"), &R->fem, &R->mat) != LCE_OK) bad |= write_fail(R);
    }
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

static void summary_write(run *R, FILE *u, int full, const lce_fem_pattern_t *pat, double E, double frac,
                          const double jr[4])
{
    int q;
    double tt = R->elapsed_before + now_s() - R->t_start;
    fprintf(u, "scene: %s\nlaw: %s  mu %g  bulk %g  alpha %g  n0 (%g %g %g)\n", R->scene_path,
            lce_law_name(R->mat.law), R->mat.mu, R->mat.bulk, R->mat.alpha, R->mat.n0[0], R->mat.n0[1], R->mat.n0[2]);
    fprintf(u, "mesh: %g x %g x %g, %d x %d x %d nodes, %ld tets, top %s\n", R->fem.L[0], R->fem.L[1],
            R->fem.L[2], R->fem.nx, R->fem.ny, R->fem.nz, R->fem.ntets, R->fem.clamp_top ? "clamped" : "free");
    fprintf(u, "final %s: %.6f\n", param_name(R), R->nrec ? R->rec[R->nrec - 1].param : 0);
    fprintf(u, "amplitude/thickness: %.6f\n", pat->amplitude / R->fem.L[2]);
    fprintf(u, "rms height/thickness: %.6f\n", pat->rms / R->fem.L[2]);
    for (q = 0; q < 2; q++)
        if (pat->mode[q].power > 0)
            fprintf(u, "wave vector %d: (mx, my) = (%d, %d)  wavelength/thickness %.4f  angle to n0 %.2f deg  power %.3e\n",
                    q + 1, pat->mode[q].mx, pat->mode[q].my, pat->mode[q].wavelength / R->fem.L[2],
                    pat->mode[q].angle, pat->mode[q].power);
    fprintf(u, "energy per reference volume: %.12e\n", E / (R->fem.L[0] * R->fem.L[1] * R->fem.L[2]));
    if (frac >= 0) fprintf(u, "director microstructure: fraction of tets with director > %g deg from n0: %.4f\n", R->sc.director_far, frac);
    if (jr[1] >= jr[0]) {
        fprintf(u, "volume change J: elements %.4f .. %.4f", jr[0], jr[1]);
        if (jr[3] >= jr[2]) fprintf(u, ", free nodes %.4f .. %.4f (nodal bulk term", jr[2], jr[3]);
        if (jr[3] >= jr[2] && R->fem.vol_element > 0) fprintf(u, ", element fraction %g", R->fem.vol_element);
        fprintf(u, "%s\n", jr[3] >= jr[2] ? ")" : "");
    }
    if (R->fem.contact > 0)
        fprintf(u, "self-contact: %ld top nodes in contact, deepest penetration %.4f hz (penalty factor %g)\n",
                R->fem.ncontact, R->fem.contact_depth / R->fem.h[2], R->fem.contact);
    {
        int ij[2];
        double k = lce_fem_surface_curvature(&R->fem, ij);
        fprintf(u, "surface curvature: max |kappa| t = %.4f at top node (%d, %d); h/t = %.4f (grows like t/h at a crease and at a mesh-scale zig-zag: see the pattern-scale line)\n",
                k * R->fem.L[2], ij[0], ij[1], R->fem.h[0] / R->fem.L[2]);
        {
            /* at the pattern's scale: a smooth surface gives about the same value for both
               cut-offs, a fold grows from the first to the second */
            double t = R->fem.L[2], k2 = lce_fem_surface_curvature_smooth(&R->fem, t / 2, NULL);
            double at[2], k4 = lce_fem_surface_curvature_smooth(&R->fem, t / 4, at);
            if (k2 >= 0 && k4 >= 0)
                fprintf(u, "surface curvature, pattern scale: max |kappa| t = %.4f (wavelengths >= t/2), %.4f (>= t/4, at (%.3f, %.3f) t)\n",
                        k2 * t, k4 * t, at[0] / t, at[1] / t);
        }
    }
    onset_report(R, u, "");
    fprintf(u, "stages: %d, steps: %ld, wall time: %.1f s\n", R->nrec, R->total_steps, tt);
    for (q = 0; q < R->nrec && full; q++)
        fprintf(u, "stage %3d %s %.6f amp/t %.6f E/V %.10e steps %.0f %s\n", q + 1, param_name(R), R->rec[q].param,
                R->rec[q].amp, R->rec[q].epv, R->rec[q].steps, R->rec[q].conv == 2 ? "converged-energy" : R->rec[q].conv ? "converged" : "not-converged");
}

/* the output prefix must name files in a directory: its directories are created (mkdir -p) and
   must be directories; the prefix itself must not be an existing file or directory
   ("out = /dev/null" would write /dev/null.log, ...). 0, or -1 after a message. */
static int prepare_out(const run *R)
{
    const char *out = R->sc.out;
    int ln = given(&R->sc, "out");
    char where[1200];
    size_t n = strlen(out);
    if (ln) snprintf(where, sizeof where, "%s:%d: out = '%s'", R->scene_path, ln, out);
    else snprintf(where, sizeof where, "%s: output prefix '%s' (from the scene name)", R->scene_path, out);
    if (n == 0 || out[n - 1] == '/') { cli_err("%s: a prefix such as out/run1 is needed, not a directory", where); return -1; }
#ifdef HAVE_POSIX
    {
        char dir[1100];
        struct stat st;
        size_t k;
        memcpy(dir, out, n + 1);
        for (k = 1; k < n; k++)
            if (dir[k] == '/') {
                dir[k] = '\0';
                if (stat(dir, &st) == 0) {
                    if (!S_ISDIR(st.st_mode)) { cli_err("%s: '%s' is not a directory", where, dir); return -1; }
                } else if (mkdir(dir, 0777) != 0 && errno != EEXIST) {
                    cli_err("%s: cannot create directory '%s': %s", where, dir, strerror(errno));
                    return -1;
                }
                dir[k] = '/';
            }
        if (stat(out, &st) == 0) {
            cli_err("%s: names an existing %s; out is a prefix of file names (e.g. out/run1)", where,
                    S_ISDIR(st.st_mode) ? "directory" : "file");
            return -1;
        }
    }
#endif
    return 0;
}

/* stage values of the protocol */
static int make_stages(run *R)
{
    const scene_t *s = &R->sc;
    int q;
    if (s->ramp == RAMP_NONE) {
        R->nstages = R->nload = 1;
        R->params = (double *)malloc(sizeof(double));
        if (!R->params) return -1;
        R->params[0] = param_is_f(R) ? R->mat.f : R->mat.lambda_s;
    } else {
        double fr = s->ramp_from, to = s->ramp_to, st = s->ramp_step;
        long nl = stage_count(fr, to, st), nu = s->unload ? stage_count(to, s->unload_to, st) : 0;
        double dl = to > fr ? 1 : -1, du = s->unload_to > to ? 1 : -1;
        if (nl < 1 || nu < 0 || nl + nu + 1 > MAX_STAGES) return -1; /* excluded by scene_resolve */
        R->nload = (int)nl + 1;
        R->nstages = (int)(nl + 1 + nu);
        R->params = (double *)malloc((size_t)R->nstages * sizeof(double));
        if (!R->params) return -1;
        for (q = 0; q <= nl; q++) {
            double v = fr + dl * q * st;
            R->params[q] = (dl > 0 ? v > to : v < to) || q == nl ? to : v;
        }
        for (q = 1; q <= nu; q++) {
            double v = to + du * q * st;
            R->params[nl + q] = (du > 0 ? v > s->unload_to : v < s->unload_to) || q == nu ? s->unload_to : v;
        }
    }
    R->rec = (stage_rec *)calloc((size_t)R->nstages, sizeof(stage_rec));
    return R->rec ? 0 : -1;
}

/* the material from the scene (and its table); 0, or an exit status after a message */
static int make_material(run *R)
{
    scene_t *s = &R->sc;
    const char *what = NULL;
    char err[600];
    lce_result r;
    R->mat = scene_material(s);
    if (s->law == LCE_LAW_R1 || s->law == LCE_LAW_R2) {
        int lt = given(s, "table");
        r = cli_tab_load(&R->table, s->table, err, sizeof err);
        if (r != LCE_OK) { cli_err("%s:%d: table '%s': %s", R->scene_path, lt, s->table, err[0] ? err : lce_result_string(r)); return CLI_INPUT; }
        r = lce_tab_material(&R->mat, R->table, 0);
        if (r != LCE_OK) { cli_err("%s:%d: table '%s': %s", R->scene_path, lt, s->table, lce_result_string(r)); return CLI_INPUT; }
        if ((int)R->mat.law != s->law) {
            cli_err("%s:%d: law = %s, but table '%s' is of order %s", R->scene_path, given(s, "law"),
                    choice_name(ch_law, s->law), s->table, lce_law_name(R->mat.law));
            return CLI_INPUT;
        }
        /* the table fixes lambda_s and alpha: a different value in the scene is an error */
        if (given(s, "lambda_s") && fabs(s->lambda_s - R->mat.lambda_s) > 1e-12 * R->mat.lambda_s) {
            cli_err("%s:%d: lambda_s = %g, but table '%s' was built for lambda_s = %g", R->scene_path,
                    given(s, "lambda_s"), s->lambda_s, s->table, R->mat.lambda_s);
            return CLI_INPUT;
        }
        if (given(s, "alpha") && fabs(s->alpha - R->mat.alpha) > 1e-12 * (R->mat.alpha > 1 ? R->mat.alpha : 1)) {
            cli_err("%s:%d: alpha = %g, but table '%s' was built for alpha = %g", R->scene_path,
                    given(s, "alpha"), s->alpha, s->table, R->mat.alpha);
            return CLI_INPUT;
        }
    }
    if (lce_material_check(&R->mat, &what) != LCE_OK) { /* the key table's ranges should exclude this */
        cli_err("%s: material: %s", R->scene_path, what ? what : "invalid");
        return CLI_INPUT;
    }
    return CLI_OK;
}

/* every number of the stage must be finite (a scene with mu = 1e300 overflows the energy) */
static int stage_finite(const lce_fem_stats_t *st, double amp)
{
    return st->energy - st->energy == 0 && st->fres - st->fres == 0 && amp - amp == 0;
}

static void nonfinite_msg(const run *R, int stage)
{
    const scene_t *s = &R->sc;
    cli_err("%s: stage %d: the energy or the forces are not finite (mu = %g, bulk = %g, lengths %g x %g x %g%s): "
            "the scene's numbers are outside what double precision can represent",
            R->scene_path, stage + 1, s->mu, s->bulk, s->L[0], s->L[1], s->L[2],
            given(s, "mu") ? "" : "; mu is the default 1");
}

static void run_free(run *R)
{
    if (R->log) fclose(R->log);
    R->log = NULL;
    free(R->hbuf); free(R->params); free(R->rec); free(R->mode); free(R->ymean);
    R->hbuf = NULL; R->params = NULL; R->rec = NULL; R->mode = NULL; R->ymean = NULL;
    if (R->fem_ok) lce_fem_free(&R->fem);
    if (R->fem_y_ok) lce_fem_free(&R->fem_y);
    R->fem_ok = R->fem_y_ok = 0;
    if (R->table) lce_tab_free(R->table);
    R->table = NULL;
}

/* resume: restore the protocol state saved with the checkpoint; 0, or an exit status */
static int resume_from(run *R, int *mid)
{
    double ex[EXTRA_HEAD], *all;
    int nex = 0, a;
    lce_result r = lce_fem_load(&R->fem, outp(R, ".ckpt"), ex, EXTRA_HEAD, &nex);
    if (r != LCE_OK || nex < EXTRA_HEAD || ex[0] != 1 || !(ex[2] == 0 || ex[2] == 1 || ex[2] == 2) || ex[5] != R->nstages || !(ex[1] >= 0 && ex[1] <= R->nstages) ||
        !(ex[6] >= 0 && ex[6] <= R->nstages) || nex != EXTRA_HEAD + REC_N * (int)ex[6]) {
        cli_err("cannot resume from %s: %s", R->path,
                r == LCE_ERR_IO ? strerror(errno ? errno : ENOENT) : r != LCE_OK ? lce_result_string(r) : "written by a different scene/protocol");
        return r == LCE_ERR_IO ? CLI_FAIL : CLI_INPUT;
    }
    all = (double *)malloc((size_t)nex * sizeof(double));
    if (!all) { cli_err("out of memory"); return CLI_FAIL; }
    r = lce_fem_load(&R->fem, R->path, all, nex, &nex);
    if (r != LCE_OK) { free(all); cli_err("cannot resume from %s: %s", R->path, lce_result_string(r)); return CLI_FAIL; }
    R->stage = (int)ex[1]; *mid = (int)ex[2]; R->total_steps = (long)ex[3];
    R->elapsed_before = ex[4]; R->nrec = (int)ex[6];
    R->method = LCE_FEM_DAMPED;
    R->tangent_on = R->sc.precond == PRECOND_TANGENT || ex[7] >= 100;
    if (ex[7] >= 100) ex[7] -= 100;
    for (a = 0; ch_solver[a].name; a++) /* any solver of the table (a new one needs no change here) */
        if (ch_solver[a].value != SOLVER_AUTO && ex[7] == ch_solver[a].value) R->method = ch_solver[a].value;
    if (R->method != ex[7]) { free(all); cli_err("cannot resume from %s: it names an unknown solver (%g)", R->path, ex[7]); return CLI_INPUT; }
    for (a = 0; a < R->nrec; a++) memcpy(&R->rec[a], all + EXTRA_HEAD + REC_N * a, REC_N * sizeof(double));
    free(all);
    if (R->stage >= R->nstages) fprintf(stderr, "lce-fem: %s: the run was complete; writing its outputs again\n", R->path);
    else fprintf(stderr, "lce-fem: resuming %s at stage %d/%d%s\n", R->path, R->stage + 1, R->nstages, *mid ? " (mid-stage)" : "");
    return CLI_OK;
}

/* the stage's step budget counts from its start: a resumed stage, or one solved again after a
   saddle escape, keeps what is left */
static long stage_budget(const run *R)
{
    return R->sc.max_steps - R->fem.steps > 0 ? R->sc.max_steps - R->fem.steps : 0;
}

/* lce_fem_solve_options_t.tangent for a stage on the tangent: its y-modes (-1: all) */
static int tangent_arg(const run *R)
{
    return R->sc.tangent_modes > 0 ? R->sc.tangent_modes : -1;
}

/* precond = auto, a static stage that started flat and has not switched to the tangent yet */
static int auto_fourier_phase(const run *R)
{
    return R->sc.precond == PRECOND_AUTO && !R->tangent_on && R->method == LCE_FEM_STATIC;
}

/* the strongest surface wave of the stability check's mode (R->mode): the Fourier mode of its
   top nodes' vertical displacements, which tells which wave of the cell is soft */
static lce_result mode_wave(const run *R, lce_fem_mode_t *w)
{
    const long n = (long)R->fem.nx * R->fem.ny, top = n * (R->fem.nz - 1);
    double *hz = (double *)malloc((size_t)n * sizeof(double));
    lce_fem_pattern_t pat;
    lce_result r;
    long a;
    if (!hz) return LCE_ERR_NOMEM;
    for (a = 0; a < n; a++) hz[a] = R->mode[3 * (top + a) + 2];
    r = lce_fem_pattern(&pat, hz, R->fem.nx, R->fem.ny, R->fem.L[0], R->fem.L[1], R->mat.n0);
    free(hz);
    *w = pat.mode[0];
    return r;
}

/* a checkpoint at a stage's end: always when writing it is cheap, else when checkpoint_every has
   passed or at most 1/CKPT_SHARE of the wall time since the last one would go to writing it. On the
   paper's slab a checkpoint is 750 MB and takes 4.4-5.2 s to write, about a flat stage's solve; at
   every stage end that was a third of the flat stages' time. Nothing is lost by skipping it: a
   failure or Ctrl-C writes the state it stops in, and the periodic checkpoint still runs. */
#define CKPT_CHEAP 0.1
#define CKPT_SHARE 20
static int stage_end_ckpt_due(const run *R)
{
    double since = now_s() - R->t_last_ckpt;
    return R->ckpt_cost < CKPT_CHEAP || since > R->sc.checkpoint_every || since > CKPT_SHARE * R->ckpt_cost ||
           R->stage >= R->nstages;
}

/* presolve = y-mean. A state uniform along y is an equilibrium of the full slab exactly when it is
   one of the slab one cell thick in y with the same nx, nz and spacings: around every node of a
   y-column lie that thin slab's tetrahedra, displaced alike, so the forces are its forces. The
   mirrored split alternates its cells along y, so there the thin slab is two cells thick (one
   period of the split; ny even) and "uniform" means of period two cells. On such states (the NH
   crease under lambda_s along n0 = x: its creases run along y) a stage is a problem of nx nz nodes,
   not nx ny nz. So each stage first solves the thin slab from the y-mean of the state, at 1/ny of
   the cost per evaluation, and the state's mean is replaced by that solution while its variation
   along y is kept. The full slab's solve then starts converged where the state is uniform along y
   (one evaluation: lce_fem_minimize builds no preconditioner for a converged start), and corrects
   the rest where it is not (the noise's variation along y, a crease that is not straight); it alone
   decides convergence. What the presolve cannot do is leave the y-uniform states: a y-uniform
   equilibrium that is unstable to variations along y stays, as it would in the full slab's solve
   from an exactly y-uniform start (stability = 1 checks it). On the mirrored split with ny odd (the
   paper's 151) the full slab has a seam where two cells of one parity meet: there the thin slab's
   solution is a start, not the equilibrium, and measured it does not pay (ny = 5: the creased
   unloading stages took 5560 evaluations with it, 4001 without), so that is an error. Measured:
   docs/VALIDATION.md, "presolve". */
#define PRESOLVE_FTOL 0.1  /* the thin slab to ftol/10: the full slab then starts below ftol */

static int presolve_monitor(void *ctx, lce_fem_t *fem, const lce_fem_stats_t *st)
{
    run *R = (run *)ctx;
    double t = now_s();
    if (!(st->energy - st->energy == 0) || !(st->fres - st->fres == 0)) { R->nonfinite = 1; return 1; }
    if (R->sc.progress && t - R->t_last_prog > (R->tty ? 0.5 : 10.0)) {
        /* time left: this and the remaining stages at stage_cost's cost each */
        char el[32], left[32];
        double per_stage = stage_cost(R);
        fmt_time(el, sizeof el, R->elapsed_before + t - R->t_start);
        fmt_time(left, sizeof left, per_stage > 0 ? per_stage * (R->nstages - R->stage) : -1);
        fprintf(stderr, "%sstage %d/%d %s=%.4f presolve (y-mean, %d x %d x %d) step %ld  res %.2e  elapsed %s  left ~%s   %s",
                R->tty ? "\r" : "", R->stage + 1, R->nstages, param_name(R), R->params[R->stage], fem->nx, fem->ny, fem->nz,
                fem->steps, st->fres, el, left, R->tty ? "" : "\n");
        fflush(stderr);
        R->t_last_prog = t;
    }
    return g_stop;
}

/* the presolve of the current stage: LCE_OK or LCE_ERR_NOCONV (R->fem.u moved by the thin slab's
   solution), LCE_ERR_INTERRUPTED (nothing moved), or another failure of the thin slab (nothing
   moved) */
static lce_result presolve_y(run *R, lce_fem_stats_t *st)
{
    lce_fem_t *Y = &R->fem_y, *F = &R->fem;
    lce_fem_solve_options_t o = R->solve;
    const int nx = F->nx, ny = F->ny, nz = F->nz, nyt = F->split == LCE_FEM_SPLIT_KUHN ? 1 : 2;
    lce_result r;
    int i, j, k, c, jt;
    if (!R->fem_y_ok) {
        lce_fem_mesh_options_t mo = scene_mesh_options(&R->sc);
        mo.n[1] = nyt;
        mo.L[1] = F->L[1] * nyt / ny;
        if (!R->ymean) R->ymean = (double *)malloc(3 * (size_t)nx * nyt * nz * sizeof(double));
        if (!R->ymean) return LCE_ERR_NOMEM;
        if ((r = lce_fem_create(Y, &mo)) != LCE_OK) return r;
        R->fem_y_ok = 1;
    }
    memcpy(Y->Fbar, F->Fbar, sizeof Y->Fbar);
    lce_fem_solver_reset(Y);
    /* ymean is indexed by the thin slab's nodes: the mean over the planes j = jt mod nyt */
    for (k = 0; k < nz; k++)
        for (jt = 0; jt < nyt; jt++)
            for (i = 0; i < nx; i++) {
                double *m = R->ymean + 3 * lce_fem_node(Y, i, jt, k);
                m[0] = m[1] = m[2] = 0;
                for (j = jt; j < ny; j += nyt)
                    for (c = 0; c < 3; c++) m[c] += F->u[3 * lce_fem_node(F, i, j, k) + c];
                for (c = 0; c < 3; c++) m[c] /= ny / nyt;
            }
    memcpy(Y->u, R->ymean, 3 * (size_t)Y->nnodes * sizeof(double));
    o.method = LCE_FEM_STATIC;
    o.fourier_keep = 0;   /* the thin slab's state is not checkpointed: its blocks at each call */
    o.fourier_material = NULL;
    o.ftol = R->sc.ftol * PRESOLVE_FTOL;
    o.max_steps = R->sc.max_steps;
    o.monitor = presolve_monitor;
    o.monitor_ctx = R;
    o.tangent = R->tangent_on ? 1 : 0;
    if (!R->tangent_on && R->sc.precond == PRECOND_AUTO && AUTO_TANGENT_AFTER < o.max_steps) o.max_steps = AUTO_TANGENT_AFTER;
    r = lce_fem_relax(Y, &R->mat, &o, st);
    if (r == LCE_ERR_NOCONV && !o.tangent && R->sc.precond == PRECOND_AUTO && Y->steps < R->sc.max_steps) {
        o.tangent = 1; /* as on the full slab: a crease nucleating goes on with the tangent */
        o.max_steps = R->sc.max_steps - Y->steps;
        r = lce_fem_relax(Y, &R->mat, &o, st);
    }
    if (R->sc.progress && R->tty) fprintf(stderr, "\n");
    if (r != LCE_OK && r != LCE_ERR_NOCONV) return r;
    R->pre_evals = Y->steps;
    R->pre_fres = st->fres;
    for (k = 0; k < nz; k++)
        for (jt = 0; jt < nyt; jt++)
            for (i = 0; i < nx; i++) {
                long a = 3 * lce_fem_node(Y, i, jt, k);
                double d[3];
                for (c = 0; c < 3; c++) d[c] = Y->u[a + c] - R->ymean[a + c];
                for (j = jt; j < ny; j += nyt)
                    for (c = 0; c < 3; c++) F->u[3 * lce_fem_node(F, i, j, k) + c] += d[c];
            }
    return r;
}

/* does stage s start with the scene's noise? The first always; a later loading stage with
   noise_each_stage = 1, or = flat (2) when it starts flat */
static int noise_due(run *R, int s)
{
    if (!(R->sc.noise > 0)) return 0;
    if (s == 0) return 1;
    if (s >= R->nload || R->sc.noise_each_stage == 0) return 0;
    return R->sc.noise_each_stage == 1 || amplitude_over_t(R, R->hbuf) <= R->sc.pattern_threshold;
}

/* run the stages from R->stage; CLI_OK, or an exit status after a message */
static int run_stages(run *R, int mid)
{
    int s;
    lce_result r;
    lce_fem_pattern_t pat;
    for (s = R->stage; s < R->nstages; s++) {
        lce_fem_stats_t st;
        lce_fem_stability_t stab;
        lce_fem_mode_t eig_wave;
        double t0 = now_s(), ampt;
        int nesc, stab_done, do_pre;
        R->stage = s;
        R->t_stage0 = t0;
        R->prog_step = -1;
        set_param(R, R->params[s]);
        do_pre = R->sc.presolve && mid != 1;   /* mid 2: interrupted in the presolve */
        R->pre_evals = -1;
        if (!mid) {
            lce_fem_solver_reset(&R->fem);
            if (s == 0) {
                int w;
                for (w = 0; w < R->sc.nwave; w++)
                    lce_fem_perturb_wave(&R->fem, R->sc.wave_amp * R->fem.L[2], R->sc.wave_ij[2 * w], R->sc.wave_ij[2 * w + 1]);
            }
            if (noise_due(R, s)) {
                lce_rng_t rng;
                lce_rng_split(&rng, (uint64_t)R->sc.seed, (uint64_t)s);
                lce_fem_perturb(&R->fem, R->sc.noise * R->fem.h[2], &rng);
            }
            /* auto: the static solver reaches a flat equilibrium in tens of times fewer force
               evaluations than damped dynamics, but not a creased one (its preconditioner is the
               homogeneous slab's), where damped dynamics is as good (make bench: bench_static).
               With self-contact the static solver throughout: damped dynamics chatters on the
               contacts of a fold (residual stuck near 1e-2 on 60 x 1 x 61, docs/VALIDATION.md).
               With precond = tangent static throughout: on a creased stage it takes 4-30x fewer
               evaluations than damped dynamics (make bench, docs/VALIDATION.md). precond = auto:
               static throughout, the tangent once the stage starts patterned (on a flat stage
               the Fourier blocks alone are cheaper: docs/VALIDATION.md, "measured Fourier blocks") */
            int flat = amplitude_over_t(R, R->hbuf) <= R->sc.pattern_threshold;
            R->method = R->sc.solver != SOLVER_AUTO ? R->sc.solver
                        : (flat || R->fem.contact > 0 || R->sc.precond || R->sc.presolve) ? LCE_FEM_STATIC : LCE_FEM_DAMPED;
            R->tangent_on = R->sc.precond == PRECOND_TANGENT || (R->sc.precond == PRECOND_AUTO && !flat);
        }
        R->solve.method = (lce_fem_method)R->method;
        R->solve.tangent = R->tangent_on ? tangent_arg(R) : 0;
        R->solve.fourier_measured = R->sc.fourier;
        if (R->sc.fourier) {
            /* the blocks of the material at stage s - s mod fourier_every, kept by the static
               solver while that material stays (resumes included: lce.h packs their identity) */
            R->fourier_mat = R->mat;
            set_param_of(R, &R->fourier_mat, R->params[s - s % R->sc.fourier_every]);
            R->solve.fourier_keep = 1;
            R->solve.fourier_material = &R->fourier_mat;
        }
        R->solve.max_steps = stage_budget(R);
        if (auto_fourier_phase(R) && R->fem.steps < AUTO_TANGENT_AFTER && AUTO_TANGENT_AFTER - R->fem.steps < R->solve.max_steps)
            R->solve.max_steps = AUTO_TANGENT_AFTER - R->fem.steps;
        mid = 0;
        nesc = 0; stab_done = 0;
        if (do_pre) {
            lce_fem_stats_t sy;
            r = presolve_y(R, &sy);
            if (r == LCE_ERR_INTERRUPTED && R->nonfinite) { nonfinite_msg(R, s); return CLI_FAIL; }
            if (r == LCE_ERR_INTERRUPTED) {
                lce_result w = save_ckpt(R, 2);
                cli_err("interrupted at stage %d/%d (%s = %.4f) in the presolve; %s %s; resume with: lce-fem -r %s",
                        s + 1, R->nstages, param_name(R), R->params[s],
                        w == LCE_OK ? "checkpoint written to" : "COULD NOT WRITE", R->path, R->scene_path);
                if (R->log) fprintf(R->log, "# interrupted at stage %d in the presolve\n", s + 1);
                return w == LCE_OK ? CLI_INTERRUPTED : CLI_FAIL;
            }
            if (r == LCE_ERR_NOMEM) { cli_err("out of memory (presolve)"); return CLI_FAIL; }
            if (r != LCE_OK && r != LCE_ERR_NOCONV)  /* the full slab's solve starts where the stage did */
                fprintf(stderr, "lce-fem: stage %d (%s = %.4f): the presolve failed (%s, element %ld of the %d x %d x %d slab); "
                                "solving the full slab from the stage's start\n",
                        s + 1, param_name(R), R->params[s], lce_result_string(r), R->fem_y.fail.tet, R->fem_y.nx, R->fem_y.ny, R->fem_y.nz);
            else {
                lce_fem_solver_reset(&R->fem);
                if (R->sc.precond == PRECOND_AUTO && !R->tangent_on && amplitude_over_t(R, R->hbuf) > R->sc.pattern_threshold) {
                    R->tangent_on = 1;   /* the presolve creased the slab: the full solve on the tangent */
                    R->solve.tangent = tangent_arg(R);
                    R->solve.max_steps = stage_budget(R);
                }
            }
        }
    solve_stage:
        r = lce_fem_relax(&R->fem, &R->mat, &R->solve, &st);
        if (R->sc.progress && R->tty) fprintf(stderr, "\n");
        if (r == LCE_ERR_INTERRUPTED && R->nonfinite) { nonfinite_msg(R, s); return CLI_FAIL; }
        if (r == LCE_ERR_INTERRUPTED) {
            lce_result w = save_ckpt(R, 1);
            cli_err("interrupted at stage %d/%d (%s = %.4f, step %ld); %s %s; resume with: lce-fem -r %s",
                    s + 1, R->nstages, param_name(R), R->params[s], R->fem.steps,
                    w == LCE_OK ? "checkpoint written to" : "COULD NOT WRITE", R->path, R->scene_path);
            if (R->log) fprintf(R->log, "# interrupted at stage %d step %ld\n", s + 1, R->fem.steps);
            return w == LCE_OK ? CLI_INTERRUPTED : CLI_FAIL;
        }
        if (r == LCE_ERR_INVERTED || r == LCE_ERR_NAN || r == LCE_ERR_RANGE) {
            const lce_fem_failure_t *fl = &R->fem.fail;
            lce_result w = save_ckpt(R, 1);
            if (r == LCE_ERR_NAN && R->fem.steps == 0) { nonfinite_msg(R, s); return CLI_FAIL; }
            cli_err("stage %d (%s = %.4f) step %ld: element %ld (cuboid %d,%d,%d; nodes %d %d %d %d) failed: %s, J = %.6g\n"
                    "  %s written to %s%s",
                    s + 1, param_name(R), R->params[s], R->fem.steps, fl->tet, fl->cell[0], fl->cell[1], fl->cell[2],
                    fl->node[0], fl->node[1], fl->node[2], fl->node[3], lce_result_string(fl->why), fl->J,
                    R->fem.steps > 0 ? "last good state" : "the starting state (it fails already: no earlier state)",
                    R->path, w == LCE_OK ? "" : " (FAILED)");
            if (lce_fem_write_vtk(outp(R, "_fail.vtk"), &R->fem, &R->mat) == LCE_OK)
                fprintf(stderr, "  and %s (ParaView)\n", R->path);
            fprintf(stderr, "  try a smaller dt_factor, a smaller ramp_step, or solver = damped\n");
            if (R->log) fprintf(R->log, "# FAILED at stage %d step %ld: element %ld %s J=%g\n", s + 1, R->fem.steps, fl->tet, lce_result_string(fl->why), fl->J);
            return CLI_FAIL;
        }
        if (r != LCE_OK && r != LCE_ERR_NOCONV) {
            cli_err("stage %d: %s", s + 1, lce_result_string(r));
            return CLI_FAIL;
        }
        if (r == LCE_ERR_NOCONV && auto_fourier_phase(R) && R->fem.steps >= AUTO_TANGENT_AFTER && stage_budget(R) > 0) {
            /* precond = auto: a stage that started flat and has not converged in AUTO_TANGENT_AFTER
               evaluations (a crease nucleating) goes on with the tangent */
            R->tangent_on = 1;
            R->solve.tangent = tangent_arg(R);
            R->solve.max_steps = stage_budget(R);
            goto solve_stage;
        }
        ampt = amplitude_over_t(R, R->hbuf);
        if (!stage_finite(&st, ampt)) { nonfinite_msg(R, s); return CLI_FAIL; }
        if (R->sc.stability) {
            /* is the equilibrium a minimum? A static solve stops at a saddle as readily (a flat
               state just past its instability); saddle_escape pushes along the unstable mode and
               solves again, at most 3 times per stage (lce.h 8.3b, STABILITY) */
            lce_result q;
            memset(R->mode, 0, 3 * (size_t)R->fem.nnodes * sizeof(double));  /* deterministic start */
            q = lce_fem_lowest_mode(&R->fem, &R->mat, NULL, 1e-2, EIG_ITERS, R->mode, &stab);
            if (q == LCE_ERR_NOMEM) { cli_err("out of memory (stability check)"); return CLI_FAIL; }
            if (q != LCE_OK)   /* a difference quotient hit an inverted element: the stage stands */
                fprintf(stderr, "lce-fem: stage %d (%s = %.4f): stability check skipped: %s (element %ld, J = %.3g)\n", s + 1,
                        param_name(R), R->params[s], lce_result_string(q), R->fem.fail.tet, R->fem.fail.J);
            stab_done = q == LCE_OK;
            if (stab_done && mode_wave(R, &eig_wave) != LCE_OK) { cli_err("out of memory (surface pattern)"); return CLI_FAIL; }
            if (stab_done && !(stab.lambda < 0) && !stab.converged)
                fprintf(stderr, "lce-fem: stage %d (%s = %.4f): the stability check stopped unconverged after %d iterations "
                                "(lowest eigenvalue <= %.4g mu/t^2, bound %.2g): the state may still be a saddle\n",
                        s + 1, param_name(R), R->params[s], stab.iters, stab.lambda, stab.bound);
            if (stab_done && stab.lambda < 0)
                fprintf(stderr, "lce-fem: stage %d (%s = %.4f): the equilibrium is a saddle (lowest stiffness eigenvalue %.4g mu/t^2, "
                                "its surface wave (%d,%d) at %.1f deg to n0)%s\n",
                        s + 1, param_name(R), R->params[s], stab.lambda, eig_wave.mx, eig_wave.my, eig_wave.angle,
                        R->sc.saddle_escape > 0 && nesc < 3 && r == LCE_OK ? "; pushing along its mode and solving again" : "");
            if (stab_done && stab.lambda < 0 && R->sc.saddle_escape > 0 && nesc < 3 && r == LCE_OK) {
                long a, i;
                for (a = 0; a < R->fem.nnodes; a++)
                    for (i = 3 * a; i < 3 * a + 3; i++) R->fem.u[i] += R->sc.saddle_escape * R->fem.h[2] * R->mode[i];
                if (R->fem.static_state) lce_fem_static_reset(R->fem.static_state);
                memset(R->fem.v, 0, 3 * (size_t)R->fem.nnodes * sizeof(double));
                R->solve.max_steps = stage_budget(R);
                nesc++;
                goto solve_stage;
            }
        }
        R->total_steps += R->fem.steps;
        R->rec[R->nrec].param = R->params[s];
        R->rec[R->nrec].amp = ampt;
        R->rec[R->nrec].epv = st.energy / (R->fem.L[0] * R->fem.L[1] * R->fem.L[2]);
        R->rec[R->nrec].steps = (double)R->fem.steps;
        R->rec[R->nrec].conv = r != LCE_OK ? 0 : st.converged == 2 ? 2 : 1;  /* 2: on etol */
        R->rec[R->nrec].fres = st.fres;
        R->nrec++;
        if (lce_fem_pattern(&pat, R->hbuf, R->fem.nx, R->fem.ny, R->fem.L[0], R->fem.L[1], R->mat.n0) != LCE_OK) {
            cli_err("out of memory (surface pattern)");
            return CLI_FAIL;
        }
        if (R->log) {
            char pre[160] = "";
            if (R->tangent_on) {
                /* the y-modes the last build took: fewer than asked where their factorisations
                   exceed the build's cost cap (lce.h 8.3b; the paper's slab: one) */
                const lce_fem_static_t *fs = R->fem.static_state;
                int all = R->fem.ny / 2 + 1, ask = R->sc.tangent_modes > 0 && R->sc.tangent_modes < all ? R->sc.tangent_modes : all;
                int got = fs && fs->ntan > 0 ? fs->ntanq : ask;   /* no build: a start that was converged */
                if (got == 1 && ask == 1) snprintf(pre, sizeof pre, " precond=tangent");
                else if (got == all) snprintf(pre, sizeof pre, " precond=tangent modes=all");
                else if (got == ask) snprintf(pre, sizeof pre, " precond=tangent modes=%d", got);
                else snprintf(pre, sizeof pre, " precond=tangent modes=%d/%d", got, ask);
            }
            if (R->sc.fourier && R->method == LCE_FEM_STATIC) snprintf(pre + strlen(pre), sizeof pre - strlen(pre), " fourier=measured");
            if (R->pre_evals >= 0)
                snprintf(pre + strlen(pre), sizeof pre - strlen(pre), " presolve_evals=%ld presolve_res=%.2e", R->pre_evals, R->pre_fres);
            char stb[160] = "", esc[24] = "";
            if (nesc) snprintf(esc, sizeof esc, " escaped=%d", nesc);
            if (stab_done)
                snprintf(stb, sizeof stb, " lowest_eig=%.6e bound=%.1e eig_evals=%ld eig_wave=(%d,%d) eig_angle=%.1f%s%s", stab.lambda,
                         stab.bound, stab.evals, eig_wave.mx, eig_wave.my, eig_wave.angle, stab.converged ? "" : " eig_unconverged", esc);
            fprintf(R->log, "stage %d %s=%.6f %s %s steps=%ld evals=%ld E/V=%.12e amp/t=%.6f res=%.2e wave: lambda/t=%.3f angle=%.1f deg (%d,%d) "
                            "time=%.1fs%s%s wave2=(%d,%d) power2/power1=%.4f\n",
                    s + 1, param_name(R), R->params[s], choice_name(ch_solver, R->method),
                    r != LCE_OK ? "NOT-CONVERGED" : st.converged == 2 ? "converged-energy" : "converged", R->fem.steps,
                    R->fem.steps + (R->method == LCE_FEM_STATIC ? 0 : 1), /* the static solver counts evaluations as steps */
                    R->rec[R->nrec - 1].epv, ampt, st.fres, pat.mode[0].wavelength / R->fem.L[2], pat.mode[0].angle,
                    pat.mode[0].mx, pat.mode[0].my, now_s() - t0, pre, stb, pat.mode[1].mx, pat.mode[1].my,
                    pat.mode[0].power > 0 ? pat.mode[1].power / pat.mode[0].power : 0.0);
            fflush(R->log);
        }
        if (r == LCE_ERR_NOCONV)
            fprintf(stderr, "lce-fem: stage %d (%s = %.4f) not converged in %ld steps (res %.2e > ftol %g; max_steps = %ld):\n"
                            "  the next stage starts from this state; raise max_steps for an equilibrated stage\n", s + 1,
                    param_name(R), R->params[s], R->fem.steps, st.fres, R->sc.ftol, R->sc.max_steps);
        if (R->sc.vtk == 2) {
            char suf[32];
            snprintf(suf, sizeof suf, "_stage%03d.vtk", s + 1);
            errno = 0;
            if (lce_fem_write_vtk(outp(R, suf), &R->fem, &R->mat) != LCE_OK) { write_fail(R); return CLI_FAIL; }
        }
        R->recent[R->nrecent++ % RECENT_N] = now_s() - t0;
        R->stage = s + 1;
        if (R->sc.checkpoint && stage_end_ckpt_due(R)) {
            lce_fem_solver_reset(&R->fem); /* the next stage starts from rest */
            errno = 0;
            if (save_ckpt(R, 0) != LCE_OK) { write_fail(R); return CLI_FAIL; }
        }
        if (g_stop) {
            errno = 0;
            if (save_ckpt(R, 0) != LCE_OK) { write_fail(R); return CLI_FAIL; }
            cli_err("interrupted after stage %d; checkpoint %s; resume with -r", s + 1, R->path);
            return CLI_INTERRUPTED;
        }
    }
    return CLI_OK;
}

static int finish(run *R)
{
    double E = 0, frac = -1, jr[4];
    lce_fem_pattern_t pat;
    int rc = CLI_OK;
    if (lce_fem_forces(&R->fem, &R->mat, R->fem.u, NULL, &E) != LCE_OK || !(E - E == 0)) { nonfinite_msg(R, R->nstages - 1); return CLI_FAIL; }
    amplitude_over_t(R, R->hbuf);
    if (lce_fem_pattern(&pat, R->hbuf, R->fem.nx, R->fem.ny, R->fem.L[0], R->fem.L[1], R->mat.n0) != LCE_OK) {
        cli_err("out of memory (surface pattern)");
        return CLI_FAIL;
    }
    if (write_outputs(R)) rc = CLI_FAIL;
    if (lce_law_has_director(&R->mat)) frac = microstructure_fraction(R, R->sc.director_far);
    if (frac < -1.5) { cli_err("out of memory (director fields)"); rc = CLI_FAIL; frac = -1; }
    if (volume_ranges(R, jr) != 0) { cli_err("cannot compute the element volume changes (out of memory or a failed element)"); rc = CLI_FAIL; }
    summary_write(R, stdout, 0, &pat, E, frac, jr);
    if (R->sc.summary) {
        cli_file cf;
        errno = 0;
        if (cli_file_open(&cf, outp(R, "_summary.txt")) != 0) rc = write_fail(R) ? CLI_FAIL : rc;
        else {
            summary_write(R, cf.fp, 1, &pat, E, frac, jr);
            if (cli_file_commit(&cf) != 0) rc = write_fail(R) ? CLI_FAIL : rc;
        }
    }
    if (R->log) {
        onset_report(R, R->log, "# ");
        errno = 0;
        if (cli_close(R->log) != 0) { outp(R, ".log"); rc = write_fail(R) ? CLI_FAIL : rc; }
        R->log = NULL;
    }
    if (fflush(stdout) != 0 || ferror(stdout)) { cli_err("cannot write the summary to stdout: %s", strerror(errno)); rc = CLI_FAIL; }
    if (R->ckpt_failed) { cli_err("some periodic checkpoints could not be written (see above)"); rc = CLI_FAIL; }
    if (R->frame_failed) { cli_err("some height-map frames could not be written"); rc = CLI_FAIL; }
    return rc;
}

/* start = FILE: the state of a checkpoint. Of this mesh: its u as it is. Of another mesh of the
   same slab thickness (mesh sequencing: a coarser run of this slab, or a neighbouring cell):
   interpolated onto this mesh (lce_fem_interpolate). CLI_OK, or CLI_INPUT after a message. */
static int start_from(run *R)
{
    const char *p = R->sc.start;
    const int line = given(&R->sc, "start");
    lce_fem_mesh_options_t mo;
    lce_fem_t from;
    lce_result r;
    errno = 0;
    r = lce_fem_checkpoint_mesh(p, &mo);
    if (r != LCE_OK) {
        cli_err("%s:%d: start checkpoint '%s': %s", R->scene_path, line, p,
                r == LCE_ERR_IO ? strerror(errno ? errno : ENOENT) : "not an lce-fem checkpoint");
        return CLI_INPUT;
    }
    if (mo.n[0] == R->fem.nx && mo.n[1] == R->fem.ny && mo.n[2] == R->fem.nz && fabs(mo.L[0] - R->fem.L[0]) <= 1e-12 * R->fem.L[0] &&
        fabs(mo.L[1] - R->fem.L[1]) <= 1e-12 * R->fem.L[1] && fabs(mo.L[2] - R->fem.L[2]) <= 1e-12 * R->fem.L[2]) {
        r = lce_fem_load(&R->fem, p, NULL, 0, NULL);
        if (r != LCE_OK) {
            cli_err("%s:%d: start checkpoint '%s': %s", R->scene_path, line, p,
                    r == LCE_ERR_IO ? strerror(errno ? errno : EIO)
                                    : "its mesh is this scene's, but its split, volumetric term or vol_element differ, or it is corrupt");
            return CLI_INPUT;
        }
        lce_fem_solver_reset(&R->fem);
        return CLI_OK;
    }
    if (fabs(mo.L[2] - R->fem.L[2]) > 1e-12 * R->fem.L[2] || mo.clamp_top != R->fem.clamp_top) {
        cli_err("%s:%d: start checkpoint '%s' is of a slab with Lz = %g, %s top; this scene's has Lz = %g, %s top: "
                "a state is carried over only to a slab of the same thickness and clamping",
                R->scene_path, line, p, mo.L[2], mo.clamp_top ? "clamped" : "free", R->fem.L[2], R->fem.clamp_top ? "clamped" : "free");
        return CLI_INPUT;
    }
    if ((r = lce_fem_create(&from, &mo)) != LCE_OK) {
        cli_err("%s:%d: start checkpoint '%s' (%d x %d x %d nodes): %s", R->scene_path, line, p, mo.n[0], mo.n[1], mo.n[2], lce_result_string(r));
        return CLI_INPUT;
    }
    errno = 0;
    r = lce_fem_load(&from, p, NULL, 0, NULL);
    if (r == LCE_OK) r = lce_fem_interpolate(&R->fem, &from);
    if (r != LCE_OK) {
        cli_err("%s:%d: start checkpoint '%s': %s", R->scene_path, line, p,
                r == LCE_ERR_IO ? strerror(errno ? errno : EIO) : r == LCE_ERR_FORMAT ? "corrupt (checksum or length)" : lce_result_string(r));
        lce_fem_free(&from);
        return CLI_INPUT;
    }
    fprintf(stderr, "lce-fem: start: %s (%d x %d x %d nodes on %g x %g x %g) interpolated onto %d x %d x %d on %g x %g x %g\n",
            p, from.nx, from.ny, from.nz, from.L[0], from.L[1], from.L[2], R->fem.nx, R->fem.ny, R->fem.nz,
            R->fem.L[0], R->fem.L[1], R->fem.L[2]);
    R->interpolated[0] = from.nx; R->interpolated[1] = from.ny; R->interpolated[2] = from.nz;
    lce_fem_free(&from);
    return CLI_OK;
}

static int fem_main(run *R, int argc, char **argv)
{
    char err[1400];
    int resume = 0, threads = -1, quiet = 0, check = 0, a, mid = 0, rc;
    lce_result r;
    if (argc < 2) { usage_short(stderr); return CLI_USAGE; }
    for (a = 1; a < argc; a++) {
        const char *o = argv[a], *v;
        if (cli_is(o, "--help", "-h")) { usage(stdout); return CLI_OK; }
        else if (cli_is(o, "--resume", "-r")) resume = 1;
        else if (cli_is(o, "--quiet", "-q")) quiet = 1;
        else if (cli_is(o, "--check", "-n")) check = 1;
        else if (cli_is(o, "--threads", "-t")) {
            if (!(v = cli_value(argc, argv, &a))) return CLI_USAGE;
            if (!cli_int(v, 0, 1024, &threads)) { cli_err("%s '%s': expected an integer in [0, 1024]", o, v); return CLI_USAGE; }
        } else if (o[0] == '-' && o[1]) return cli_unknown(o);
        else if (!R->scene_path) R->scene_path = o;
        else { cli_err("more than one scene file given ('%s', '%s')", R->scene_path, o); return CLI_USAGE; }
    }
    if (!R->scene_path) { cli_err("no scene file given"); usage_short(stderr); return CLI_USAGE; }
    rc = scene_load(&R->sc, R->scene_path, err, sizeof err);
    if (rc != CLI_OK) { cli_err("%s", err); return rc; }
    if (threads >= 0) R->sc.threads = threads;
    if (quiet) R->sc.progress = 0;
#ifdef _OPENMP
    if (R->sc.threads > 0) omp_set_num_threads(R->sc.threads);
#endif
    if ((rc = make_material(R)) != CLI_OK) return rc;
    if (make_stages(R) != 0) { cli_err("out of memory (stages)"); return CLI_FAIL; }
    {
        lce_fem_mesh_options_t mo = scene_mesh_options(&R->sc);
        r = lce_fem_create(&R->fem, &mo);
        if (r != LCE_OK) { cli_err("cannot create the %d x %d x %d mesh: %s", mo.n[0], mo.n[1], mo.n[2], lce_result_string(r)); return CLI_FAIL; }
        R->fem_ok = 1;
    }
    R->hbuf = (double *)malloc((size_t)R->fem.nx * R->fem.ny * sizeof(double));
    if (R->sc.stability) R->mode = (double *)malloc(3 * (size_t)R->fem.nnodes * sizeof(double));
    if (!R->hbuf || (R->sc.stability && !R->mode)) { cli_err("out of memory"); return CLI_FAIL; }
    R->solve = lce_fem_solve_options_default();
    R->solve.rho = R->sc.rho; R->solve.dt_factor = R->sc.dt_factor; R->solve.damping = R->sc.damping;
    R->solve.etol = R->sc.etol; R->solve.ewindow = R->sc.etol_window;
    R->solve.ftol = R->sc.ftol; R->solve.ketol = R->sc.ketol; R->solve.fire_dtmax = R->sc.fire_dtmax;
    /* the reference state's energy must be finite (mu = 1e300 overflows before any step) */
    {
        double E0 = 0;
        set_param(R, R->params[0]);
        r = lce_fem_forces(&R->fem, &R->mat, R->fem.u, NULL, &E0);
        if ((r != LCE_OK && r != LCE_ERR_INVERTED) || !(E0 - E0 == 0) || !(lce_fem_dt_stable(&R->fem, &R->mat, R->sc.rho, R->sc.dt_factor) > 0)) {
            nonfinite_msg(R, 0);
            return CLI_INPUT;
        }
    }
    R->tty = 0;
#ifdef HAVE_POSIX
    R->tty = isatty(2);
#endif
    R->t_start = now_s(); R->t_last_ckpt = R->t_start; R->t_last_prog = 0;
    if (resume) {
        if ((rc = resume_from(R, &mid)) != CLI_OK) return rc;
    } else if (R->sc.start[0]) {
        if ((rc = start_from(R)) != CLI_OK) return rc;
    }
    if (check) {
        printf("%s: scene ok: law %s, %d x %d x %d nodes, %d stage%s\n", R->scene_path, lce_law_name(R->mat.law),
               R->sc.n[0], R->sc.n[1], R->sc.n[2], R->nstages, R->nstages == 1 ? "" : "s");
        return CLI_OK;
    }
    if (prepare_out(R) != 0) return CLI_INPUT;
    if (R->sc.log) {
        R->log = fopen(outp(R, ".log"), resume ? "a" : "w");
        if (!R->log) { write_fail(R); return CLI_FAIL; }
        fprintf(R->log, "# lce-fem %s %s: law %s mu %g bulk %g alpha %g f %g, mesh %dx%dx%d (%ld tets), %s top, solver %s, volumetric %s",
                resume ? "resume" : "run", R->scene_path, lce_law_name(R->mat.law), R->mat.mu, R->mat.bulk,
                R->mat.alpha, R->mat.f, R->fem.nx, R->fem.ny, R->fem.nz, R->fem.ntets,
                R->fem.clamp_top ? "clamped" : "free", choice_name(ch_solver, R->sc.solver), choice_name(ch_vol, R->sc.volumetric));
        if (R->fem.vol_element > 0) fprintf(R->log, " (element fraction %g)", R->fem.vol_element);
        fputc('\n', R->log);
        if (R->interpolated[0])
            fprintf(R->log, "# start: %s (%d x %d x %d nodes) interpolated onto this mesh\n", R->sc.start,
                    R->interpolated[0], R->interpolated[1], R->interpolated[2]);
        else if (R->sc.start[0] && !resume) fprintf(R->log, "# start: %s\n", R->sc.start);
        fprintf(R->log, "# trace:  stage %s step energy kinetic max_force/(mu h^2) amplitude/thickness\n", param_name(R));
    }
    cli_catch_interrupts(&g_stop); /* a second Ctrl-C, a second later, kills at once */
    R->steps_at_start = R->total_steps + R->fem.steps;
    R->solve.stop = &g_stop;
    R->solve.monitor = monitor;
    R->solve.monitor_ctx = R;
    R->solve.monitor_every = R->sc.log_every < 100 ? R->sc.log_every : 100;
    if (R->sc.frame_every > 0) { /* the monitor must see every frame's step */
        long a = R->solve.monitor_every, b = R->sc.frame_every;
        while (b) { long c = a % b; a = b; b = c; }
        R->solve.monitor_every = a;
        if (!resume) remove(outp(R, "_frames.csv"));
    }
    rc = run_stages(R, mid);
    if (rc != CLI_OK) return rc;
    return finish(R);
}

int main(int argc, char **argv)
{
    static run Rr;
    int rc;
    cli_prog = "lce-fem";
    rc = fem_main(&Rr, argc, argv);
    run_free(&Rr);
    return rc;
}
