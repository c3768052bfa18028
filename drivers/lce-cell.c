/* lce-cell: the SI's "geometrically optimized unit cell" search, and the onset in f on that cell.
   Usage: lce-cell [options] (--plan | --run | --collect) base.scene      (-h: every option)

   Search. From an estimate (a1, a2) of the pattern's periods along x and y (given, or read from a
   large-domain run's summary or height map), write the 3 x 3 calibrated cells
       Lx x Ly = (a1 + (p-1) d t, a1 + p d t, a1 + (p+1) d t) x (a2 + (q-1) d t, ...)  (d = 0.1)
   as ordinary scene files <prefix>_x<p>_y<q>.scene (the base scene with Lx, Ly, nx, ny and out
   replaced, node counts scaled to keep the base spacing), each run as its own process
   (bin/lce-fem SCENE). From the finished runs' "energy per reference volume" fit
       E(u, v) = c0 + c1 u + c2 v + c3 u^2 + c4 u v + c5 v^2,   u = (Lx - Lx_centre)/(d t), v likewise,
   by least squares; if the fitted minimum is outside the window (|u*| > 1 or |v*| > 1) or the fit is
   not convex, move the window (by round(u*), at most 2 steps, or towards the lowest run) and repeat;
   the optimum (a1*, a2*) is the fitted minimum of the first window that contains it. The optimum
   cell is then written and run on a finer mesh (--fine), optionally a second one (--fine2) for the
   mesh-convergence tolerance. Every window lies on the grid of step d t through (a1, a2), so windows
   share runs. With --step-nodes N the step is N base spacings along each axis and (a1, a2) is
   rounded to whole spacings: every cell then has the base's spacing exactly. Otherwise the node
   counts are rounded, the spacing varies across the window (by up to 1/(2n) relative for n
   nodes) and so does the energy's discretisation error, which can exceed the differences the fit
   resolves (docs/VALIDATION.md, "The window's spacing biases its energies"). The state is a pure
   function of the finished runs on disk: rerunning any mode resumes.

   Onset (--onset): the optimum cell (or --lx/--ly) cooled f 0 -> 1 and heated back
   (ramp = f, unload = 1) in one scene <prefix>_onset.scene; --collect writes f, direction,
   amplitude/t and E/E0 (E0: the flat base state I + gamma z(x)z with a free top, lce_stab_base_state).

   Exit status: 0 ok, 1 bad input (scene, summary, numbers), 2 usage, 3 I/O, a failed run or no
   interior minimum, 130 interrupted. */
#define _POSIX_C_SOURCE 200809L
#ifndef LCE_LINKED /* make links one shared build of the implementation, build/lce.o */
#define LCE_IMPLEMENTATION
#endif
#include "lce.h"
#include "lce_cli.h"
#include "lce_scene.h"
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <math.h>
#include <signal.h>
#include <errno.h>
#include <unistd.h>
#include <fcntl.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <sys/stat.h>
#include <time.h>

#define CELL_OK 0
#define CELL_EINPUT 1
#define CELL_EUSAGE 2
#define CELL_EFAIL 3
#define CELL_EINT 130
#define CELL_MAXWIN 64
#define CELL_PATH 1200

/* ---- parameters: one table drives parsing, defaults and -h -------------------------------- */
typedef struct cell_params {
    const char *base;            /* base scene */
    int mode;                    /* 1 plan, 2 run, 3 collect */
    int onset;                   /* 1: the onset scene instead of the search */
    double a1, a2;               /* estimate [length], 0 = not given */
    double lx, ly;               /* onset: the cell [length], 0 = the search's optimum */
    const char *from_summary, *from_height;
    const char *prefix;
    const char *fem;             /* lce-fem binary */
    double step;                 /* window step in units of t */
    int step_nodes;              /* > 0: the step is this many base spacings (exact spacing) */
    double fine, fine2;          /* spacing refinement of the optimum cell(s); fine2 0 = none */
    double coarse;               /* > 0: mesh sequencing, each cell first on F times its nodes per length */
    int jobs;                    /* parallel jobs for --run */
    int max_windows;
    const char *cells_csv;       /* also merge the row(s) into this file */
    const char *plot_cells;      /* --plot-cells: plot this cells CSV and stop */
    double f_from, f_step;       /* onset ramp */
    double threshold;            /* onset: amplitude/t above which the surface is patterned */
    const char *onset_csv;
    const char *onset_run;       /* --onset-run: collect this finished f-ramp run's summary */
    int quiet;
} cell_params;

typedef struct cell_opt {
    const char *name, *arg, *def, *doc;
} cell_opt;

static const cell_opt cell_opts[] = {
    {"--plan", NULL, "", "write the scenes still to run, <prefix>_jobs.txt and <prefix>_jobs.mk; run nothing"},
    {"--run", NULL, "", "run the missing jobs (-j at a time), repeat until done (moving the window as needed)"},
    {"--collect", NULL, "", "fit from the finished runs; write the landscape, the optimum and the cells row"},
    {"--onset", NULL, "", "the onset-in-f scene of the optimum cell (with --plan/--run/--collect)"},
    {"-a", "A1", "(estimate)", "period along x [length, the scene's units]"},
    {"-b", "A2", "(estimate)", "period along y [length]"},
    {"--lx", "LX", "(optimum)", "onset: the cell's Lx [length] (default: the search's optimum a1*)"},
    {"--ly", "LY", "(optimum)", "onset: the cell's Ly [length] (default: the search's optimum a2*)"},
    {"--from-summary", "FILE", "(none)", "estimate a1, a2 from a large run's <out>_summary.txt (its wave vectors)"},
    {"--from-height", "FILE", "(none)", "estimate a1, a2 from a large run's <out>_height.csv (its two strongest Fourier modes)"},
    {"--prefix", "P", "out/cell", "prefix of every file written (scenes, runs, landscape, rows)"},
    {"--fem", "PATH", "bin/lce-fem", "the lce-fem program each job runs (as PATH [-r] SCENE)"},
    {"--step", "D", "0.1", "window step in units of the thickness t, in (0, 1]"},
    {"--step-nodes", "N", "0", "step of N base spacings, estimate rounded to whole spacings: every cell keeps the base spacing exactly, the optimum and onset cells their refined spacing (periods rounded to whole spacings; 0: --step), 0..64"},
    {"--fine", "F", "1.5", "the optimum cell's nodes per length relative to the base scene, in [1, 4]"},
    {"--fine2", "F", "0", "a second mesh of the optimum cell for the convergence tolerance (0 = none), in [1, 4]"},
    {"--coarse", "F", "0", "mesh sequencing: run every cell first on F times its nodes per length (same box, the base protocol), then the cell from that state at the protocol's last value, without noise (0 = off), in [0.25, 0.9]"},
    {"-j", "N", "1", "jobs run at the same time by --run, 1..64"},
    {"--max-windows", "N", "6", "give up (exit 3) when no window holds the minimum after N windows, 1..64"},
    {"--cells-csv", "FILE", "(none)", "also merge the optimum's row(s) into FILE (e.g. results/cells.csv)"},
    {"--plot-cells", "FILE", "(none)", "only plot a cells CSV: <prefix>_amplitude_lambda.svg (alpha 0.05) and _alpha.svg (lambda_s 2.15)"},
    {"--f-from", "F", "0", "onset: first f of the cooling ramp (heating returns to it), in [0, 1)"},
    {"--f-step", "DF", "0.01", "onset: f increment between equilibrated stages, in (0, 0.5]"},
    {"--threshold", "A", "0.02", "onset: amplitude/t that counts as patterned, > 0"},
    {"--onset-csv", "FILE", "<prefix>_onset_f.csv", "onset: where --collect writes f,direction,amplitude_over_t,E_over_E0"},
    {"--onset-run", "SUMMARY", "(the onset scene's)", "onset, --collect: collect this finished f-ramp run (its <out>_summary.txt; any ramp, e.g. a finer f step) instead of the onset scene's"},
    {"-q", NULL, "", "quiet: only errors and the result lines"},
    {"-h", NULL, "", "this help"},
    {NULL, NULL, NULL, NULL}};

static void cell_usage(FILE *fp)
{
    const cell_opt *o;
    fprintf(fp, "usage: lce-cell [options] (--plan | --run | --collect) [--onset] base.scene\n"
                "  Unit-cell search of the Supplement (3 x 3 cells around (a1, a2), quadratic fit of the energy\n"
                "  per reference volume, window moved until it holds the minimum, optimum on a finer mesh),\n"
                "  and the onset in f on the optimum cell. The base scene gives the material, table, thickness\n"
                "  Lz = t, the spacing (Lx/nx, Ly/ny, nz) and the solver; each job is 'lce-fem SCENE'.\n"
                "  Estimate from --from-summary: a cross-hatch of wave vectors (mx, +-my) on Lx x Ly has\n"
                "  a1 = Lx/|mx|, a2 = Ly/|my| (k = 2 pi (mx/Lx, my/Ly)).\n\nOptions (default):\n");
    for (o = cell_opts; o->name; o++)
        fprintf(fp, "  %-14s %-5s %-22s %s\n", o->name, o->arg ? o->arg : "", o->def, o->doc);
    fprintf(fp, "\nFiles: <prefix>_x<p>_y<q>.scene (+ lce-fem's outputs), <prefix>_opt1.scene [_opt2], <prefix>_jobs.txt\n"
                "  (one command a line: GNU parallel, scripts/slurm_cells.sh), <prefix>_jobs.mk (make -f ... -j N),\n"
                "  <prefix>_landscape.csv and .svg, <prefix>_cells_row.csv; --onset: <prefix>_onset.scene,\n"
                "  <prefix>_onset_f.csv, <prefix>_onset_amplitude.svg, <prefix>_onset_energy.svg.\n"
                "Exit: 0 ok, 1 bad input, 2 usage, 3 I/O / failed run / no interior minimum, 130 interrupted.\n");
}

/* a number parsed in full, finite, in [lo, hi] */
static int cell_num(const char *s, double lo, double hi, double *out)
{
    char *end;
    double v;
    if (!s || !*s) return 0;
    errno = 0;
    v = strtod(s, &end);
    while (*end == ' ' || *end == '\t' || *end == '\r' || *end == '\n') end++;
    if (*end || errno == ERANGE || !(v == v) || v < lo || v > hi || fabs(v) > 1e300) return 0;
    *out = v;
    return 1;
}

