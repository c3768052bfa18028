/* Tests of drivers/lce-cell.c (the unit-cell search): the quadratic fit, the window moves, plan
   idempotence, resume, the onset collection and the error paths. The driver is included with its
   main() left out; jobs run a fake lce-fem (a shell script written here) whose "energy per reference
   volume" is a known paraboloid of (Lx, Ly), so the whole search runs in well under a second.
   Everything is written into a fresh mkdtemp directory, removed at the end. */
#define LCE_CELL_NO_MAIN
#include "drivers/lce-cell.c"
#include "tests/harness.h"

static char g_dir[512];

/* paraboloid of the fake runner, in units of t: E = 1 + 3 dx^2 + dx dy + 2 dy^2,
   dx = Lx/t - 1.85, dy = Ly/t - 3.07; a cross-hatch (two waves of nearly equal power) for
   Lx/t <= 1.55, a stripe (a wave and its harmonic) above. Onset scenes (ramp = f) get stage lines with
   amplitude/t = sqrt(f - 0.96) above f = 0.96, the same on heating (no hysteresis). */
static const char *fake_sh =
    "#!/bin/sh\n"
    "[ \"$1\" = \"-r\" ] && shift\n"
    "s=\"$1\"; o=\"${s%.scene}\"\n"
    "echo \"$s\" >> \"$(dirname \"$s\")/runs.log\"\n"
    "awk -F'=' '\n"
    "/^[ \\t]*#/ {next}\n"
    "{ k=$1; gsub(/[ \\t]/,\"\",k); v=$2; gsub(/^[ \\t]+|[ \\t]+$/,\"\",v); val[k]=v }\n"
    "END { x=val[\"Lx\"]/val[\"Lz\"]; y=val[\"Ly\"]/val[\"Lz\"]; dx=x-1.85; dy=y-3.07;\n"
    "  E=1+3*dx*dx+1*dx*dy+2*dy*dy;\n"
    "  printf \"scene: fake\\nmesh: %s x %s x %s, %s x %s x %s nodes, 0 tets, top free\\n\", val[\"Lx\"], val[\"Ly\"], val[\"Lz\"], val[\"nx\"], val[\"ny\"], val[\"nz\"];\n"
    "  printf \"amplitude/thickness: 0.25\\nenergy per reference volume: %.15e\\nstages: 1, steps: 1, wall time: 0.0 s\\n\", E;\n"
    "  if (x > 1.55) printf \"wave vector 1: (mx, my) = (1, 1)  angle to n0 30 deg  power 1e-05\\nwave vector 2: (mx, my) = (2, 2)  angle to n0 30 deg  power 1e-07\\n\";\n"
    "  else printf \"wave vector 1: (mx, my) = (1, 1)  angle to n0 30 deg  power 1e-05\\nwave vector 2: (mx, my) = (-1, 1)  angle to n0 30 deg  power 9e-06\\n\";\n"
    "  if (val[\"ramp\"] == \"f\") { n = int((1 - val[\"ramp_from\"]) / val[\"ramp_step\"] + 0.5); q = 0;\n"
    "    for (i = 0; i <= 2 * n; i++) { j = i <= n ? i : 2 * n - i; f = 1 - (n - j) * val[\"ramp_step\"];\n"
    "      a = f > 0.96 ? sqrt(f - 0.96) : 0;\n"
    "      printf \"stage %3d f %.6f amp/t %.6f E/V %.10e steps 1 converged\\n\", q++, f, a, 1.0 }\n"
    "  } else printf \"stage   0 f 1.000000 amp/t 0.250000 E/V %.10e steps 1 converged\\n\", E }' \"$s\" > \"${o}_summary.txt\"\n";

static const char *base_scene =
    "# base of the tests\nLx = 0.075\nLy = 0.15\nLz = 0.05\nnx = 8\nny = 16\nnz = 5\n"
    "law = ideal\nlambda_s = 1.5\nmax_steps = 200\n";

static void put(const char *name, const char *text, int exec)
{
    char p[700];
    FILE *fp;
    snprintf(p, sizeof p, "%s/%s", g_dir, name);
    fp = fopen(p, "w");
    if (!fp) { perror(p); return; }
    fputs(text, fp);
    fclose(fp);
    if (exec) chmod(p, 0755);
}

static char *path_in(const char *name)
{
    static char p[4][700];
    static int k = 0;
    k = (k + 1) % 4;
    snprintf(p[k], sizeof p[k], "%s/%s", g_dir, name);
    return p[k];
}