static int cell_parse_args(cell_params *P, int argc, char **argv)
{
    int i;
    memset(P, 0, sizeof *P);
    P->prefix = "out/cell"; P->fem = "bin/lce-fem"; P->step = 0.1; P->fine = 1.5; P->fine2 = 0;
    P->jobs = 1; P->max_windows = 6; P->f_from = 0; P->f_step = 0.01; P->threshold = 0.02;
    for (i = 1; i < argc; i++) {
        const char *a = argv[i], *v = NULL;
        const cell_opt *o;
        double x;
        for (o = cell_opts; o->name; o++) if (!strcmp(a, o->name)) break;
        if (!o->name) {
            if (a[0] == '-' && a[1]) { fprintf(stderr, "lce-cell: unknown option '%s' (-h for help)\n", a); return CELL_EUSAGE; }
            if (P->base) { fprintf(stderr, "lce-cell: more than one base scene ('%s', '%s')\n", P->base, a); return CELL_EUSAGE; }
            P->base = a;
            continue;
        }
        if (o->arg) {
            if (i + 1 >= argc) { fprintf(stderr, "lce-cell: option %s needs a value (%s)\n", a, o->arg); return CELL_EUSAGE; }
            v = argv[++i];
        }
#define CELL_NUM(lo, hi, dst) do { if (!cell_num(v, lo, hi, &x)) { \
        fprintf(stderr, "lce-cell: option %s: '%s' is not a number in [%g, %g]\n", a, v, (double)(lo), (double)(hi)); \
        return CELL_EUSAGE; } dst = x; } while (0)
        if (!strcmp(a, "-h")) { cell_usage(stdout); return -1; }
        else if (!strcmp(a, "--plan")) P->mode = P->mode ? -1 : 1;
        else if (!strcmp(a, "--run")) P->mode = P->mode ? -1 : 2;
        else if (!strcmp(a, "--collect")) P->mode = P->mode ? -1 : 3;
        else if (!strcmp(a, "--onset")) P->onset = 1;
        else if (!strcmp(a, "-q")) P->quiet = 1;
        else if (!strcmp(a, "-a")) { CELL_NUM(1e-12, 1e12, P->a1); }
        else if (!strcmp(a, "-b")) { CELL_NUM(1e-12, 1e12, P->a2); }
        else if (!strcmp(a, "--lx")) { CELL_NUM(1e-12, 1e12, P->lx); }
        else if (!strcmp(a, "--ly")) { CELL_NUM(1e-12, 1e12, P->ly); }
        else if (!strcmp(a, "--from-summary")) P->from_summary = v;
        else if (!strcmp(a, "--from-height")) P->from_height = v;
        else if (!strcmp(a, "--prefix")) P->prefix = v;
        else if (!strcmp(a, "--fem")) P->fem = v;
        else if (!strcmp(a, "--step")) { CELL_NUM(1e-6, 1, P->step); if (P->step <= 0) { fprintf(stderr, "lce-cell: --step must be > 0\n"); return CELL_EUSAGE; } }
        else if (!strcmp(a, "--step-nodes")) { CELL_NUM(0, 64, x); if (x != floor(x)) { fprintf(stderr, "lce-cell: --step-nodes '%s' is not an integer\n", v); return CELL_EUSAGE; } P->step_nodes = (int)x; }
        else if (!strcmp(a, "--fine")) { CELL_NUM(1, 4, P->fine); }
        else if (!strcmp(a, "--coarse")) { CELL_NUM(0, 0.9, P->coarse); if (P->coarse != 0 && P->coarse < 0.25) { fprintf(stderr, "lce-cell: --coarse is 0 or in [0.25, 0.9]\n"); return CELL_EUSAGE; } }
        else if (!strcmp(a, "--fine2")) { CELL_NUM(0, 4, P->fine2); if (P->fine2 != 0 && P->fine2 < 1) { fprintf(stderr, "lce-cell: --fine2 is 0 or in [1, 4]\n"); return CELL_EUSAGE; } }
        else if (!strcmp(a, "-j")) { CELL_NUM(1, 64, x); if (x != floor(x)) { fprintf(stderr, "lce-cell: -j '%s' is not an integer\n", v); return CELL_EUSAGE; } P->jobs = (int)x; }
        else if (!strcmp(a, "--max-windows")) { CELL_NUM(1, CELL_MAXWIN, x); if (x != floor(x)) { fprintf(stderr, "lce-cell: --max-windows '%s' is not an integer\n", v); return CELL_EUSAGE; } P->max_windows = (int)x; }
        else if (!strcmp(a, "--cells-csv")) P->cells_csv = v;
        else if (!strcmp(a, "--plot-cells")) P->plot_cells = v;
        else if (!strcmp(a, "--f-from")) { CELL_NUM(0, 0.999999, P->f_from); }
        else if (!strcmp(a, "--f-step")) { CELL_NUM(1e-6, 0.5, P->f_step); }
        else if (!strcmp(a, "--threshold")) { CELL_NUM(1e-9, 1e3, P->threshold); }
        else if (!strcmp(a, "--onset-csv")) P->onset_csv = v;
        else if (!strcmp(a, "--onset-run")) P->onset_run = v;
#undef CELL_NUM
    }
    if (P->plot_cells) {
        if (P->mode || P->base || P->onset) { fprintf(stderr, "lce-cell: --plot-cells takes only --prefix (no mode, no base scene)\n"); return CELL_EUSAGE; }
        return CELL_OK;
    }
    if (P->mode < 0) { fprintf(stderr, "lce-cell: give one of --plan, --run, --collect\n"); return CELL_EUSAGE; }
    if (!P->mode || !P->base) { cell_usage(stderr); return CELL_EUSAGE; }
    if ((P->a1 > 0) != (P->a2 > 0)) { fprintf(stderr, "lce-cell: give both -a and -b\n"); return CELL_EUSAGE; }
    if ((P->a1 > 0) + (P->from_summary != NULL) + (P->from_height != NULL) > 1) {
        fprintf(stderr, "lce-cell: give one estimate: -a/-b, --from-summary or --from-height\n"); return CELL_EUSAGE;
    }
    if ((P->lx > 0) != (P->ly > 0)) { fprintf(stderr, "lce-cell: give both --lx and --ly\n"); return CELL_EUSAGE; }
    if ((P->lx > 0) && !P->onset) { fprintf(stderr, "lce-cell: --lx/--ly are for --onset\n"); return CELL_EUSAGE; }
    if (P->onset_run && !P->onset) { fprintf(stderr, "lce-cell: --onset-run is for --onset\n"); return CELL_EUSAGE; }
    if (!(P->lx > 0) && !(P->a1 > 0) && !P->from_summary && !P->from_height && !P->onset_run) {
        fprintf(stderr, "lce-cell: the search needs an estimate: -a A1 -b A2, --from-summary or --from-height\n"); return CELL_EUSAGE;
    }
    if (strlen(P->prefix) > 900) { fprintf(stderr, "lce-cell: --prefix too long\n"); return CELL_EUSAGE; }
    return CELL_OK;
}

/* ---- small file helpers ------------------------------------------------------------------ */
static char *cell_read_text(const char *path, long *len)
{
    FILE *fp = fopen(path, "rb");
    char *t;
    long n;
    if (!fp) return NULL;
    if (fseek(fp, 0, SEEK_END) || (n = ftell(fp)) < 0 || n > (1L << 24) || fseek(fp, 0, SEEK_SET)) { fclose(fp); return NULL; }
    t = (char *)malloc((size_t)n + 1);
    if (t && fread(t, 1, (size_t)n, fp) != (size_t)n) { free(t); t = NULL; }
    fclose(fp);
    if (t) { t[n] = '\0'; if (len) *len = n; }
    return t;
}

static int cell_exists(const char *path)
{
    struct stat st;
    return stat(path, &st) == 0;
}

/* mkdir -p of the directory part of a prefix */
static void cell_mkdirs(const char *prefix)
{
    char d[CELL_PATH];
    size_t k, n = strlen(prefix);
    if (n >= sizeof d) return;
    memcpy(d, prefix, n + 1);
    for (k = 1; k < n; k++)
        if (d[k] == '/') { d[k] = '\0'; mkdir(d, 0777); d[k] = '/'; }
}

/* write text to path unless it already holds exactly that text (plans are idempotent);
   temporary file then rename. Returns 0 ok, -1 error. */
static int cell_write_if_changed(const char *path, const char *text)
{
    char tmp[CELL_PATH + 8];
    long n;
    char *old = cell_read_text(path, &n);
    FILE *fp;
    size_t len = strlen(text);
    int ok;
    if (old) {
        int same = (size_t)n == len && memcmp(old, text, len) == 0;
        free(old);
        if (same) return 0;
    }
    snprintf(tmp, sizeof tmp, "%s.tmp", path);
    fp = fopen(tmp, "wb");
    if (!fp) return -1;
    ok = fwrite(text, 1, len, fp) == len;
    ok = (fclose(fp) == 0) && ok;
    if (!ok || rename(tmp, path) != 0) { remove(tmp); return -1; }
    return 0;
}

/* growable string */
typedef struct cell_buf { char *s; size_t n, cap; int bad; } cell_buf;
static void cell_bprintf(cell_buf *b, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;
#include <stdarg.h>
static void cell_bprintf(cell_buf *b, const char *fmt, ...)
{
    va_list ap;
    int k;
    if (b->bad) return;
    for (;;) {
        size_t room = b->cap - b->n;
        va_start(ap, fmt);
        k = vsnprintf(b->s ? b->s + b->n : NULL, b->s ? room : 0, fmt, ap);
        va_end(ap);
        if (k < 0) { b->bad = 1; return; }
        if (b->s && (size_t)k < room) { b->n += (size_t)k; return; }
        {
            size_t nc = (b->cap + (size_t)k + 256) * 2;
            char *ns = (char *)realloc(b->s, nc);
            if (!ns) { b->bad = 1; return; }
            b->s = ns; b->cap = nc;
        }
    }
}

/* ---- scenes ------------------------------------------------------------------------------ */
typedef struct cell_base {
    const char *path;
    char *text;
    scene_t sc;
    double t;              /* thickness Lz */
    double hx, hy;         /* in-plane spacing Lx/nx, Ly/ny of the base */
} cell_base;

static int cell_base_load(cell_base *B, const char *path)
{
    char err[1400];
    memset(B, 0, sizeof *B);
    B->path = path;
    B->text = cell_read_text(path, NULL);
    if (!B->text) { fprintf(stderr, "lce-cell: %s: cannot read the base scene\n", path); return CELL_EINPUT; }
    if (scene_load(&B->sc, path, err, sizeof err) != CLI_OK) { fprintf(stderr, "lce-cell: base scene: %s\n", err); return CELL_EINPUT; }
    B->t = B->sc.L[2];
    B->hx = B->sc.L[0] / B->sc.n[0];
    B->hy = B->sc.L[1] / B->sc.n[1];
    if (B->sc.n[1] < 2) { fprintf(stderr, "lce-cell: %s: ny = 1 (plane strain): a cross-hatch needs a 3D slab\n", path); return CELL_EINPUT; }
    return CELL_OK;
}

/* the key of a scene line ("  Lx = 0.1  # c" -> "Lx"), or 0 if none */
static int cell_line_key(const char *line, size_t len, char *key, size_t ksz)
{
    size_t a = 0, b;
    while (a < len && (line[a] == ' ' || line[a] == '\t')) a++;
    if (a >= len || line[a] == '#') return 0;
    b = a;
    while (b < len && line[b] != '=' && line[b] != ' ' && line[b] != '\t' && line[b] != '#') b++;
    if (b == a || b - a >= ksz) return 0;
    memcpy(key, line + a, b - a);
    key[b - a] = '\0';
    return 1;
}

/* the base scene with the keys in ov[0..nov) (pairs key, value) replaced: their base lines are
   commented out, the new values follow at the end; written to path (if changed) and checked by
   the library's parser. */
static int cell_write_scene(const cell_base *B, const char *path, const char *what, const char *const *ov, int nov)
{
    cell_buf b = {NULL, 0, 0, 0};
    const char *s = B->text;
    char err[1400];
    scene_t chk;
    int k, rc = CELL_OK;
    cell_bprintf(&b, "# written by lce-cell from %s: %s\n", B->path, what);
    while (*s) {
        const char *e = strchr(s, '\n');
        size_t len = e ? (size_t)(e - s) : strlen(s);
        char key[64];
        int drop = 0;
        if (cell_line_key(s, len, key, sizeof key))
            for (k = 0; k < nov; k++) if (!strcmp(key, ov[2 * k])) drop = 1;
        cell_bprintf(&b, "%s%.*s\n", drop ? "# (replaced) " : "", (int)len, s);
        s += len + (e ? 1 : 0);
    }
    cell_bprintf(&b, "# lce-cell:\n");
    for (k = 0; k < nov; k++)
        if (ov[2 * k + 1]) cell_bprintf(&b, "%s = %s\n", ov[2 * k], ov[2 * k + 1]); /* NULL: only dropped */
    if (b.bad) { free(b.s); fprintf(stderr, "lce-cell: out of memory\n"); return CELL_EFAIL; }
    memset(&chk, 0, sizeof chk);
    if (scene_parse(&chk, b.s, strlen(b.s), path, err, sizeof err) != 0) {
        fprintf(stderr, "lce-cell: the scene written for %s does not parse: %s\n", path, err); rc = CELL_EINPUT;
    } else if (cell_write_if_changed(path, b.s) != 0) {
        fprintf(stderr, "lce-cell: cannot write %s: %s\n", path, strerror(errno)); rc = CELL_EFAIL;
    }
    free(b.s);
    return rc;
}

/* ---- lce-fem summaries -------------------------------------------------------------------- */
typedef struct cell_summary {
    double Lx, Ly, Lz;
    int nx, ny, nz;
    double epv, amp;
    int have_mesh, have_amp, converged;  /* converged: every stage line says converged */
    int nstage;
    int mode_m[2][2];                    /* wave vectors (mx, my) */
    double mode_angle[2];                /* their angles to n0 [deg] (-1 if not given) */
    double mode_power[2];                /* their powers (-1 if not given) */
    int nmode;
    double wall;                         /* wall time of the run [s] (-1 if not given) */
    /* stage lines: param, amp, E/V (for the onset) */
    double *sp, *sa, *se;
    int ns, scap;
} cell_summary;

static void cell_summary_free(cell_summary *S) { free(S->sp); free(S->sa); free(S->se); memset(S, 0, sizeof *S); }

/* the run's pattern from its two strongest waves: 1 a cross-hatch (a second wave, not a harmonic
   of the first, with more than 0.3 of its power: scripts/cells_table.sh's test), 0 a stripe, -1
   unknown (no powers in the summary) */
static int cell_shape(const cell_summary *S)
{
    int a = S->mode_m[0][0], b = S->mode_m[0][1], c, d;
    if (S->nmode < 1 || !(S->mode_power[0] > 0)) return -1;
    if (S->nmode < 2 || !(S->mode_power[1] >= 0)) return 0;
    c = S->mode_m[1][0]; d = S->mode_m[1][1];
    if ((long)a * d == (long)b * c) return 0; /* parallel: a harmonic of the stripe */
    return S->mode_power[1] > 0.3 * S->mode_power[0];
}

/* read <out>_summary.txt: 0 ok, -1 absent, CELL_EINPUT malformed (message printed) */
static int cell_summary_read(cell_summary *S, const char *path)
{
    char *txt, *s;
    int line = 0, have_e = 0, have_stages = 0, rc = 0;
    memset(S, 0, sizeof *S);
    S->converged = 1;
    txt = cell_read_text(path, NULL);
    if (!txt) return -1;
    for (s = txt; *s && !rc;) {
        char *e = strchr(s, '\n'), *v;
        if (e) *e = '\0';
        line++;
        if (!strncmp(s, "energy per reference volume:", 28)) {
            if (!cell_num(s + 28, -1e300, 1e300, &S->epv)) {
                fprintf(stderr, "lce-cell: %s:%d: malformed energy per reference volume '%s'\n", path, line, s + 28); rc = CELL_EINPUT;
            }
            have_e = 1;
        } else if (!strncmp(s, "amplitude/thickness:", 20)) {
            if (!cell_num(s + 20, 0, 1e300, &S->amp)) {
                fprintf(stderr, "lce-cell: %s:%d: malformed amplitude/thickness '%s'\n", path, line, s + 20); rc = CELL_EINPUT;
            }
            S->have_amp = 1;
        } else if (!strncmp(s, "mesh:", 5)) {
            if (sscanf(s + 5, " %lf x %lf x %lf, %d x %d x %d nodes", &S->Lx, &S->Ly, &S->Lz, &S->nx, &S->ny, &S->nz) != 6 ||
                !(S->Lx > 0 && S->Ly > 0 && S->Lz > 0 && S->nx > 0 && S->ny > 0 && S->nz > 1)) {
                fprintf(stderr, "lce-cell: %s:%d: malformed mesh line '%s'\n", path, line, s); rc = CELL_EINPUT;
            }
            S->have_mesh = 1;
        } else if (!strncmp(s, "stages:", 7)) {
            char *wt = strstr(s, "wall time:");
            have_stages = 1;
            if (!wt || sscanf(wt + 10, "%lf", &S->wall) != 1 || !(S->wall >= 0)) S->wall = -1;
        } else if (!strncmp(s, "wave vector ", 12) && (v = strstr(s, "(mx, my) = (")) != NULL && S->nmode < 2) {
            if (sscanf(v + 12, "%d, %d)", &S->mode_m[S->nmode][0], &S->mode_m[S->nmode][1]) != 2) {
                fprintf(stderr, "lce-cell: %s:%d: malformed wave vector line\n", path, line); rc = CELL_EINPUT;
            } else {
                char *an = strstr(v, "angle to n0 "), *pw = strstr(v, "power ");
                S->mode_angle[S->nmode] = S->mode_power[S->nmode] = -1;
                if (an && sscanf(an + 12, "%lf", &S->mode_angle[S->nmode]) != 1) S->mode_angle[S->nmode] = -1;
                if (pw && sscanf(pw + 6, "%lf", &S->mode_power[S->nmode]) != 1) S->mode_power[S->nmode] = -1;
                S->nmode++;
            }
        } else if (!strncmp(s, "stage ", 6)) {
            int q, nc = 0;
            char pname[32], conv[32];
            double p, am, ev, st;
            if (sscanf(s + 6, "%d %31s %lf amp/t %lf E/V %lf steps %lf %31s%n", &q, pname, &p, &am, &ev, &st, conv, &nc) < 7 ||
                !(p == p && am == am && ev == ev)) {
                fprintf(stderr, "lce-cell: %s:%d: malformed stage line '%s'\n", path, line, s); rc = CELL_EINPUT;
            } else {
                if (strcmp(conv, "converged") && strcmp(conv, "converged-energy")) S->converged = 0;
                if (S->ns == S->scap) {
                    int nc2 = S->scap ? 2 * S->scap : 64;
                    double *a = (double *)realloc(S->sp, nc2 * sizeof(double)), *b2, *c2;
                    if (a) S->sp = a;
                    b2 = (double *)realloc(S->sa, nc2 * sizeof(double));
                    if (b2) S->sa = b2;
                    c2 = (double *)realloc(S->se, nc2 * sizeof(double));
                    if (c2) S->se = c2;
                    if (!a || !b2 || !c2) { rc = CELL_EFAIL; break; }
                    S->scap = nc2;
                }
                S->sp[S->ns] = p; S->sa[S->ns] = am; S->se[S->ns] = ev; S->ns++;
            }
            S->nstage++;
        }
        s = e ? e + 1 : s + strlen(s);
    }
    free(txt);
    if (!rc && (!have_e || !have_stages || !S->have_mesh)) {
        fprintf(stderr, "lce-cell: %s: incomplete summary (no '%s' line): the run was cut short; delete it and rerun\n",
                path, !have_e ? "energy per reference volume:" : !have_stages ? "stages:" : "mesh:");
        rc = CELL_EINPUT;
    }
    if (rc) cell_summary_free(S);
    return rc;
}

/* ---- estimate (a1, a2) ---------------------------------------------------------------------- */
/* from wave vectors (mx, my) on Lx x Ly: a1 = Lx/|mx|, a2 = Ly/|my| (the strongest mode; the second
   must be its mirror (mx, -my) for a cross-hatch, else a note) */
static int cell_estimate_modes(double *a1, double *a2, int m[2][2], int nmode, double Lx, double Ly, const char *src)
{
    int mx, my;
    if (nmode < 1) { fprintf(stderr, "lce-cell: %s: no wave vector (a flat run?)\n", src); return CELL_EINPUT; }
    mx = abs(m[0][0]); my = abs(m[0][1]);
    if (mx == 0 || my == 0) {
        fprintf(stderr, "lce-cell: %s: the strongest mode (%d, %d) is not oblique: no cross-hatch to take (a1, a2) from\n", src, m[0][0], m[0][1]);
        return CELL_EINPUT;
    }
    if (nmode > 1 && (abs(m[1][0]) != mx || abs(m[1][1]) != my))
        fprintf(stderr, "lce-cell: note: %s: second mode (%d, %d) is not the mirror of (%d, %d); using the strongest\n",
                src, m[1][0], m[1][1], m[0][0], m[0][1]);
    *a1 = Lx / mx; *a2 = Ly / my;
    return CELL_OK;
}

static int cell_estimate_height(double *a1, double *a2, const char *path)
{
    char *txt = cell_read_text(path, NULL), *s;
    double *h = NULL, x0 = 0, hx = 0, y0 = 0, hy = 0;
    long n = 0, cap = 0, line = 0;
    int nx = 0, ny, rc = CELL_OK, m[2][2];
    lce_fem_pattern_t pat;
    double n0[3] = {1, 0, 0};
    if (!txt) { fprintf(stderr, "lce-cell: %s: cannot read the height map\n", path); return CELL_EINPUT; }
    for (s = txt; *s;) {
        char *e = strchr(s, '\n');
        double x, y, z;
        if (e) *e = '\0';
        line++;
        if (*s && *s != '#' && strcmp(s, "x,y,z")) {
            if (sscanf(s, "%lf,%lf,%lf", &x, &y, &z) != 3 || !(z == z)) {
                fprintf(stderr, "lce-cell: %s:%ld: expected 'x,y,z'\n", path, line); rc = CELL_EINPUT; break;
            }
            if (n == cap) { double *t = (double *)realloc(h, (cap = cap ? 2 * cap : 4096) * sizeof(double)); if (!t) { rc = CELL_EFAIL; break; } h = t; }
            if (n == 0) { x0 = x; y0 = y; }
            if (n == 1) hx = x - x0;
            if (nx == 0 && n > 0 && y != y0) { nx = (int)n; hy = y - y0; }
            h[n++] = z;
        }
        s = e ? e + 1 : s + strlen(s);
    }
    free(txt);
    if (rc == CELL_OK && (nx < 2 || n % nx || n / nx < 2 || !(hx > 0) || !(hy > 0))) {
        fprintf(stderr, "lce-cell: %s: not a height map of at least 2 x 2 points on a grid (x fastest)\n", path); rc = CELL_EINPUT;
    }
    if (rc == CELL_OK) {
        ny = (int)(n / nx);
        if (lce_fem_pattern(&pat, h, nx, ny, nx * hx, ny * hy, n0) != LCE_OK) rc = CELL_EFAIL;
        else {
            m[0][0] = pat.mode[0].mx; m[0][1] = pat.mode[0].my; m[1][0] = pat.mode[1].mx; m[1][1] = pat.mode[1].my;
            rc = cell_estimate_modes(a1, a2, m, pat.mode[0].power > 0 ? (pat.mode[1].power > 0 ? 2 : 1) : 0, nx * hx, ny * hy, path);
        }
    }
    free(h);
    return rc;
}

/* ---- the quadratic fit ---------------------------------------------------------------------- */
/* least squares E = c0 + c1 u + c2 v + c3 u^2 + c4 u v + c5 v^2 over n points, by the normal
   equations (6 x 6, Gaussian elimination with partial pivoting; u, v are O(1) window coordinates,
   so they are well conditioned). Returns 0, or -1 when the points do not determine a quadratic. */
static int cell_fit_quadratic(double c[6], int n, const double *u, const double *v, const double *E)
{
    double A[6][7];
    int i, j, k, r;
    memset(A, 0, sizeof A);
    for (k = 0; k < n; k++) {
        double b[6];
        b[0] = 1; b[1] = u[k]; b[2] = v[k]; b[3] = u[k] * u[k]; b[4] = u[k] * v[k]; b[5] = v[k] * v[k];
        for (i = 0; i < 6; i++) {
            for (j = 0; j < 6; j++) A[i][j] += b[i] * b[j];
            A[i][6] += b[i] * E[k];
        }
    }
    for (i = 0; i < 6; i++) {
        double best = 0, scale = 0;
        for (j = 0; j < 6; j++) scale = fabs(A[j][j]) > scale ? fabs(A[j][j]) : scale;
        for (r = -1, j = i; j < 6; j++) if (fabs(A[j][i]) > best) { best = fabs(A[j][i]); r = j; }
        if (r < 0 || best <= 1e-12 * scale) return -1;
        if (r != i) for (j = 0; j < 7; j++) { double t = A[i][j]; A[i][j] = A[r][j]; A[r][j] = t; }
        for (j = i + 1; j < 6; j++) {
            double f = A[j][i] / A[i][i];
            for (k = i; k < 7; k++) A[j][k] -= f * A[i][k];
        }
    }
    for (i = 5; i >= 0; i--) {
        double s = A[i][6];
        for (j = i + 1; j < 6; j++) s -= A[i][j] * c[j];
        c[i] = s / A[i][i];
    }
    return 0;
}

static double cell_quad_eval(const double c[6], double u, double v)
{
    return c[0] + c[1] * u + c[2] * v + c[3] * u * u + c[4] * u * v + c[5] * v * v;
}

/* stationary point of the fit; returns 1 if it is a minimum (Hessian positive definite) */
static int cell_quad_min(const double c[6], double *u, double *v)
{
    double a = 2 * c[3], b = c[4], d = 2 * c[5], det = a * d - b * b;
    if (!(det > 0 && a > 0)) { *u = *v = 0; return 0; }
    *u = (-c[1] * d + b * c[2]) / det;
    *v = (-a * c[2] + b * c[1]) / det;
    return 1;
}

/* Where the window goes next. Input: the fit over the window (u, v in steps from its centre) and
   the nine energies Ew[(j+1)*3 + (i+1)] at (i, j) in {-1, 0, 1}^2. Output (*dp, *dq) in steps.
   Returns 0: the fitted minimum lies in the window (done); 1: move; -1: no direction (not convex
   and the centre is the lowest run). A convex fit moves by round(u*) (at least 1, at most 2 steps)
   along each axis where |u*| > 1; a non-convex one moves to the lowest run. */
static int cell_window_decide(const double c[6], const double Ew[9], int *dp, int *dq, double *us, double *vs)
{
    const double tol = 1e-9;
    double u, v;
    int k, kmin = 4;
    *dp = *dq = 0;
    if (cell_quad_min(c, &u, &v)) {
        *us = u; *vs = v;
        if (fabs(u) <= 1 + tol && fabs(v) <= 1 + tol) return 0;
        if (fabs(u) > 1 + tol) { *dp = (int)floor(fabs(u) + 0.5); if (*dp > 2) *dp = 2; if (u < 0) *dp = -*dp; }
        if (fabs(v) > 1 + tol) { *dq = (int)floor(fabs(v) + 0.5); if (*dq > 2) *dq = 2; if (v < 0) *dq = -*dq; }
        return 1;
    }
    *us = *vs = 0;
    for (k = 0; k < 9; k++) if (Ew[k] < Ew[kmin]) kmin = k;
    if (kmin == 4) return -1;
    *dp = kmin % 3 - 1; *dq = kmin / 3 - 1;
    return 1;
}

/* ---- the search state, rebuilt from the runs on disk ---------------------------------------- */
typedef struct cell_job {
    char scene[CELL_PATH], out[1000], summary[CELL_PATH];
    double Lx, Ly;
    int nx, ny, nz;
} cell_job;

typedef struct cell_window {
    int pc, qc;                /* centre on the grid */
    int done;                  /* all nine finished */
    double E[9], amp[9], wall[9];
    int conv[9];
    int shape[9];              /* cell_shape of each run */
    double c[6];               /* fit, when done */
    int decision;              /* 0 inside, 1 move, -1 stuck, 2 incomplete */
    double us, vs;
} cell_window;

typedef struct cell_state {
    const cell_params *P;
    const cell_base *B;
    double a1, a2;             /* grid origin (the estimate) */
    double dx, dy;             /* window steps along x and y [length] */
    cell_window win[CELL_MAXWIN];
    int nwin;
    int converged;             /* the last window holds the minimum */
    double a1s, a2s, Es;       /* optimum */
    cell_job todo[16];         /* jobs of the current step (missing runs) */
    int ntodo;
    cell_job stepjobs[16];     /* all jobs of the current step (for the job list) */
    int nstep;
    int nprinted;              /* windows whose move was reported */
    int opt_printed;
} cell_state;

static int cell_nodes(double L, double h)
{
    double n = floor(L / h + 0.5);
    return n < 2 ? 2 : (int)n;
}

static void cell_job_make(cell_job *J, const cell_state *S, const char *name, double Lx, double Ly, double refine)
{
    const cell_base *B = S->B;
    J->Lx = Lx; J->Ly = Ly;
    J->nx = cell_nodes(Lx, B->hx / refine);
    J->ny = cell_nodes(Ly, B->hy / refine);
    /* --step-nodes: every cell, the optimum and onset cells too, has the (refined) base spacing
       exactly: its period is rounded to whole spacings (energies of cells with other spacings
       differ by more than the window's cells do) */
    if (S->P->step_nodes > 0) { J->Lx = J->nx * (B->hx / refine); J->Ly = J->ny * (B->hy / refine); }
    J->nz = refine == 1 ? B->sc.n[2] : (int)floor((B->sc.n[2] - 1) * refine + 0.5) + 1;
    snprintf(J->out, sizeof J->out, "%.900s_%.64s", S->P->prefix, name);
    snprintf(J->scene, sizeof J->scene, "%.999s.scene", J->out);
    snprintf(J->summary, sizeof J->summary, "%.999s_summary.txt", J->out);
}

static int cell_job_write(const cell_state *S, const cell_job *J, const char *what, const char *const *extra, int nextra)
{
    char lx[40], ly[40], nx[16], ny[16], nz[16];
    const char *ov[2 * 24];
    int k = 0, e;
    snprintf(lx, sizeof lx, "%.10g", J->Lx); snprintf(ly, sizeof ly, "%.10g", J->Ly);
    snprintf(nx, sizeof nx, "%d", J->nx); snprintf(ny, sizeof ny, "%d", J->ny); snprintf(nz, sizeof nz, "%d", J->nz);
    ov[k++] = "Lx"; ov[k++] = lx; ov[k++] = "Ly"; ov[k++] = ly;
    ov[k++] = "nx"; ov[k++] = nx; ov[k++] = "ny"; ov[k++] = ny; ov[k++] = "nz"; ov[k++] = nz;
    ov[k++] = "out"; ov[k++] = J->out;
    for (e = 0; e < nextra && k < 2 * 24; e++) { ov[k++] = extra[2 * e]; ov[k++] = extra[2 * e + 1]; }
    return cell_write_scene(S->B, J->scene, what, ov, k / 2);
}

/* a finished run: 1 done (summary read into *sm), 0 not yet, or an error code (negative) */
static int cell_job_status(const cell_job *J, cell_summary *sm)
{
    int r = cell_summary_read(sm, J->summary);
    if (r < 0) return 0;
    if (r) return -CELL_EINPUT;
    if (fabs(sm->Lx - J->Lx) > 1e-5 * J->Lx || fabs(sm->Ly - J->Ly) > 1e-5 * J->Ly || sm->nx != J->nx || sm->ny != J->ny) {
        fprintf(stderr, "lce-cell: %s: its mesh (%g x %g, %d x %d nodes) is not the job's (%.10g x %.10g, %d x %d): a stale run "
                        "from another estimate or base? use another --prefix or delete it\n",
                J->summary, sm->Lx, sm->Ly, sm->nx, sm->ny, J->Lx, J->Ly, J->nx, J->ny);
        cell_summary_free(sm);
        return -CELL_EINPUT;
    }
    return 1;
}

static void cell_cell_name(char *b, size_t n, int p, int q) { snprintf(b, n, "x%+d_y%+d", p, q); }

/* the description in a window cell's scene (the optimum that rounds onto the cell writes the same) */
static void cell_window_what(char *b, size_t n, const cell_state *S, int w, int p, int q, const cell_job *J)
{
    snprintf(b, n, "window %d, calibrated cell (%+d, %+d): Lx/t = %.4f, Ly/t = %.4f", w, p, q, J->Lx / S->B->t, J->Ly / S->B->t);
}

/* Write job J's scene (what: its description) and report its state: 1 done (summary in *sm; its
   wall time includes the coarse run's), 0 missing (*run: the job to run next), or a negative
   error code. With --coarse F, J is run in two jobs (mesh sequencing, lce_fem_interpolate): <out>_coarse on
   F times J's nodes per length in J's box with the base protocol, then J from its final state
   (start = <out>_coarse.ckpt) at the protocol's last value, without noise: the pattern forms on
   the cheap mesh and the fine mesh only refines it. */
static int cell_job_prepare(const cell_state *S, const cell_job *J, const char *what, cell_summary *sm, cell_job *run)
{
    const cell_params *P = S->P;
    const scene_t *b = &S->B->sc;
    cell_job C;
    cell_summary cs;
    char cwhat[200], start[CELL_PATH + 8], last[40];
    const char *ex[2 * 10];
    const int seq = P->coarse > 0;
    int n = 0, st, rc;
    if (seq) {
        C = *J;
        C.nx = (int)floor(J->nx * P->coarse + 0.5); if (C.nx < 2) C.nx = 2;
        C.ny = (int)floor(J->ny * P->coarse + 0.5); if (C.ny < 2) C.ny = 2;
        C.nz = (int)floor((J->nz - 1) * P->coarse + 0.5) + 1; if (C.nz < 2) C.nz = 2;
        snprintf(C.out, sizeof C.out, "%.900s_coarse", J->out);
        snprintf(C.scene, sizeof C.scene, "%.999s.scene", C.out);
        snprintf(C.summary, sizeof C.summary, "%.999s_summary.txt", C.out);
        snprintf(cwhat, sizeof cwhat, "coarse run (nodes x %.3g) of %.150s", P->coarse, what);
        if ((rc = cell_job_write(S, &C, cwhat, NULL, 0))) return -rc;
        snprintf(start, sizeof start, "%s.ckpt", C.out);
        ex[n++] = "start"; ex[n++] = start;
        ex[n++] = "noise"; ex[n++] = "0";
        if (b->ramp != RAMP_NONE) {
            static const char *drop[] = {"ramp", "ramp_from", "ramp_to", "ramp_step", "unload", "unload_to", "noise_each_stage", NULL};
            int d;
            for (d = 0; drop[d]; d++) { ex[n++] = drop[d]; ex[n++] = NULL; }
            snprintf(last, sizeof last, "%.17g", b->unload ? b->unload_to : b->ramp_to);
            ex[n++] = b->ramp == RAMP_F ? "f" : "lambda_s"; ex[n++] = last;
        }
    }
    if ((rc = cell_job_write(S, J, what, n ? ex : NULL, n / 2))) return -rc;
    st = cell_job_status(J, sm);
    if (!seq) {
        if (st == 0) *run = *J;
        return st;
    }
    if (st != 0) {
        if (st == 1 && sm->wall >= 0 && cell_job_status(&C, &cs) == 1) { if (cs.wall >= 0) sm->wall += cs.wall; cell_summary_free(&cs); }
        return st;
    }
    st = cell_job_status(&C, &cs);
    if (st < 0) return st;
    if (st == 1) cell_summary_free(&cs);
    *run = st == 1 ? *J : C;
    return 0;
}

/* Walk the windows from the first, as far as the finished runs allow. Fills S->todo with the
   missing jobs of the first unfinished step (a window, or the optimum cells). Returns CELL_OK,
   or an error code. */
static int cell_state_build(cell_state *S)
{
    const cell_params *P = S->P;
    int pc = 0, qc = 0, w, k;
    S->nwin = 0; S->converged = 0; S->ntodo = 0; S->nstep = 0;
    for (w = 0; w < P->max_windows; w++) {
        cell_window *W = &S->win[S->nwin++];
        int i, j, missing = 0, dp, dq, v;
        memset(W, 0, sizeof *W);
        W->pc = pc; W->qc = qc; W->decision = 2;
        for (j = -1; j <= 1; j++)
            for (i = -1; i <= 1; i++) {
                cell_job J;
                cell_summary sm;
                char name[64], what[160];
                int st;
                k = (j + 1) * 3 + (i + 1);
                cell_cell_name(name, sizeof name, pc + i, qc + j);
                cell_job_make(&J, S, name, S->a1 + (pc + i) * S->dx, S->a2 + (qc + j) * S->dy, 1.0);
                if (!(J.Lx > 0 && J.Ly > 0)) {
                    fprintf(stderr, "lce-cell: window %d reaches Lx = %g, Ly = %g <= 0: the estimate or the landscape is off\n", w, J.Lx, J.Ly);
                    return CELL_EFAIL;
                }
                cell_window_what(what, sizeof what, S, w, pc + i, qc + j, &J);
                st = cell_job_prepare(S, &J, what, &sm, &S->todo[S->ntodo]);
                if (st < 0) return -st;
                S->stepjobs[S->nstep++] = J;
                if (st == 0) { S->ntodo++; missing++; W->E[k] = HUGE_VAL; continue; }
                W->E[k] = sm.epv; W->amp[k] = sm.have_amp ? sm.amp : -1; W->conv[k] = sm.converged; W->wall[k] = sm.wall;
                W->shape[k] = cell_shape(&sm);
                cell_summary_free(&sm);
            }
        if (missing) return CELL_OK;
        W->done = 1;
        {
            double u[9], vv[9];
            for (k = 0; k < 9; k++) { u[k] = k % 3 - 1; vv[k] = k / 3 - 1; }
            if (cell_fit_quadratic(W->c, 9, u, vv, W->E)) { fprintf(stderr, "lce-cell: window %d: the quadratic fit is singular\n", w); return CELL_EFAIL; }
        }
        v = cell_window_decide(W->c, W->E, &dp, &dq, &W->us, &W->vs);
        W->decision = v;
        if (v == 0) {
            S->converged = 1;
            S->a1s = S->a1 + (pc + W->us) * S->dx;
            S->a2s = S->a2 + (qc + W->vs) * S->dy;
            S->Es = cell_quad_eval(W->c, W->us, W->vs);
            S->nstep = 0;
            return CELL_OK;
        }
        if (v < 0) {
            fprintf(stderr, "lce-cell: window %d (centre Lx/t = %.4f, Ly/t = %.4f): the fit is not convex and the centre is the lowest run: "
                            "no direction to move (noisy energies? converge the runs tighter)\n",
                    w, (S->a1 + pc * S->dx) / S->B->t, (S->a2 + qc * S->dy) / S->B->t);
            return CELL_EFAIL;
        }
        if (!P->quiet && w >= S->nprinted && (S->nprinted = w + 1) > 0)
            fprintf(stderr, "lce-cell: window %d (centre %+d, %+d): minimum outside (u*, v*) = (%.3f, %.3f)%s: moving by (%+d, %+d) steps\n",
                    w, pc, qc, W->us, W->vs, (W->us == 0 && W->vs == 0) ? " (fit not convex)" : "", dp, dq);
        pc += dp; qc += dq;
        S->nstep = 0;
        for (k = 0; k < S->nwin; k++)
            if (S->win[k].pc == pc && S->win[k].qc == qc) {
                fprintf(stderr, "lce-cell: the window returns to centre (%+d, %+d): the landscape has no clear minimum at this resolution\n", pc, qc);
                return CELL_EFAIL;
            }
    }
    fprintf(stderr, "lce-cell: no window holds the minimum after %d windows (--max-windows)\n", P->max_windows);
    return CELL_EFAIL;
}

/* the optimum cell(s): m = 1 (--fine), 2 (--fine2). With --step-nodes and a refinement of 1 the
   optimum, rounded to whole base spacings, may be a cell of a window already run: the same box,
   mesh and protocol, so the same run (bitwise); that cell is taken instead of running it again
   (*what then names it). Returns 1 when a window cell is taken, else 0. */
static int cell_opt_job(cell_job *J, const cell_state *S, int m, char *what, size_t nwhat)
{
    const double refine = m == 1 ? S->P->fine : S->P->fine2;
    int w, k, hit = 0;
    cell_job_make(J, S, m == 1 ? "opt1" : "opt2", S->a1s, S->a2s, refine);
    if (!(S->P->step_nodes > 0 && refine == 1)) return 0;
    for (w = 0; w < S->nwin; w++)
        for (k = 0; k < 9; k++) {
            const int p = S->win[w].pc + k % 3 - 1, q = S->win[w].qc + k / 3 - 1;
            char name[64];
            cell_job W;
            cell_cell_name(name, sizeof name, p, q);
            cell_job_make(&W, S, name, S->a1 + p * S->dx, S->a2 + q * S->dy, 1.0);
            if (W.nx != J->nx || W.ny != J->ny || W.nz != J->nz) continue;
            *J = W; hit = 1; /* the last window holding it wrote its scene last: the same text */
            cell_window_what(what, nwhat, S, w, p, q, &W);
        }
    return hit;
}

/* ---- running jobs --------------------------------------------------------------------------- */
static double cell_now(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

static volatile sig_atomic_t cell_stop = 0;
static void cell_on_sigint(int s) { (void)s; cell_stop = 1; }

/* run each job as 'fem [-r] scene' (resume when its checkpoint exists), njobs at a time, output to
   <out>.run.txt. Returns CELL_OK, CELL_EFAIL (some failed: named), CELL_EINT. */
static int cell_run_jobs(const cell_params *P, const cell_job *J, int n)
{
    pid_t pid[64];
    int who[64], nrun = 0, next = 0, failed = 0, k, forwarded = 0, ndone = 0;
    double t0 = cell_now();
    struct sigaction sa, old;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = cell_on_sigint; /* no SA_RESTART: wait() returns EINTR, so the interrupt is seen at once */
    sigemptyset(&sa.sa_mask);
    sigaction(SIGINT, &sa, &old);
    while ((next < n && !cell_stop) || nrun > 0) {
        while (nrun < P->jobs && next < n && !cell_stop) {
            char ck[CELL_PATH + 8], log[CELL_PATH + 12];
            int resume;
            pid_t c;
            snprintf(ck, sizeof ck, "%s.ckpt", J[next].out);
            snprintf(log, sizeof log, "%s.run.txt", J[next].out);
            resume = cell_exists(ck);
            cell_mkdirs(J[next].out);
            if (!P->quiet) fprintf(stderr, "lce-cell: run %s %s%s (output %s)\n", P->fem, resume ? "-r " : "", J[next].scene, log);
            fflush(NULL);
            c = fork();
            if (c < 0) { fprintf(stderr, "lce-cell: fork: %s\n", strerror(errno)); failed++; next++; continue; }
            if (c == 0) {
                int fd = open(log, O_WRONLY | O_CREAT | O_TRUNC, 0666);
                signal(SIGINT, SIG_DFL);
                if (fd >= 0) { dup2(fd, 1); dup2(fd, 2); close(fd); }
                if (resume) execl(P->fem, P->fem, "-r", J[next].scene, (char *)NULL);
                else execl(P->fem, P->fem, J[next].scene, (char *)NULL);
                fprintf(stderr, "lce-cell: cannot run %s: %s\n", P->fem, strerror(errno));
                _exit(127);
            }
            pid[nrun] = c; who[nrun] = next; nrun++; next++;
        }
        if (cell_stop && !forwarded) { /* Ctrl-C reaches the jobs from the terminal; a kill -INT of lce-cell alone is passed on */
            int i;
            for (i = 0; i < nrun; i++) kill(pid[i], SIGINT);
            forwarded = 1;
        }
        if (nrun > 0) {
            int st, i;
            pid_t c = wait(&st);
            if (c < 0) { if (errno == EINTR) continue; break; }
            for (i = 0; i < nrun; i++) if (pid[i] == c) break;
            if (i == nrun) continue;
            k = who[i];
            if (!(WIFEXITED(st) && WEXITSTATUS(st) == 0)) {
                int code = WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
                if (code == 130 || (WIFSIGNALED(st) && WTERMSIG(st) == SIGINT)) cell_stop = 1;
                else {
                    fprintf(stderr, "lce-cell: job %s failed (exit %d); see %s.run.txt\n", J[k].scene, code, J[k].out);
                    failed++;
                }
            }
            pid[i] = pid[nrun - 1]; who[i] = who[nrun - 1]; nrun--;
            if (cell_stop) continue; /* an interrupted job is not done */
            ndone++;
            if (!P->quiet) {
                double el = cell_now() - t0, left = ndone > 0 ? el / ndone * (n - ndone) : 0;
                fprintf(stderr, "lce-cell: %d/%d jobs of this step done, elapsed %.0f s, ~%.0f s left\n", ndone, n, el, left);
            }
        }
    }
    sigaction(SIGINT, &old, NULL);
    if (cell_stop) { fprintf(stderr, "lce-cell: interrupted; rerun the same command to resume\n"); return CELL_EINT; }
    return failed ? CELL_EFAIL : CELL_OK;
}

/* job list (one command a line) and a make fragment of the given jobs */
static int cell_write_joblists(const cell_state *S, const cell_job *J, int n)
{
    cell_buf t = {NULL, 0, 0, 0}, m = {NULL, 0, 0, 0};
    char pt[CELL_PATH + 16], pm[CELL_PATH + 16];
    int k, rc = CELL_OK;
    cell_bprintf(&t, "%s", "");
    for (k = 0; k < n; k++) cell_bprintf(&t, "%s %s\n", S->P->fem, J[k].scene);
    cell_bprintf(&m, "# lce-cell jobs: make -f %s_jobs.mk -j N cells\nLCE_FEM ?= %s\nCELL_SUMMARIES =", S->P->prefix, S->P->fem);
    for (k = 0; k < n; k++) cell_bprintf(&m, " %s", J[k].summary);
    cell_bprintf(&m, "\ncells: $(CELL_SUMMARIES)\n.PHONY: cells\n");
    for (k = 0; k < n; k++) cell_bprintf(&m, "%s: %s\n\t$(LCE_FEM) $$(test -f %s.ckpt && echo -r) %s > %s.run.txt 2>&1\n",
                                         J[k].summary, J[k].scene, J[k].out, J[k].scene, J[k].out);
    snprintf(pt, sizeof pt, "%s_jobs.txt", S->P->prefix);
    snprintf(pm, sizeof pm, "%s_jobs.mk", S->P->prefix);
    if (t.bad || m.bad || cell_write_if_changed(pt, t.s) || cell_write_if_changed(pm, m.s)) {
        fprintf(stderr, "lce-cell: cannot write %s / %s\n", pt, pm); rc = CELL_EFAIL;
    }
    free(t.s); free(m.s);
    return rc;
}

/* ---- outputs of the search ------------------------------------------------------------------ */
static int cell_material(lce_material_t *m, lce_table_t **tab, const cell_base *B)
{
    char err[512];
    lce_result r;
    *m = scene_material(&B->sc);
    *tab = NULL;
    if (m->law == LCE_LAW_R1 || m->law == LCE_LAW_R2) {
        r = lce_tab_load(tab, B->sc.table, err, sizeof err);
        if (r == LCE_OK) r = lce_tab_material(m, *tab, 0);
        if (r != LCE_OK) { fprintf(stderr, "lce-cell: %s: table '%s': %s %s\n", B->path, B->sc.table, lce_result_string(r), err); return CELL_EINPUT; }
    }
    return CELL_OK;
}

static int last_done(const cell_state *S)
{
    int w, l = -1;
    for (w = 0; w < S->nwin; w++) if (S->win[w].done) l = w;
    return l;
}

static int cell_write_landscape(const cell_state *S)
{
    const cell_window *W;
    char path[CELL_PATH + 32];
    double eref, t = S->B->t, dx = S->dx, dy = S->dy, xs[3][3], ys[3][3], fx[3][41], fy[3][41], ox[1], oy[1];
    char lab[6][64];
    lce_svg_series_t ser[7];
    lce_svg_plot_t pl;
    static const char *col[3] = {"#1f77b4", "#d62728", "#2ca02c"};
    cell_buf b = {NULL, 0, 0, 0};
    int w, k, j, i, ns = 0, last = -1, rc = CELL_OK;
    char title[200];
    cell_bprintf(&b, "# lce-cell landscape: energy per reference volume of the calibrated cells; t = %.10g, steps %.10g t (x), %.10g t (y);"
                     " fit E = c0 + c1 u + c2 v + c3 u^2 + c4 u v + c5 v^2, u = (Lx - Lx_centre)/step_x, v likewise\n", t, dx / t, dy / t);
    cell_bprintf(&b, "window,p,q,Lx_over_t,Ly_over_t,nx,ny,nz,energy_density,amplitude_over_t,converged,fit,wall_s\n");
    for (w = 0; w < S->nwin; w++) {
        W = &S->win[w];
        if (!W->done) continue;
        last = w;
        for (k = 0; k < 9; k++) {
            int p = W->pc + k % 3 - 1, q = W->qc + k / 3 - 1;
            cell_job J;
            char nm[64];
            cell_cell_name(nm, sizeof nm, p, q);
            cell_job_make(&J, S, nm, S->a1 + p * dx, S->a2 + q * dy, 1.0);
            cell_bprintf(&b, "%d,%d,%d,%.8f,%.8f,%d,%d,%d,%.12e,%.6f,%d,%.12e,%.1f\n", w, p, q, J.Lx / t, J.Ly / t, J.nx, J.ny, J.nz,
                         W->E[k], W->amp[k], W->conv[k], cell_quad_eval(W->c, k % 3 - 1, k / 3 - 1), W->wall[k]);
        }
        {
            double r2 = 0, sp = 0, mn = W->E[0], mx = W->E[0];
            int nc = 0, ncr, nst;
            for (k = 0; k < 9; k++) {
                double e = W->E[k] - cell_quad_eval(W->c, k % 3 - 1, k / 3 - 1);
                r2 += e * e; nc += !W->conv[k];
                mn = W->E[k] < mn ? W->E[k] : mn; mx = W->E[k] > mx ? W->E[k] : mx;
            }
            sp = mx - mn;
            for (k = 0, ncr = nst = 0; k < 9; k++) { ncr += W->shape[k] == 1; nst += W->shape[k] == 0; }
            cell_bprintf(&b, "# window %d fit c = %.10e %.10e %.10e %.10e %.10e %.10e; rms residual %.3e (spread of E %.3e); "
                             "%d of 9 runs not converged; %s", w, W->c[0], W->c[1], W->c[2], W->c[3], W->c[4], W->c[5],
                         sqrt(r2 / 9), sp, nc, W->decision == 0 ? "minimum inside" : "minimum outside: moved");
            if (ncr && nst) cell_bprintf(&b, "; mixes %d cross-hatch and %d stripe cells: the fit joins two branches", ncr, nst);
            cell_bprintf(&b, "\n");
            if (nc && !S->P->quiet && w == last_done(S))
                fprintf(stderr, "lce-cell: note: window %d: %d of 9 runs did not converge (their summaries say not-converged)\n", w, nc);
            /* a quadratic fitted across a change of pattern has its minimum at the branches'
               boundary as readily as at an optimum of either (Table S1 #4 on t/15) */
            if (ncr && nst && w == last_done(S))
                fprintf(stderr, "lce-cell: warning: window %d mixes %d cross-hatch and %d stripe cells: the quadratic joins two branches, "
                                "so its minimum may be their boundary, not an optimum (each run's summary has its wave vectors)\n", w, ncr, nst);
        }
    }
    if (S->converged)
        cell_bprintf(&b, "# optimum a1/t = %.6f, a2/t = %.6f, fitted energy density %.12e\n", S->a1s / t, S->a2s / t, S->Es);
    snprintf(path, sizeof path, "%s_landscape.csv", S->P->prefix);
    if (b.bad || cell_write_if_changed(path, b.s)) { fprintf(stderr, "lce-cell: cannot write %s\n", path); rc = CELL_EFAIL; }
    free(b.s);
    if (last < 0) return rc;
    /* SVG: E/V against Lx/t for the three Ly of the last window, its fitted curves, the optimum */
    W = &S->win[last];
    eref = W->E[0];
    for (k = 1; k < 9; k++) eref = W->E[k] < eref ? W->E[k] : eref;
    if (S->converged) eref = S->Es;
    memset(ser, 0, sizeof ser);
    for (j = 0; j < 3; j++) {
        for (i = 0; i < 3; i++) { xs[j][i] = (S->a1 + (W->pc + i - 1) * dx) / t; ys[j][i] = W->E[3 * j + i] - eref; }
        for (i = 0; i < 41; i++) {
            double u = -1.25 + 2.5 * i / 40.0;
            fx[j][i] = (S->a1 + (W->pc + u) * dx) / t; fy[j][i] = cell_quad_eval(W->c, u, j - 1) - eref;
        }
        snprintf(lab[j], sizeof lab[j], "Ly/t = %.3f", (S->a2 + (W->qc + j - 1) * dy) / t);
        ser[ns].x = xs[j]; ser[ns].y = ys[j]; ser[ns].n = 3; ser[ns].style = 1; ser[ns].color = col[j]; ser[ns].label = lab[j]; ns++;
        ser[ns].x = fx[j]; ser[ns].y = fy[j]; ser[ns].n = 41; ser[ns].style = 0; ser[ns].color = col[j]; ns++;
    }
    if (S->converged) {
        ox[0] = S->a1s / t; oy[0] = 0;
        snprintf(lab[3], sizeof lab[3], "optimum (%.3f, %.3f)", S->a1s / t, S->a2s / t);
        ser[ns].x = ox; ser[ns].y = oy; ser[ns].n = 1; ser[ns].style = 1; ser[ns].color = "black"; ser[ns].label = lab[3]; ns++;
    }
    memset(&pl, 0, sizeof pl);
    snprintf(title, sizeof title, "unit-cell energy landscape, window %d (lines: quadratic fit); E_ref = %.10g", last, eref);
    pl.title = title; pl.xlabel = "Lx / t"; pl.ylabel = "E/V - E_ref (energy per reference volume)";
    pl.series = ser; pl.nseries = ns;
    snprintf(path, sizeof path, "%s_landscape.svg", S->P->prefix);
    if (lce_svg_plot_write(path, &pl) != LCE_OK) { fprintf(stderr, "lce-cell: cannot write %s\n", path); rc = CELL_EFAIL; }
    return rc;
}

/* merge rows into a CSV keyed by its first two columns and the mesh (last column) */
static int cell_merge_rows(const char *path, const char *header, const char *rows)
{
    char *old = cell_read_text(path, NULL), *s;
    cell_buf b = {NULL, 0, 0, 0};
    int rc = CELL_OK;
    cell_bprintf(&b, "%s\n", header);
    for (s = old; s && *s;) {
        char *e = strchr(s, '\n');
        size_t len = e ? (size_t)(e - s) : strlen(s);
        int keep = len > 0 && strncmp(s, header, strlen(header)) != 0;
        if (keep) {
            const char *r = rows;
            while (*r) {   /* same lambda_s,alpha and mesh as a new row: replaced */
                const char *re = strchr(r, '\n');
                size_t rl = re ? (size_t)(re - r) : strlen(r);
                const char *c1 = memchr(r, ',', rl), *c2 = c1 ? memchr(c1 + 1, ',', rl - (size_t)(c1 + 1 - r)) : NULL;
                const char *m1 = r + rl, *m2 = s + len;
                while (m1 > r && m1[-1] != ',') m1--;
                while (m2 > s && m2[-1] != ',') m2--;
                if (c2 && (size_t)(c2 - r) < len && !memcmp(s, r, (size_t)(c2 - r)) && s[c2 - r] == ',' &&
                    (size_t)(r + rl - m1) == (size_t)(s + len - m2) && !memcmp(m1, m2, (size_t)(r + rl - m1))) keep = 0;
                r += rl + (re ? 1 : 0);
            }
        }
        if (keep) cell_bprintf(&b, "%.*s\n", (int)len, s);
        s += len + (e ? 1 : 0);
    }
    cell_bprintf(&b, "%s", rows);
    cell_mkdirs(path);
    if (b.bad || cell_write_if_changed(path, b.s)) { fprintf(stderr, "lce-cell: cannot write %s\n", path); rc = CELL_EFAIL; }
    free(old); free(b.s);
    return rc;
}

static const char *cell_header = "lambda_s,alpha,a1_over_t,a2_over_t,amplitude_over_t,energy_density,mesh";

static int cell_write_rows(const cell_state *S, const cell_summary *sm, const cell_job *J, int nm)
{
    lce_material_t m;
    lce_table_t *tab;
    cell_buf b = {NULL, 0, 0, 0};
    char path[CELL_PATH + 32];
    int k, rc = cell_material(&m, &tab, S->B);
    if (rc) return rc;
    if (tab) lce_tab_free(tab);
    for (k = 0; k < nm; k++)
        cell_bprintf(&b, "%.6g,%.6g,%.6f,%.6f,%.6f,%.12e,%dx%dx%d\n", m.lambda_s, m.alpha, J[k].Lx / S->B->t, J[k].Ly / S->B->t,
                     sm[k].amp, sm[k].epv, J[k].nx, J[k].ny, J[k].nz);
    snprintf(path, sizeof path, "%s_cells_row.csv", S->P->prefix);
    rc = b.bad ? CELL_EFAIL : cell_merge_rows(path, cell_header, b.s);
    if (!rc && S->P->cells_csv) rc = cell_merge_rows(S->P->cells_csv, cell_header, b.s);
    if (!rc) printf("cells row(s) in %s%s%s:\n%s", path, S->P->cells_csv ? " and " : "", S->P->cells_csv ? S->P->cells_csv : "", b.s);
    free(b.s);
    return rc;
}

/* wall times: the distinct calibrated runs and the optimum cells, and what N parallel jobs make of
   them (each window's runs are independent; the windows and the optimum follow one another) */
static void cell_cost_report(const cell_state *S, const cell_summary *sm, int nm)
{
    int w, k, i, nr = 0, seen_n = 0;
    double tot = 0, opt = 0, crit[5] = {0, 0, 0, 0, 0};
    static const int NJ[5] = {1, 2, 3, 9, 64};
    int seen[CELL_MAXWIN * 9][2];
    for (w = 0; w < S->nwin; w++) {
        const cell_window *W = &S->win[w];
        double win_t[9];
        int nw = 0, j;
        if (!W->done) continue;
        for (k = 0; k < 9; k++) {
            int p = W->pc + k % 3 - 1, q = W->qc + k / 3 - 1, dup = 0;
            for (i = 0; i < seen_n; i++) if (seen[i][0] == p && seen[i][1] == q) dup = 1;
            if (dup || W->wall[k] < 0) continue;
            seen[seen_n][0] = p; seen[seen_n][1] = q; seen_n++;
            win_t[nw++] = W->wall[k]; tot += W->wall[k]; nr++;
        }
        /* greedy longest-first on N workers: the window's makespan */
        for (j = 0; j < 5; j++) {
            double lane[64];
            int a, b;
            double sorted[9];
            memcpy(sorted, win_t, sizeof(double) * nw);
            for (a = 0; a < nw; a++) for (b = a + 1; b < nw; b++) if (sorted[b] > sorted[a]) { double x = sorted[a]; sorted[a] = sorted[b]; sorted[b] = x; }
            for (a = 0; a < NJ[j]; a++) lane[a] = 0;
            for (a = 0; a < nw; a++) { int m = 0; for (b = 1; b < NJ[j]; b++) if (lane[b] < lane[m]) m = b; lane[m] += sorted[a]; }
            { double mk = 0; for (a = 0; a < NJ[j]; a++) mk = lane[a] > mk ? lane[a] : mk; crit[j] += mk; }
        }
    }
    for (k = 0; k < nm; k++) if (sm[k].wall > 0) opt += sm[k].wall;
    printf("cost: %d calibrated runs, %.1f s of wall time in all (as each ran); optimum cell(s) %.1f s\n", nr, tot, opt);
    printf("cost: the calibrated windows with N parallel jobs (longest first):");
    for (k = 0; k < 5; k++) printf(" N=%d %.1f s%s", NJ[k], crit[k], k < 4 ? "," : "\n");
}

/* ---- the search driver ---------------------------------------------------------------------- */
static int cell_search(cell_state *S)
{
    const cell_params *P = S->P;
    for (;;) {
        int rc = cell_state_build(S), k, nm, nfin = 0;
        cell_job opt[2];
        cell_summary sm[2];
        if (rc) return rc;
        if (!S->converged) {
            rc = cell_write_joblists(S, S->todo, S->ntodo);
            if (rc) return rc;
            if (P->mode == 1 || P->mode == 3) {
                cell_write_landscape(S);
                printf("window %d (centre %+d, %+d): %d of 9 runs missing; jobs in %s_jobs.txt and %s_jobs.mk\n", S->nwin - 1,
                       S->win[S->nwin - 1].pc, S->win[S->nwin - 1].qc, S->ntodo, P->prefix, P->prefix);
                return CELL_OK;
            }
            rc = cell_run_jobs(P, S->todo, S->ntodo);
            if (rc) return rc;
            continue;
        }
        /* converged: the optimum cell(s) on the finer mesh(es) */
        nm = P->fine2 > 0 ? 2 : 1;
        S->ntodo = 0;
        for (k = 0; k < nm; k++) {
            char what[200];
            int st, reused;
            snprintf(what, sizeof what, "optimum cell a1/t = %.6f, a2/t = %.6f, spacing / %.3g", S->a1s / S->B->t, S->a2s / S->B->t,
                     k ? P->fine2 : P->fine);
            reused = cell_opt_job(&opt[k], S, k + 1, what, sizeof what);
            if (reused && !P->quiet && !S->opt_printed)
                fprintf(stderr, "lce-cell: optimum cell %d (%dx%dx%d nodes) is a window's cell (%s): its run is taken, not repeated\n", k + 1,
                        opt[k].nx, opt[k].ny, opt[k].nz, opt[k].out);
            st = cell_job_prepare(S, &opt[k], what, &sm[k], &S->todo[S->ntodo]);
            if (st < 0) { for (st = 0; st < k && st < nfin; st++) cell_summary_free(&sm[st]); return -st; }
            if (st == 0) S->ntodo++;
            else nfin++;
            if (st == 1 && reused) sm[k].wall = 0; /* no time of its own: the window's cost has it */
        }
        if ((rc = cell_write_joblists(S, S->todo, S->ntodo))) return rc;
        if ((rc = cell_write_landscape(S))) return rc;
        if (!S->opt_printed++) printf("optimum: a1/t = %.6f, a2/t = %.6f (fitted energy density %.10e, window %d)\n", S->a1s / S->B->t,
               S->a2s / S->B->t, S->Es, S->nwin - 1);
        if (S->ntodo > 0) {
            for (k = 0; k < nfin; k++) cell_summary_free(&sm[k]);
            if (P->mode == 2) { if ((rc = cell_run_jobs(P, S->todo, S->ntodo))) return rc; continue; }
            printf("optimum cell(s): %d run(s) missing; jobs in %s_jobs.txt and %s_jobs.mk\n", S->ntodo, P->prefix, P->prefix);
            return CELL_OK;
        }
        for (k = 0; k < nm; k++)
            printf("optimum cell %d (%dx%dx%d nodes): energy density %.10e, amplitude/t %.6f%s\n", k + 1, opt[k].nx, opt[k].ny,
                   opt[k].nz, sm[k].epv, sm[k].amp, sm[k].converged ? "" : " (NOT converged)");
        for (k = 0; k < nm; k++) {
            int q;
            if (sm[k].nmode < 1) continue;
            printf("optimum cell %d wave vectors (mx, my), angle to n0:", k + 1);
            for (q = 0; q < sm[k].nmode; q++)
                printf(" (%d, %d) %.2f deg%s", sm[k].mode_m[q][0], sm[k].mode_m[q][1], sm[k].mode_angle[q], q + 1 < sm[k].nmode ? "," : "\n");
        }
        if (nm == 2)
            printf("mesh convergence: |E1 - E2| / |E2| = %.3e\n", fabs(sm[0].epv - sm[1].epv) / fabs(sm[1].epv));
        cell_cost_report(S, sm, nm);
        rc = cell_write_rows(S, sm, opt, nm);
        for (k = 0; k < nm; k++) cell_summary_free(&sm[k]);
        return rc;
    }
}

/* ---- the onset in f ------------------------------------------------------------------------- */
/* E0(f): energy density of the flat base state F = I + gamma z (x) z (free top) of the mixture at f */
static int cell_base_energy(double *E0, double *gamma, const lce_material_t *m0, double f)
{
    lce_material_t m = *m0;
    double F[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1}, g;
    lce_result r;
    m.f = f;
    r = lce_stab_base_state(&m, &g, NULL);
    if (r == LCE_OK) { F[8] = 1 + g; r = lce_law_energy(&m, F, E0); }
    if (r != LCE_OK) { fprintf(stderr, "lce-cell: base state at f = %g: %s\n", f, lce_result_string(r)); return CELL_EFAIL; }
    *gamma = g;
    return CELL_OK;
}

static int cell_onset_collect(const cell_state *S, const cell_job *J)
{
    cell_summary sm;
    lce_material_t m;
    lce_table_t *tab = NULL;
    char csv[CELL_PATH + 32], path[CELL_PATH + 32];
    cell_buf b = {NULL, 0, 0, 0};
    double *x, *ya, *ye, fon = -1, dmax = 0, fdmax = 0, th = S->P->threshold;
    int k, kmax = 0, rc, i, j;
    lce_svg_series_t ser[2];
    lce_svg_plot_t pl;
    rc = cell_summary_read(&sm, J->summary);
    if (rc < 0) { fprintf(stderr, "lce-cell: %s: the onset run has not finished (run it: %s %s)\n", J->summary, S->P->fem, J->scene); return CELL_EINPUT; }
    if (rc) return rc;
    if (sm.ns < 2) { fprintf(stderr, "lce-cell: %s: fewer than two stage lines\n", J->summary); cell_summary_free(&sm); return CELL_EINPUT; }
    if ((rc = cell_material(&m, &tab, S->B))) { cell_summary_free(&sm); return rc; }
    x = (double *)malloc(3 * (size_t)sm.ns * sizeof(double));
    if (!x) { cell_summary_free(&sm); if (tab) lce_tab_free(tab); return CELL_EFAIL; }
    ya = x + sm.ns; ye = ya + sm.ns;
    for (k = 1; k < sm.ns; k++) if (sm.sp[k] > sm.sp[kmax]) kmax = k;
    cell_bprintf(&b, "f,direction,amplitude_over_t,E_over_E0\n");
    for (k = 0; k < sm.ns && !rc; k++) {
        double E0, g;
        rc = cell_base_energy(&E0, &g, &m, sm.sp[k]);
        if (rc) break;
        x[k] = sm.sp[k]; ya[k] = sm.sa[k]; ye[k] = sm.se[k] / E0;
        cell_bprintf(&b, "%.6f,%s,%.6f,%.10f\n", x[k], k <= kmax ? "cooling" : "heating", ya[k], ye[k]);
    }
    if (tab) lce_tab_free(tab);
    if (!rc) {
        snprintf(csv, sizeof csv, "%s_onset_f.csv", S->P->prefix);
        if (S->P->onset_csv) snprintf(csv, sizeof csv, "%s", S->P->onset_csv);
        cell_mkdirs(csv);
        if (b.bad || cell_write_if_changed(csv, b.s)) { fprintf(stderr, "lce-cell: cannot write %s\n", csv); rc = CELL_EFAIL; }
    }
    if (!rc) {
        for (k = 1; k <= kmax; k++)
            if (ya[k] > th && ya[k - 1] <= th) { fon = x[k - 1] + (th - ya[k - 1]) * (x[k] - x[k - 1]) / (ya[k] - ya[k - 1]); break; }
        for (i = kmax + 1; i < sm.ns; i++)
            for (j = 0; j <= kmax; j++)
                if (fabs(x[i] - x[j]) < 1e-9 && fabs(ya[i] - ya[j]) > dmax) { dmax = fabs(ya[i] - ya[j]); fdmax = x[i]; }
        memset(ser, 0, sizeof ser);
        ser[0].x = x; ser[0].y = ya; ser[0].n = kmax + 1; ser[0].label = "cooling (f up)"; ser[0].style = 2;
        ser[1].x = x + kmax; ser[1].y = ya + kmax; ser[1].n = sm.ns - kmax; ser[1].label = "heating (f down)"; ser[1].style = 2;
        memset(&pl, 0, sizeof pl);
        pl.title = "onset in f on the optimum cell"; pl.xlabel = "f"; pl.ylabel = "amplitude / t";
        pl.series = ser; pl.nseries = sm.ns > kmax + 1 ? 2 : 1;
        snprintf(path, sizeof path, "%s_onset_amplitude.svg", S->P->prefix);
        if (lce_svg_plot_write(path, &pl) != LCE_OK) { fprintf(stderr, "lce-cell: cannot write %s\n", path); rc = CELL_EFAIL; }
        ser[0].y = ye; ser[1].y = ye + kmax;
        pl.ylabel = "E / E0 (E0: flat base state at the same f)"; pl.title = "energy of the pattern against the flat state";
        snprintf(path, sizeof path, "%s_onset_energy.svg", S->P->prefix);
        if (!rc && lce_svg_plot_write(path, &pl) != LCE_OK) { fprintf(stderr, "lce-cell: cannot write %s\n", path); rc = CELL_EFAIL; }
    }
    if (!rc) {
        cell_buf r = {NULL, 0, 0, 0};
        cell_bprintf(&r, "onset: %s (%d stages, %d cooling)\n", csv, sm.ns, kmax + 1);
        if (fon >= 0) cell_bprintf(&r, "onset on cooling: f = %.6f (amplitude/t crosses %g, linear interpolation)\n", fon, th);
        else cell_bprintf(&r, "onset on cooling: none (amplitude/t stays <= %g)\n", th);
        cell_bprintf(&r, "largest |amplitude cooling - heating| / t: %.6g (at f = %.6f)%s\n", dmax, fdmax,
                     sm.converged ? "" : "; some stages NOT converged");
        snprintf(path, sizeof path, "%s_onset_report.txt", S->P->prefix);
        if (r.bad || cell_write_if_changed(path, r.s)) { fprintf(stderr, "lce-cell: cannot write %s\n", path); rc = CELL_EFAIL; }
        else fputs(r.s, stdout);
        free(r.s);
    }
    free(x); free(b.s);
    cell_summary_free(&sm);
    return rc;
}

static int cell_onset(cell_state *S)
{
    const cell_params *P = S->P;
    cell_job J;
    char from[32], step[32], what[200];
    const char *extra[2 * 7];
    int rc, st;
    cell_summary sm;
    if (P->onset_run) {   /* a ramp run elsewhere (another step, another range): collect it as it is */
        if (P->mode != 3) { fprintf(stderr, "lce-cell: --onset-run is for --collect\n"); return CELL_EUSAGE; }
        memset(&J, 0, sizeof J);
        snprintf(J.summary, sizeof J.summary, "%s", P->onset_run);
        snprintf(J.scene, sizeof J.scene, "%s", P->onset_run);
        return cell_onset_collect(S, &J);
    }
    if (P->lx > 0) { S->a1s = P->lx; S->a2s = P->ly; }
    else {
        if ((rc = cell_state_build(S))) return rc;
        if (!S->converged) { fprintf(stderr, "lce-cell: --onset: the search has no optimum yet (run the search, or give the cell as --lx/--ly)\n"); return CELL_EINPUT; }
    }
    cell_job_make(&J, S, "onset", S->a1s, S->a2s, P->fine);
    snprintf(from, sizeof from, "%.10g", P->f_from);
    snprintf(step, sizeof step, "%.10g", P->f_step);
    extra[0] = "ramp"; extra[1] = "f"; extra[2] = "ramp_from"; extra[3] = from; extra[4] = "ramp_to"; extra[5] = "1";
    extra[6] = "ramp_step"; extra[7] = step; extra[8] = "unload"; extra[9] = "1"; extra[10] = "unload_to"; extra[11] = from;
    extra[12] = "f"; extra[13] = NULL; /* the ramp starts f; a base scene's own f is dropped */
    snprintf(what, sizeof what, "onset in f: cooling f %s -> 1 and heating back, step %s, cell %.6f t x %.6f t", from, step,
             S->a1s / S->B->t, S->a2s / S->B->t);
    if ((rc = cell_job_write(S, &J, what, extra, 7))) return rc;
    st = cell_job_status(&J, &sm);
    if (st < 0) return -st;
    if (st == 1) cell_summary_free(&sm);
    if ((rc = cell_write_joblists(S, &J, st == 1 ? 0 : 1))) return rc;
    if (st == 0) {
        if (P->mode == 2) { if ((rc = cell_run_jobs(P, &J, 1))) return rc; }
        else {
            printf("onset scene %s: not run yet; job in %s_jobs.txt\n", J.scene, P->prefix);
            return P->mode == 3 ? CELL_EINPUT : CELL_OK;
        }
    }
    if (P->mode == 1) { printf("onset scene %s: finished\n", J.scene); return CELL_OK; }
    return cell_onset_collect(S, &J);
}

/* --plot-cells: Fig. 4(c)-like summaries of a cells CSV (header cell_header): the amplitude
   against lambda_s at alpha = 0.05 and against alpha at lambda_s = 2.15, one SVG each */
static int cell_plot_cells(const cell_params *P)
{
    char *t = cell_read_text(P->plot_cells, NULL), *line, *next, path[CELL_PATH + 40];
    double xl[16], yl[16], xa[16], ya[16];
    int nl = 0, na = 0, ln = 0, rc = CELL_OK, k;
    if (!t) { fprintf(stderr, "lce-cell: cannot read %s\n", P->plot_cells); return CELL_EINPUT; }
    for (line = t; line && *line; line = next) {
        double ls, al, a1, a2, amp, ed;
        next = strchr(line, '\n');
        if (next) *next++ = '\0';
        ln++;
        if (ln == 1) {
            static const char head[] = "lambda_s,alpha,a1_over_t,a2_over_t,amplitude_over_t,energy_density";
            if (strncmp(line, head, sizeof head - 1)) {
                fprintf(stderr, "lce-cell: %s:1: not a cells CSV header\n", P->plot_cells); rc = CELL_EINPUT; break;
            }
            continue;
        }
        if (!*line) continue;
        if (sscanf(line, "%lf,%lf,%lf,%lf,%lf,%lf", &ls, &al, &a1, &a2, &amp, &ed) != 6) {
            fprintf(stderr, "lce-cell: %s:%d: malformed row '%s'\n", P->plot_cells, ln, line); rc = CELL_EINPUT; break;
        }
        if (fabs(al - 0.05) < 1e-9 && nl < 16) { xl[nl] = ls; yl[nl++] = amp; }
        if (fabs(ls - 2.15) < 1e-9 && na < 16) { xa[na] = al; ya[na++] = amp; }
    }
    free(t);
    if (rc) return rc;
    for (k = 0; k < 2; k++) {   /* sort each family by its parameter (insertion) */
        double *x = k ? xa : xl, *y = k ? ya : yl;
        int n = k ? na : nl, i, j;
        for (i = 1; i < n; i++)
            for (j = i; j > 0 && x[j] < x[j - 1]; j--) { double q = x[j]; x[j] = x[j - 1]; x[j - 1] = q; q = y[j]; y[j] = y[j - 1]; y[j - 1] = q; }
    }
    for (k = 0; k < 2 && !rc; k++) {
        lce_svg_series_t ser;
        lce_svg_plot_t pl;
        memset(&ser, 0, sizeof ser); memset(&pl, 0, sizeof pl);
        ser.x = k ? xa : xl; ser.y = k ? ya : yl; ser.n = k ? na : nl; ser.style = 2;
        ser.label = k ? "optimum cell, lambda_s = 2.15" : "optimum cell, alpha = 0.05";
        pl.title = k ? "cross-hatch amplitude against the non-ideality alpha" : "cross-hatch amplitude against lambda_s";
        pl.xlabel = k ? "alpha" : "lambda_s"; pl.ylabel = "amplitude / t";
        pl.series = &ser; pl.nseries = 1;
        if (ser.n == 0) { fprintf(stderr, "lce-cell: %s: no rows with %s\n", P->plot_cells, k ? "lambda_s = 2.15" : "alpha = 0.05"); continue; }
        snprintf(path, sizeof path, "%s_amplitude_%s.svg", P->prefix, k ? "alpha" : "lambda");
        cell_mkdirs(path);
        if (lce_svg_plot_write(path, &pl) != LCE_OK) { fprintf(stderr, "lce-cell: cannot write %s\n", path); rc = CELL_EFAIL; }
        else printf("%s: %d cells\n", path, ser.n);
    }
    return rc;
}

int cell_main(int argc, char **argv)
{
    cell_params P;
    cell_base B;
    cell_state *S;
    int rc = cell_parse_args(&P, argc, argv);
    if (rc < 0) return 0;
    if (rc) return rc;
    if (P.plot_cells) return cell_plot_cells(&P);
    if ((rc = cell_base_load(&B, P.base))) { free(B.text); return rc; }
    S = (cell_state *)calloc(1, sizeof *S);
    if (!S) { free(B.text); return CELL_EFAIL; }
    S->P = &P; S->B = &B;
    S->dx = S->dy = P.step * B.t;
    if (P.step_nodes) { S->dx = P.step_nodes * B.hx; S->dy = P.step_nodes * B.hy; }
    cell_stop = 0;
    if (P.a1 > 0) { S->a1 = P.a1; S->a2 = P.a2; }
    else if (P.from_summary) {
        cell_summary sm;
        int r = cell_summary_read(&sm, P.from_summary);
        if (r < 0) { fprintf(stderr, "lce-cell: --from-summary %s: cannot read it\n", P.from_summary); rc = CELL_EINPUT; }
        else if (r) rc = r;
        else {
            rc = cell_estimate_modes(&S->a1, &S->a2, sm.mode_m, sm.nmode, sm.Lx, sm.Ly, P.from_summary);
            cell_summary_free(&sm);
        }
    } else if (P.from_height) rc = cell_estimate_height(&S->a1, &S->a2, P.from_height);
    if (!rc && S->a1 > 0 && P.step_nodes) {
        /* on the lattice of the base spacing: every cell then has exactly that spacing, and the
           energies of the window differ by the cell's shape only, not by the mesh's bias */
        S->a1 = cell_nodes(S->a1, B.hx) * B.hx;
        S->a2 = cell_nodes(S->a2, B.hy) * B.hy;
    }
    if (!rc && S->a1 > 0) {
        if (!P.quiet) printf("estimate: a1/t = %.6f, a2/t = %.6f (t = %g)\n", S->a1 / B.t, S->a2 / B.t, B.t);
        if (S->a1 - S->dx <= 0 || S->a2 - S->dy <= 0) {
            fprintf(stderr, "lce-cell: the estimate (%g, %g) is within one step (%g, %g) of zero\n", S->a1, S->a2, S->dx, S->dy); rc = CELL_EINPUT;
        }
    }
    if (!rc) {
        cell_mkdirs(P.prefix);
        rc = P.onset ? cell_onset(S) : cell_search(S);
    }
    free(S); free(B.text);
    return rc;
}

#ifndef LCE_CELL_NO_MAIN
int main(int argc, char **argv) { return cell_main(argc, argv); }
#endif