static int count_lines(const char *name)
{
    char *t = cell_read_text(path_in(name), NULL), *s;
    int n = 0;
    if (!t) return 0;
    for (s = t; *s; s++) n += *s == '\n';
    free(t);
    return n;
}

/* run cell_main on a NULL-terminated list (argv[0] added) */
static int run_cell(const char *a0, ...)
{
    char *argv[40];
    int argc = 0;
    va_list ap;
    const char *s;
    argv[argc++] = (char *)"lce-cell";
    va_start(ap, a0);
    for (s = a0; s && argc < 39; s = va_arg(ap, const char *)) argv[argc++] = (char *)s;
    va_end(ap);
    argv[argc] = NULL;
    fflush(NULL);
    return cell_main(argc, argv);
}

static void test_fit(void)
{
    /* c = (c0..c5) of a convex paraboloid with a cross term; on the 3 x 3 window the six
       coefficients are determined by nine exact values, so the fit is exact up to round-off
       of O(10 eps |E|): 1e-12 */
    const double c0[6] = {1.25, -0.7, 0.3, 0.9, 0.35, 0.6};
    double u[12], v[12], E[12], c[6], us, vs, ue, ve;
    int k;
    for (k = 0; k < 9; k++) { u[k] = k % 3 - 1; v[k] = k / 3 - 1; E[k] = cell_quad_eval(c0, u[k], v[k]); }
    CHECK(cell_fit_quadratic(c, 9, u, v, E) == 0);
    for (k = 0; k < 6; k++) CHECK_NEAR(c[k], c0[k], 1e-12, 1e-12);
    CHECK(cell_quad_min(c, &us, &vs) == 1);
    /* exact minimum: grad = 0 of the known coefficients */
    {
        double a = 2 * c0[3], b = c0[4], d = 2 * c0[5], det = a * d - b * b;
        ue = (-c0[1] * d + b * c0[2]) / det; ve = (-a * c0[2] + b * c0[1]) / det;
    }
    CHECK_NEAR(us, ue, 1e-12, 1e-12);
    CHECK_NEAR(vs, ve, 1e-12, 1e-12);
    /* scattered points, more than six: still exact for exact data */
    for (k = 0; k < 12; k++) { u[k] = 0.37 * k - 1.9; v[k] = sin(1.3 * k); E[k] = cell_quad_eval(c0, u[k], v[k]); }
    CHECK(cell_fit_quadratic(c, 12, u, v, E) == 0);
    for (k = 0; k < 6; k++) CHECK_NEAR(c[k], c0[k], 1e-10, 1e-10);
    /* degenerate: all points on a line do not determine a quadratic */
    for (k = 0; k < 9; k++) { u[k] = k; v[k] = 2 * k; E[k] = k * k; }
    CHECK(cell_fit_quadratic(c, 9, u, v, E) == -1);
    /* saddle: not a minimum */
    {
        const double cs[6] = {0, 0, 0, 1, 0, -1};
        CHECK(cell_quad_min(cs, &us, &vs) == 0);
    }
}

static void test_window(void)
{
    double c[6], E[9], us, vs;
    int dp, dq, k;
    /* minimum at (u, v) = (3.5, -0.5): move +2 along x (capped), stay along y */
    const double cm[6] = {0, -2 * 3.5, 2 * 0.5, 1, 0, 1};
    for (k = 0; k < 9; k++) E[k] = cell_quad_eval(cm, k % 3 - 1, k / 3 - 1);
    CHECK(cell_window_decide(cm, E, &dp, &dq, &us, &vs) == 1);
    CHECK(dp == 2 && dq == 0);
    CHECK_NEAR(us, 3.5, 1e-12, 1e-12);
    /* minimum at (-1.4, 1.2): one step each way, towards it */
    memcpy(c, cm, sizeof c); c[1] = 2 * 1.4; c[2] = -2 * 1.2;
    CHECK(cell_window_decide(c, E, &dp, &dq, &us, &vs) == 1);
    CHECK(dp == -1 && dq == 1);
    /* inside (also on the edge u = 1): done */
    c[1] = -2 * 1.0; c[2] = -2 * 0.3;
    CHECK(cell_window_decide(c, E, &dp, &dq, &us, &vs) == 0);
    CHECK(dp == 0 && dq == 0);
    /* not convex: go to the lowest run */
    {
        const double cc[6] = {0, 0, 0, -1, 0, 1};
        for (k = 0; k < 9; k++) E[k] = 5;
        E[0 * 3 + 2] = 1; /* (i, j) = (+1, -1) */
        CHECK(cell_window_decide(cc, E, &dp, &dq, &us, &vs) == 1);
        CHECK(dp == 1 && dq == -1);
        E[4] = 0; /* the centre is lowest: no direction */
        CHECK(cell_window_decide(cc, E, &dp, &dq, &us, &vs) == -1);
    }
}

static void test_estimate(void)
{
    /* a summary of a large run: wave vectors (-3, 2) and (3, 2) on 0.3 x 0.312: a1 = 0.1, a2 = 0.156 */
    cell_summary sm;
    double a1 = 0, a2 = 0;
    int i, j;
    FILE *fp;
    put("large_summary.txt",
        "scene: x\nmesh: 0.3 x 0.312 x 0.05, 91 x 93 x 15 nodes, 1 tets, top free\namplitude/thickness: 0.3\n"
        "wave vector 1: (mx, my) = (-3, 2)  wavelength/thickness 1  angle to n0 30 deg  power 1e-6\n"
        "wave vector 2: (mx, my) = (3, 2)  wavelength/thickness 1  angle to n0 30 deg  power 1e-6\n"
        "energy per reference volume: 1.5\nstages: 1, steps: 10, wall time: 1 s\n", 0);
    CHECK(cell_summary_read(&sm, path_in("large_summary.txt")) == 0);
    CHECK(sm.nmode == 2);
    CHECK(cell_estimate_modes(&a1, &a2, sm.mode_m, sm.nmode, sm.Lx, sm.Ly, "t") == 0);
    CHECK_NEAR(a1, 0.1, 1e-12, 0);
    CHECK_NEAR(a2, 0.156, 1e-12, 0);
    cell_summary_free(&sm);
    /* a height map with the cross-hatch cos(kx x + ky y) + 0.8 cos(kx x - ky y), (mx, my) = (4, 3)
       on 0.4 x 0.3 sampled 32 x 24: exact DFT modes, a1 = 0.1, a2 = 0.1 */
    fp = fopen(path_in("large_height.csv"), "w");
    if (fp) {
        fprintf(fp, "# test\nx,y,z\n");
        for (j = 0; j < 24; j++)
            for (i = 0; i < 32; i++) {
                double x = i * 0.4 / 32, y = j * 0.3 / 24, kx = 2 * LCE__PI * 4 / 0.4, ky = 2 * LCE__PI * 3 / 0.3;
                fprintf(fp, "%.9g,%.9g,%.12e\n", x, y, 0.01 * cos(kx * x + ky * y) + 0.008 * cos(kx * x - ky * y));
            }
        fclose(fp);
    }
    a1 = a2 = 0;
    CHECK(cell_estimate_height(&a1, &a2, path_in("large_height.csv")) == 0);
    CHECK_NEAR(a1, 0.1, 1e-9, 0);
    CHECK_NEAR(a2, 0.1, 1e-9, 0);
}

static void test_search(void)
{
    char fem[700], base[700];
    char prefix[700], row[256];
    struct stat s1, s2;
    char *t1, *t2, *rows;
    int rc, n1, n2;
    snprintf(fem, sizeof fem, "%s", path_in("fake.sh"));
    snprintf(base, sizeof base, "%s", path_in("base.scene"));
    snprintf(prefix, sizeof prefix, "%s/o/c", g_dir);
    /* plan twice: same files, not rewritten (same inode: no temporary-and-rename) */
    rc = run_cell("--plan", "-q", "-a", "0.075", "-b", "0.156", "--prefix", prefix, "--fem", fem, base, (char *)NULL);
    CHECK(rc == 0);
    CHECK(count_lines("o/c_jobs.txt") == 9);
    t1 = cell_read_text(path_in("o/c_x+1_y-1.scene"), NULL);
    CHECK(t1 && strstr(t1, "Lx = 0.08\n") && strstr(t1, "Ly = 0.151\n") && strstr(t1, "nx = 9\n"));
    CHECK(stat(path_in("o/c_x+1_y-1.scene"), &s1) == 0);
    rc = run_cell("--plan", "-q", "-a", "0.075", "-b", "0.156", "--prefix", prefix, "--fem", fem, base, (char *)NULL);
    CHECK(rc == 0);
    t2 = cell_read_text(path_in("o/c_x+1_y-1.scene"), NULL);
    CHECK(t1 && t2 && !strcmp(t1, t2));
    CHECK(stat(path_in("o/c_x+1_y-1.scene"), &s2) == 0 && s1.st_ino == s2.st_ino);
    free(t1); free(t2);
    CHECK(count_lines("o/runs.log") == 0); /* --plan runs nothing */
    /* run: window 0 (9 runs), minimum at u* = 3.5 outside: window +2 (6 new), +1 (3 new), optimum (1) */
    rc = run_cell("--run", "-q", "-j", "3", "-a", "0.075", "-b", "0.156", "--prefix", prefix, "--fem", fem, base, (char *)NULL);
    CHECK(rc == 0);
    n1 = count_lines("o/runs.log");
    CHECK_MSG(n1 == 19, "%d runs", n1);
    rows = cell_read_text(path_in("o/c_cells_row.csv"), NULL);
    /* the fake's energy is an exact quadratic in (Lx, Ly): the interpolated optimum is exact
       (printed with 6 decimals) */
    snprintf(row, sizeof row, "1.5,0.05,1.850000,3.070000,0.250000,1.000000000000e+00,15x25x7");
    CHECK_MSG(rows && strstr(rows, row), "%s", rows ? rows : "(no rows)");
    free(rows);
    CHECK(count_lines("o/c_landscape.csv") == 2 + 3 * 10 + 1);
    {   /* window 0 (Lx = 1.4 .. 1.6 t) spans the fake's change of pattern at 1.55 t; the others not */
        char *ls = cell_read_text(path_in("o/c_landscape.csv"), NULL), *w0 = ls ? strstr(ls, "# window 0 fit") : NULL;
        char *w1 = ls ? strstr(ls, "# window 1 fit") : NULL, *e0 = w0 ? strchr(w0, '\n') : NULL;
        CHECK_MSG(w0 && e0 && strstr(w0, "mixes 6 cross-hatch and 3 stripe cells") && strstr(w0, "mixes") < e0, "%s", ls ? ls : "(none)");
        CHECK_MSG(w1 && !strstr(w1, "mixes"), "%s", ls ? ls : "(none)");
        free(ls);
    }
    CHECK(cell_exists(path_in("o/c_landscape.svg")));
    /* resume: nothing reruns; a deleted summary reruns exactly that job */
    rc = run_cell("--run", "-q", "-a", "0.075", "-b", "0.156", "--prefix", prefix, "--fem", fem, base, (char *)NULL);
    CHECK(rc == 0);
    CHECK(count_lines("o/runs.log") == n1);
    remove(path_in("o/c_x+3_y+0_summary.txt"));
    rc = run_cell("--run", "-q", "-a", "0.075", "-b", "0.156", "--prefix", prefix, "--fem", fem, base, (char *)NULL);
    n2 = count_lines("o/runs.log");
    CHECK(rc == 0);
    CHECK_MSG(n2 == n1 + 1, "%d runs after %d", n2, n1);
    /* collect alone: the same answer, the row merged into a cells file (twice: one row) */
    rc = run_cell("--collect", "-q", "-a", "0.075", "-b", "0.156", "--prefix", prefix, "--fem", fem,
                  "--cells-csv", path_in("cells.csv"), base, (char *)NULL);
    CHECK(rc == 0);
    rc = run_cell("--collect", "-q", "-a", "0.075", "-b", "0.156", "--prefix", prefix, "--fem", fem,
                  "--cells-csv", path_in("cells.csv"), base, (char *)NULL);
    CHECK(rc == 0);
    CHECK(count_lines("cells.csv") == 2);
    CHECK(count_lines("o/runs.log") == n2);
    /* onset: scene of the optimum, then its collection (onset between 0.96 and 0.97, no hysteresis) */
    rc = run_cell("--onset", "--run", "-q", "--f-from", "0.9", "--f-step", "0.01", "--prefix", prefix, "--fem", fem,
                  "-a", "0.075", "-b", "0.156", base, (char *)NULL);
    CHECK(rc == 0);
    {
        char *sc = cell_read_text(path_in("o/c_onset.scene"), NULL), *csv = cell_read_text(path_in("o/c_onset_f.csv"), NULL);
        char *rep = cell_read_text(path_in("o/c_onset_report.txt"), NULL);
        CHECK(sc && strstr(sc, "Lx = 0.0925\n") && strstr(sc, "Ly = 0.1535\n")); /* the search's optimum */
        CHECK(sc && strstr(sc, "ramp = f\n") && strstr(sc, "unload = 1\n") && strstr(sc, "unload_to = 0.9\n"));
        CHECK(csv && !strncmp(csv, "f,direction,amplitude_over_t,E_over_E0\n", 39));
        CHECK(csv && strstr(csv, "1.000000,cooling,0.200000,") && strstr(csv, "0.990000,heating,0.173205,"));
        /* amplitude/t = sqrt(f - 0.96): 0 at 0.96, 0.1 at 0.97; crossing 0.02 interpolated at 0.962 */
        CHECK(rep && strstr(rep, "onset on cooling: f = 0.962000"));
        CHECK(rep && strstr(rep, "largest |amplitude cooling - heating| / t: 0 "));
        free(sc); free(csv); free(rep);
        CHECK(count_lines("o/c_onset_f.csv") == 1 + 21);
    }
    /* an explicit cell: --lx/--ly */
    snprintf(prefix, sizeof prefix, "%s/o/d", g_dir);
    rc = run_cell("--onset", "--plan", "-q", "--prefix", prefix, "--fem", fem, "--lx", "0.09", "--ly", "0.15", base, (char *)NULL);
    CHECK(rc == 0);
    snprintf(prefix, sizeof prefix, "%s/o/c", g_dir);
    {
        char *sc = cell_read_text(path_in("o/d_onset.scene"), NULL);
        CHECK(sc && strstr(sc, "Lx = 0.09\n") && strstr(sc, "Ly = 0.15\n"));
        free(sc);
    }
    /* --onset-run: a finished ramp run collected as it is (here the onset scene's own): the same rows */
    snprintf(prefix, sizeof prefix, "%s/o/e", g_dir);
    rc = run_cell("--onset", "--collect", "-q", "--onset-run", path_in("o/c_onset_summary.txt"), "--prefix", prefix, base, (char *)NULL);
    CHECK(rc == 0);
    {
        char *a = cell_read_text(path_in("o/c_onset_f.csv"), NULL), *b = cell_read_text(path_in("o/e_onset_f.csv"), NULL);
        CHECK(a && b && !strcmp(a, b));
        free(a); free(b);
    }
    CHECK(run_cell("--onset", "--plan", "-q", "--onset-run", path_in("o/c_onset_summary.txt"), "--prefix", prefix, base, (char *)NULL) == 2);
    CHECK(run_cell("--collect", "-q", "--onset-run", path_in("o/c_onset_summary.txt"), "--prefix", prefix, base, (char *)NULL) == 2);
    snprintf(prefix, sizeof prefix, "%s/o/c", g_dir);
    /* a stale summary (another mesh) is refused */
    put("o/c_x+0_y+0_summary.txt", "mesh: 0.1 x 0.1 x 0.05, 3 x 3 x 5 nodes\nenergy per reference volume: 1\nstages: 1\n", 0);
    rc = run_cell("--collect", "-q", "-a", "0.075", "-b", "0.156", "--prefix", prefix, "--fem", fem, base, (char *)NULL);
    CHECK(rc == 1);
}

/* --step-nodes: the window on the lattice of the base spacing (hx = hy = 0.009375 = 0.1875 t):
   the estimate is rounded to whole spacings, every calibrated cell has Lx/nx = hx and Ly/ny = hy
   exactly, and the exact quadratic still gives the exact optimum */
static void test_step_nodes(void)
{
    char fem[700], base[700], prefix[700];
    const double t = 0.05, hx = 0.075 / 8, hy = 0.15 / 16;
    char *csv, *line, *rows;
    int rc, n = 0, bad = 0;
    snprintf(fem, sizeof fem, "%s", path_in("fake.sh"));
    snprintf(base, sizeof base, "%s", path_in("base.scene"));
    snprintf(prefix, sizeof prefix, "%s/n/c", g_dir);
    rc = run_cell("--plan", "-q", "--step-nodes", "1", "-a", "0.075", "-b", "0.156", "--prefix", prefix, "--fem", fem, base, (char *)NULL);
    CHECK(rc == 0);
    csv = cell_read_text(path_in("n/c_x+1_y-1.scene"), NULL); /* a2 = 0.156 -> 17 hy = 0.159375 */
    CHECK_MSG(csv && strstr(csv, "Lx = 0.084375\n") && strstr(csv, "Ly = 0.15\n") && strstr(csv, "nx = 9\n") && strstr(csv, "ny = 16\n"),
              "%s", csv ? csv : "(none)");
    free(csv);
    rc = run_cell("--run", "-q", "-j", "2", "--step-nodes", "1", "-a", "0.075", "-b", "0.156", "--prefix", prefix, "--fem", fem, base, (char *)NULL);
    CHECK(rc == 0);
    csv = cell_read_text(path_in("n/c_landscape.csv"), NULL);
    for (line = csv; line && *line; line = strchr(line, '\n') ? strchr(line, '\n') + 1 : NULL) {
        int w, p, q, nx, ny, nz;
        double lx, ly;
        if (sscanf(line, "%d,%d,%d,%lf,%lf,%d,%d,%d", &w, &p, &q, &lx, &ly, &nx, &ny, &nz) != 8) continue;
        n++;
        bad += fabs(lx * t / nx - hx) > 1e-9 * hx || fabs(ly * t / ny - hy) > 1e-9 * hy;
    }
    CHECK_MSG(n >= 9 && bad == 0, "%d cells, %d off the base spacing", n, bad);
    free(csv);
    rows = cell_read_text(path_in("n/c_cells_row.csv"), NULL);
    /* the optimum (1.85, 3.07) t on the fine spacing (h / 1.5 = 0.00625): 15 x 25 spacings, the
       cell 1.875 t x 3.125 t with that spacing exactly */
    CHECK_MSG(rows && strstr(rows, "1.5,0.05,1.875000,3.125000,") && strstr(rows, ",15x25x7"), "%s", rows ? rows : "(no rows)");
    free(rows);
    CHECK(run_cell("--plan", "-q", "--step-nodes", "1.5", "-a", "0.075", "-b", "0.156", "--prefix", prefix, base, (char *)NULL) == 2);
    CHECK(run_cell("--plan", "-q", "--step-nodes", "65", "-a", "0.075", "-b", "0.156", "--prefix", prefix, base, (char *)NULL) == 2);
}

/* --step-nodes with --fine 1: the optimum rounded to whole spacings is a window's cell (10 x 16
   spacings, 1.875 t x 3 t); its run is taken, not repeated */
static void test_opt_reuse(void)
{
    char fem[700], base[700], prefix[700];
    char *rows, *runs;
    int rc;
    snprintf(fem, sizeof fem, "%s", path_in("fake.sh"));
    snprintf(base, sizeof base, "%s", path_in("base.scene"));
    snprintf(prefix, sizeof prefix, "%s/r/c", g_dir);
    rc = run_cell("--run", "-q", "--step-nodes", "1", "--fine", "1", "-a", "0.075", "-b", "0.156", "--prefix", prefix, "--fem", fem, base,
                  (char *)NULL);
    CHECK(rc == 0);
    runs = cell_read_text(path_in("r/runs.log"), NULL);
    CHECK_MSG(runs && !strstr(runs, "opt1") && strstr(runs, "c_x+2_y-1.scene\n"), "%s", runs ? runs : "(none)");
    free(runs);
    rows = cell_read_text(path_in("r/c_cells_row.csv"), NULL);
    CHECK_MSG(rows && strstr(rows, "1.5,0.05,1.875000,3.000000,0.250000,1.009925000000e+00,10x16x5"), "%s", rows ? rows : "(no rows)");
    free(rows);
    /* --fine 1.5 refines the optimum: its own run */
    rc = run_cell("--run", "-q", "--step-nodes", "1", "--fine", "1.5", "-a", "0.075", "-b", "0.156", "--prefix", prefix, "--fem", fem, base,
                  (char *)NULL);
    CHECK(rc == 0);
    runs = cell_read_text(path_in("r/runs.log"), NULL);
    CHECK_MSG(runs && strstr(runs, "c_opt1.scene\n"), "%s", runs ? runs : "(none)");
    free(runs);
}

/* --plot-cells: two SVGs from a cells CSV (rows in any order), bad input refused */
static void test_plot_cells(void)
{
    char csv[700], prefix[700], *svg;
    snprintf(csv, sizeof csv, "%s", path_in("cells.csv"));
    snprintf(prefix, sizeof prefix, "%s/p/cells", g_dir);
    put("cells.csv", "lambda_s,alpha,a1_over_t,a2_over_t,amplitude_over_t,energy_density,mesh\n"
                     "2,0.05,1.5,3.12,0.39,1.5766,15x31x11\n1.44,0.05,1.46,3.14,0.21,1.5,15x31x11\n"
                     "2.15,0.3,1.1,3.24,0.33,1.6,11x32x11\n2.15,0.05,1.4,3.0,0.45,1.6,14x30x11\n", 0);
    CHECK(run_cell("--plot-cells", csv, "--prefix", prefix, (char *)NULL) == 0);
    svg = cell_read_text(path_in("p/cells_amplitude_lambda.svg"), NULL);
    CHECK(svg && strstr(svg, "<svg") && strstr(svg, "lambda_s") && strstr(svg, "alpha = 0.05"));
    free(svg);
    svg = cell_read_text(path_in("p/cells_amplitude_alpha.svg"), NULL);
    CHECK(svg && strstr(svg, "<svg") && strstr(svg, "alpha"));
    free(svg);
    put("bad.csv", "lambda_s,alpha,a1_over_t,a2_over_t,amplitude_over_t,energy_density,mesh\n2,0.05,x\n", 0);
    snprintf(csv, sizeof csv, "%s", path_in("bad.csv"));
    CHECK(run_cell("--plot-cells", csv, "--prefix", prefix, (char *)NULL) == 1);
    CHECK(run_cell("--plot-cells", csv, "--plan", "--prefix", prefix, (char *)NULL) == 2);
}

static void test_errors(void)
{
    char fem[700], base[700];
    char prefix[700];
    int rc;
    snprintf(fem, sizeof fem, "%s", path_in("fake.sh"));
    snprintf(base, sizeof base, "%s", path_in("base.scene"));
    snprintf(prefix, sizeof prefix, "%s/e/c", g_dir);
    /* usage errors: 2 */
    CHECK(run_cell("-a", "0.075", "-b", "0.156", base, (char *)NULL) == 2);                        /* no mode */
    CHECK(run_cell("--plan", "--run", "-a", "0.075", "-b", "0.156", base, (char *)NULL) == 2);     /* two modes */
    CHECK(run_cell("--plan", base, (char *)NULL) == 2);                                             /* no estimate */
    CHECK(run_cell("--plan", "-a", "0.075x", "-b", "0.156", base, (char *)NULL) == 2);             /* number not in full */
    CHECK(run_cell("--plan", "-a", "0.075", "-b", "0.156", "-j", "0", base, (char *)NULL) == 2);   /* out of range */
    CHECK(run_cell("--plan", "-a", "0.075", "-b", "0.156", "--bogus", base, (char *)NULL) == 2);
    CHECK(run_cell("--plan", "-a", "0.075", base, (char *)NULL) == 2);                              /* -b missing */
    CHECK(run_cell("--plan", "--lx", "0.075", "--ly", "0.1", base, (char *)NULL) == 2);             /* --lx without --onset */
    CHECK(run_cell("--onset", "--plan", "--prefix", prefix, base, (char *)NULL) == 2);              /* no cell, no estimate */
    /* bad input: 1 */
    CHECK(run_cell("--plan", "-a", "0.075", "-b", "0.156", "--prefix", prefix, path_in("nope.scene"), (char *)NULL) == 1);
    put("bad.scene", "Lx = 0.1\nLy = zero\n", 0);
    CHECK(run_cell("--plan", "-a", "0.075", "-b", "0.156", "--prefix", prefix, path_in("bad.scene"), (char *)NULL) == 1);
    CHECK(run_cell("--plan", "--from-summary", path_in("nope_summary.txt"), "--prefix", prefix, base, (char *)NULL) == 1);
    put("flat_summary.txt", "mesh: 0.3 x 0.3 x 0.05, 9 x 9 x 5 nodes\nwave vector 1: (mx, my) = (2, 0)  x\n"
                            "energy per reference volume: 1\nstages: 1\n", 0);
    CHECK(run_cell("--plan", "--from-summary", path_in("flat_summary.txt"), "--prefix", prefix, base, (char *)NULL) == 1);
    /* a malformed or incomplete summary of a job: 1 */
    rc = run_cell("--plan", "-q", "-a", "0.075", "-b", "0.156", "--prefix", prefix, base, (char *)NULL);
    CHECK(rc == 0);
    put("e/c_x+0_y+0_summary.txt", "mesh: 0.075 x 0.156 x 0.05, 8 x 17 x 5 nodes\nenergy per reference volume: 1.2e\nstages: 1\n", 0);
    CHECK(run_cell("--collect", "-q", "-a", "0.075", "-b", "0.156", "--prefix", prefix, base, (char *)NULL) == 1);
    put("e/c_x+0_y+0_summary.txt", "mesh: 0.075 x 0.156 x 0.05, 8 x 17 x 5 nodes\namplitude/thickness: 0.1\n", 0);
    CHECK(run_cell("--collect", "-q", "-a", "0.075", "-b", "0.156", "--prefix", prefix, base, (char *)NULL) == 1);
    remove(path_in("e/c_x+0_y+0_summary.txt"));
    /* a failing job: 3, and no summary is invented */
    put("fail.sh", "#!/bin/sh\necho 'simulated failure' >&2\nexit 3\n", 1);
    CHECK(run_cell("--run", "-q", "-a", "0.075", "-b", "0.156", "--prefix", prefix, "--fem", path_in("fail.sh"), base, (char *)NULL) == 3);
    CHECK(!cell_exists(path_in("e/c_x+0_y+0_summary.txt")));
    /* a missing program: 3 */
    CHECK(run_cell("--run", "-q", "-a", "0.075", "-b", "0.156", "--prefix", prefix, "--fem", path_in("no-such-fem"), base, (char *)NULL) == 3);
    /* onset collect before the run: 1 */
    CHECK(run_cell("--onset", "--collect", "-q", "--lx", "0.09", "--ly", "0.15", "--prefix", prefix, "--fem", fem, base, (char *)NULL) == 1);
}

/* --coarse: every cell in two jobs, a coarse run with the base protocol, then the cell started
   from its state at the protocol's last value without noise; the same search and optimum */
static void test_coarse(void)
{
    char fem[700], base[700], prefix[700], row[256];
    char *sc, *rows, *jobs;
    int rc, n;
    snprintf(fem, sizeof fem, "%s", path_in("fake.sh"));
    put("base_ramp.scene", "Lx = 0.075\nLy = 0.15\nLz = 0.05\nnx = 8\nny = 16\nnz = 5\nlaw = ideal\nlambda_s = 1.5\n"
                           "max_steps = 200\nramp = f\nramp_from = 0.9\nramp_to = 1\nramp_step = 0.05\nnoise = 0.01\n", 0);
    snprintf(base, sizeof base, "%s", path_in("base_ramp.scene"));
    snprintf(prefix, sizeof prefix, "%s/q/c", g_dir);
    rc = run_cell("--plan", "-q", "--coarse", "0.5", "-a", "0.075", "-b", "0.156", "--prefix", prefix, "--fem", fem, base, (char *)NULL);
    CHECK(rc == 0);
    jobs = cell_read_text(path_in("q/c_jobs.txt"), NULL);
    CHECK_MSG(jobs && count_lines("q/c_jobs.txt") == 9 && strstr(jobs, "c_x+1_y-1_coarse.scene\n"), "%s", jobs ? jobs : "(none)");
    free(jobs);
    sc = cell_read_text(path_in("q/c_x+1_y-1_coarse.scene"), NULL);
    CHECK_MSG(sc && strstr(sc, "Lx = 0.08\n") && strstr(sc, "nx = 5\n") && strstr(sc, "ny = 8\n") && strstr(sc, "nz = 3\n") &&
              strstr(sc, "\nramp = f\n") && strstr(sc, "\nnoise = 0.01\n"), "%s", sc ? sc : "(none)");
    free(sc);
    sc = cell_read_text(path_in("q/c_x+1_y-1.scene"), NULL);
    CHECK_MSG(sc && strstr(sc, "Lx = 0.08\n") && strstr(sc, "nx = 9\n") && strstr(sc, "_x+1_y-1_coarse.ckpt\n") && strstr(sc, "\nf = 1\n") &&
              strstr(sc, "\nnoise = 0\n") && strstr(sc, "# (replaced) ramp = f\n") && !strstr(sc, "\nramp = f"), "%s", sc ? sc : "(none)");
    free(sc);
    rc = run_cell("--run", "-q", "-j", "2", "--coarse", "0.5", "-a", "0.075", "-b", "0.156", "--prefix", prefix, "--fem", fem, base, (char *)NULL);
    CHECK(rc == 0);
    n = count_lines("q/runs.log");
    CHECK_MSG(n == 2 * 19, "%d runs, want 38 (19 cells, each coarse then fine)", n);
    rows = cell_read_text(path_in("q/c_cells_row.csv"), NULL);
    snprintf(row, sizeof row, "1.5,0.05,1.850000,3.070000,0.250000,1.000000000000e+00,15x25x7");
    CHECK_MSG(rows && strstr(rows, row), "%s", rows ? rows : "(no rows)");
    free(rows);
    CHECK(run_cell("--plan", "-q", "--coarse", "0.2", "-a", "0.075", "-b", "0.156", "--prefix", prefix, base, (char *)NULL) == 2);
    CHECK(run_cell("--plan", "-q", "--coarse", "1", "-a", "0.075", "-b", "0.156", "--prefix", prefix, base, (char *)NULL) == 2);
}

int main(void)
{
    const char *tmp = getenv("TMPDIR");
    char cmd[700];
    snprintf(g_dir, sizeof g_dir, "%s/lce_test_cell_XXXXXX", tmp && *tmp ? tmp : "/tmp");
    if (!mkdtemp(g_dir)) { perror("mkdtemp"); printf("0 passed, 1 failed\n"); return 1; }
    put("fake.sh", fake_sh, 1);
    put("base.scene", base_scene, 0);
    test_fit();
    test_window();
    test_estimate();
    test_search();
    test_step_nodes();
    test_coarse();
    test_opt_reuse();
    test_errors();
    test_plot_cells();
    if (!th_fail) { snprintf(cmd, sizeof cmd, "rm -rf '%s'", g_dir); if (system(cmd) != 0) fprintf(stderr, "could not remove %s\n", g_dir); }
    else fprintf(stderr, "test files kept in %s\n", g_dir);
    return TEST_REPORT();
}
