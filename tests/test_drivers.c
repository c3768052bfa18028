/* The drivers against bad input, one case per class of bad input (docs/VALIDATION.md, "Drivers:
   bad input, outputs and the first run", lists them): each case checks the exit status (0 ok, 1
   bad input, 2 usage, 3 I/O or numerical failure, 130 interrupted), that the message names the
   option or file:line, and that no sanitizer spoke. Also: resume equals an uninterrupted run
   (also when the interrupted stage then hits max_steps), every shipped scene passes lce-fem
   --check, and make install/uninstall. Runs in a few seconds; everything is written into a
   fresh temporary directory. */
#include "drv.h"
#include "harness.h"
#include <math.h>
#include <stdint.h>

static const char *BASE = "Lx = 0.1\nLy = 0.01\nLz = 0.1\nnx = 10\nny = 1\nnz = 8\nlaw = nh-spont\nprogress = 0\n";

/* one command: exit status and a piece of its stderr */
static void expect(int want, const char *needle, const char *cmd)
{
    int rc = drv_run("%s", cmd);
    char err[600];
    drv_read("err.txt", err, sizeof err);
    CHECK_MSG(rc == want, "'%s': exit %d, want %d; stderr: %s", cmd, rc, want, err);
    if (needle) CHECK_MSG(drv_has("err.txt", needle), "'%s': stderr lacks '%s': %s", cmd, needle, err);
    CHECK_MSG(!drv_sanitizer(), "'%s': sanitizer report: %s", cmd, err);
}

/* a scene BASE + extra, run by lce-fem */
static void scene(int want, const char *needle, const char *extra)
{
    char text[4096];
    snprintf(text, sizeof text, "%s%s", BASE, extra);
    drv_put("s.scene", text, -1);
    expect(want, needle, "$B/lce-fem s.scene");
}

static uint64_t fnv(uint64_t h, const unsigned char *p, size_t n)
{
    size_t i;
    for (i = 0; i < n; i++) { h ^= p[i]; h *= 0x100000001B3ull; }
    return h;
}

/* a copy of table src with one double at byte offset off replaced by v and both checksums
   recomputed: a file that only a loader checking its values can refuse */
static void damaged_table(const char *src, const char *dst, long off, double v)
{
    static unsigned char buf[1 << 20];
    long n = drv_read(src, (char *)buf, sizeof buf);
    uint64_t ck;
    if (n < 200) { CHECK_MSG(0, "table %s missing", src); return; }
    memcpy(buf + off, &v, 8);
    ck = fnv(0xCBF29CE484222325ull, buf, 120);
    memcpy(buf + 120, &ck, 8);
    ck = fnv(0xCBF29CE484222325ull, buf, (size_t)n - 8);
    memcpy(buf + n - 8, &ck, 8);
    drv_put(dst, (const char *)buf, n);
}

static void summaries_equal(const char *a, const char *b, const char *what)
{
    static char x[16384], y[16384];
    char *p;
    CHECK(drv_read(a, x, sizeof x) > 100 && drv_read(b, y, sizeof y) > 100);
    /* drop the lines that name the scene file and the wall time */
    if ((p = strstr(x, "stages:")) != NULL) { char *e = strchr(p, '\n'); memmove(p, e ? e : p, strlen(e ? e : p) + 1); }
    if ((p = strstr(y, "stages:")) != NULL) { char *e = strchr(p, '\n'); memmove(p, e ? e : p, strlen(e ? e : p) + 1); }
    p = strchr(x, '\n'); if (p) memmove(x, p, strlen(p) + 1);
    p = strchr(y, '\n'); if (p) memmove(y, p, strlen(p) + 1);
    CHECK_MSG(strcmp(x, y) == 0, "%s: resumed summary differs:\n%s\n---\n%s", what, x, y);
}

/* precond = auto with the measured Fourier blocks, on a plane-strain ramp whose fourth stage
   nucleates a crease: the flat stages run without the tangent, the nucleating one switches to
   it after 1000 evaluations (so it takes more), the creased one has it from its start. An
   interrupted run (before the switch, and after it) resumed gives the same summary. */
static void test_precond_auto(void)
{
    const char *sc = "Lx = 0.1\nLy = 0.01\nLz = 0.1\nnx = 20\nny = 1\nnz = 15\nlaw = nh-spont\nprogress = 0\n"
                     "ramp = lambda_s\nramp_from = 2.3\nramp_to = 2.7\nramp_step = 0.1\nnoise = 0.03\nnoise_each_stage = 1\n"
                     "precond = auto\nfourier = measured\nftol = 1e-8\nheight = 0\nsvg = 0\n";
    char text[2048], line[1024];
    int st = 0, rc, k;
    long ev;
    FILE *fp;
    snprintf(text, sizeof text, "%sout = pa\n", sc);
    drv_put("pa.scene", text, -1);
    rc = drv_run("$B/lce-fem pa.scene");
    CHECK_MSG(rc == 0, "precond = auto: exit %d", rc);
    snprintf(line, sizeof line, "%s/pa.log", drv_dir);
    fp = fopen(line, "r");
    CHECK(fp != NULL);
    while (fp && fgets(line, sizeof line, fp)) {
        int tan;
        if (strncmp(line, "stage ", 6) != 0) continue;
        st++;
        tan = strstr(line, " precond=tangent") != NULL;
        CHECK_MSG(strstr(line, " fourier=measured") != NULL, "precond = auto: stage %d does not say fourier=measured", st);
        CHECK_MSG(tan == (st >= 4), "precond = auto: stage %d %s the tangent", st, tan ? "has" : "lacks");
        ev = strstr(line, "evals=") ? atol(strstr(line, "evals=") + 6) : -1;
        if (st == 4) CHECK_MSG(ev > 1000 && strstr(line, "amp/t=0.3") != NULL, "precond = auto: the crease stage took %ld evaluations", ev);
        if (st < 4) CHECK_MSG(ev > 31 && ev < 1000, "precond = auto: flat stage %d took %ld evaluations", st, ev);
    }
    if (fp) fclose(fp);
    CHECK_MSG(st == 5, "precond = auto: %d stage lines", st);
    for (k = 0; k < 2; k++) {   /* interrupted in the crease stage before and after the switch */
        snprintf(text, sizeof text, "%sout = pb%d\nstop_after = %d\n", sc, k, k ? 1300 : 800);
        drv_put("pb.scene", text, -1);
        rc = drv_run("$B/lce-fem pb.scene");
        CHECK_MSG(rc == 130, "precond = auto, interrupted: exit %d, want 130", rc);
        snprintf(text, sizeof text, "%sout = pb%d\n", sc, k);
        drv_put("pb.scene", text, -1);
        rc = drv_run("$B/lce-fem -r pb.scene");
        CHECK_MSG(rc == 0 && !drv_sanitizer(), "precond = auto, resumed: exit %d", rc);
        snprintf(text, sizeof text, "pb%d_summary.txt", k);
        summaries_equal("pa_summary.txt", text, k ? "precond = auto, resumed after the switch" : "precond = auto, resumed before the switch");
    }
}

/* a log's stage lines (at most 16): E/V, amplitude and evaluations of each, *npre of them with a
   presolve; returns how many */
static int stage_lines(const char *name, double *epv, double *amp, long *ev, int *npre)
{
    char line[1024];
    FILE *fp;
    int n = 0;
    snprintf(line, sizeof line, "%s/%s", drv_dir, name);
    fp = fopen(line, "r");
    CHECK_MSG(fp != NULL, "presolve: no %s", name);
    *npre = 0;
    while (fp && fgets(line, sizeof line, fp)) {
        const char *e = strstr(line, "E/V="), *a = strstr(line, "amp/t="), *v = strstr(line, " evals=");
        if (strncmp(line, "stage ", 6) != 0 || n >= 16 || !e || !a || !v) continue;
        epv[n] = atof(e + 4); amp[n] = atof(a + 6); ev[n] = atol(v + 7);
        *npre += strstr(line, " presolve_evals=") != NULL;
        n++;
    }
    if (fp) fclose(fp);
    return n;
}

/* presolve = y-mean on a 3D Kuhn slab whose fifth stage nucleates a crease along y: every stage
   has the E/V and amplitude of the run without it, the presolve is logged on every stage, the
   unloading stages (no noise, the state uniform along y) start converged on the full slab (one
   evaluation, against 130-160 without), an interrupted run resumed gives the same summary, and
   the keys that would have no effect are errors. On the mirrored split (the thin slab two cells
   thick, ny = 4; creased from the fourth stage): the same E/V, and the unloading stages take less
   than half the evaluations (282 against 3687 when written) */
static void test_presolve(void)
{
    const char *sc = "Lx = 0.1\nLz = 0.1\nnx = 20\nnz = 15\nlaw = nh-spont\nprogress = 0\n"
                     "ramp = lambda_s\nramp_from = 2.3\nramp_to = 2.8\nramp_step = 0.1\nunload = 1\nunload_to = 2.3\n"
                     "noise = 0.03\nprecond = auto\nfourier = measured\ntangent_modes = 0\nftol = 1e-8\nheight = 0\nsvg = 0\n";
    const char *split[2] = {"split = kuhn\nny = 3\nLy = 0.015\n", "split = mirrored\nny = 4\nLy = 0.02\n"};
    char text[2048], name[32];
    double epv[2][16], amp[2][16];
    long ev[2][16], un[2];
    int npre[2], nst[2], k, q, rc, m;
    for (m = 0; m < 2; m++) {
        for (k = 0; k < 2; k++) {
            snprintf(text, sizeof text, "%s%sout = y%d%d\n%s", sc, split[m], m, k, k ? "presolve = y-mean\n" : "");
            drv_put("y.scene", text, -1);
            rc = drv_run("$B/lce-fem y.scene");
            CHECK_MSG(rc == 0 && !drv_sanitizer(), "presolve %d %d: exit %d", m, k, rc);
            snprintf(name, sizeof name, "y%d%d.log", m, k);
            nst[k] = stage_lines(name, epv[k], amp[k], ev[k], &npre[k]);
        }
        CHECK_MSG(nst[0] == 11 && nst[1] == 11, "presolve %d: %d and %d stage lines, want 11", m, nst[0], nst[1]);
        CHECK_MSG(npre[0] == 0 && npre[1] == 11, "presolve %d: logged on %d and %d stages, want 0 and 11", m, npre[0], npre[1]);
        un[0] = un[1] = 0;
        for (q = 0; q < 11 && q < nst[0] && q < nst[1]; q++) {
            CHECK_MSG(fabs(epv[1][q] - epv[0][q]) <= 1e-10 * epv[0][q] && fabs(amp[1][q] - amp[0][q]) <= 1e-6,
                      "presolve %d: stage %d E/V %.12e amp %.6f, without %.12e %.6f", m, q + 1, epv[1][q], amp[1][q], epv[0][q], amp[0][q]);
            if (q >= 6) { un[0] += ev[0][q]; un[1] += ev[1][q]; }
            if (q >= 6 && m == 0) CHECK_MSG(ev[1][q] == 1 && ev[0][q] > 50, "presolve: unloading stage %d took %ld evaluations (without %ld)", q + 1, ev[1][q], ev[0][q]);
        }
        CHECK_MSG(2 * un[1] < un[0], "presolve %d: the unloading stages took %ld evaluations, without %ld", m, un[1], un[0]);
        CHECK_MSG(nst[1] > 4 && amp[1][4] > 0.3, "presolve %d: stage 5 not creased (amp %.3f)", m, nst[1] > 4 ? amp[1][4] : -1.0);
    }
    /* noise_each_stage = flat: the creased loading stage 6 gets no noise, so with the presolve it
       starts converged too; every stage's E/V is the noisy run's */
    {
        double e2[16], a2[16];
        long v2[16];
        int n2, p2;
        snprintf(text, sizeof text, "%s%sout = y3\npresolve = y-mean\nnoise_each_stage = flat\n", sc, split[0]);
        drv_put("y.scene", text, -1);
        rc = drv_run("$B/lce-fem y.scene");
        CHECK_MSG(rc == 0 && !drv_sanitizer(), "noise_each_stage = flat: exit %d", rc);
        n2 = stage_lines("y3.log", e2, a2, v2, &p2);
        CHECK_MSG(n2 == 11 && stage_lines("y00.log", epv[0], amp[0], ev[0], &npre[0]) == 11, "noise_each_stage = flat: %d stage lines", n2);
        for (q = 0; q < 11 && q < n2; q++)
            CHECK_MSG(fabs(e2[q] - epv[0][q]) <= 1e-10 * epv[0][q], "noise_each_stage = flat: stage %d E/V %.12e, noisy %.12e", q + 1, e2[q], epv[0][q]);
        CHECK_MSG(n2 > 5 && v2[5] == 1 && a2[5] > 0.3, "noise_each_stage = flat: creased stage 6 took %ld evaluations", n2 > 5 ? v2[5] : -1);
    }
    /* interrupted in stage 5's full solve, resumed */
    snprintf(text, sizeof text, "%s%sout = y2\npresolve = y-mean\nstop_after = 250\n", sc, split[0]);
    drv_put("y.scene", text, -1);
    rc = drv_run("$B/lce-fem y.scene");
    CHECK_MSG(rc == 130, "presolve, interrupted: exit %d, want 130", rc);
    snprintf(text, sizeof text, "%s%sout = y2\npresolve = y-mean\n", sc, split[0]);
    drv_put("y.scene", text, -1);
    rc = drv_run("$B/lce-fem -r y.scene");
    CHECK_MSG(rc == 0 && !drv_sanitizer(), "presolve, resumed: exit %d", rc);
    summaries_equal("y01_summary.txt", "y2_summary.txt", "presolve, resumed");
    scene(1, "presolve = y-mean has no effect with ny = 1", "presolve = y-mean\n");
    drv_put("y.scene", "Lx = 0.1\nLy = 0.02\nLz = 0.1\nnx = 10\nny = 2\nnz = 8\nlaw = nh-spont\nsolver = damped\npresolve = y-mean\n", -1);
    expect(1, "y.scene:9: presolve = y-mean needs the static solver", "$B/lce-fem y.scene");
    drv_put("y.scene", "Lx = 0.1\nLy = 0.03\nLz = 0.1\nnx = 10\nny = 3\nnz = 8\nlaw = nh-spont\npresolve = y-mean\n", -1);
    expect(1, "y.scene:8: presolve = y-mean on the mirrored split needs an even ny", "$B/lce-fem y.scene");
}

/* fourier_every = 3 on the presolve test's Kuhn slab (without the presolve): every stage's E/V
   that of fourier_every = 1 (the blocks of a nearby lambda_s precondition to the same
   equilibrium), fewer evaluations in all; interrupted in a stage that keeps the blocks (stage 3
   of the ramp 2.3 .. 2.8, its blocks measured at stage 1) and resumed, the same summary; without
   fourier = measured an error */
static void test_fourier_every(void)
{
    const char *sc = "Lx = 0.1\nLz = 0.1\nnx = 20\nnz = 15\nlaw = nh-spont\nprogress = 0\nsplit = kuhn\nny = 3\nLy = 0.015\n"
                     "ramp = lambda_s\nramp_from = 2.3\nramp_to = 2.8\nramp_step = 0.1\nunload = 1\nunload_to = 2.3\n"
                     "noise = 0.03\nprecond = auto\nfourier = measured\ntangent_modes = 0\nftol = 1e-8\nheight = 0\nsvg = 0\n"
                     "log_every = 1\n";   /* the stop is checked at every iteration: it lands where asked */
    char text[2048];
    double epv[2][16], amp[2][16];
    long ev[2][16], tot[2] = {0, 0};
    int npre, nst[2], k, q, rc;
    for (k = 0; k < 2; k++) {
        snprintf(text, sizeof text, "%sout = fe%d\nfourier_every = %d\n", sc, k, k ? 3 : 1);
        drv_put("fe.scene", text, -1);
        rc = drv_run("$B/lce-fem fe.scene");
        CHECK_MSG(rc == 0 && !drv_sanitizer(), "fourier_every %d: exit %d", k ? 3 : 1, rc);
        nst[k] = stage_lines(k ? "fe1.log" : "fe0.log", epv[k], amp[k], ev[k], &npre);
        for (q = 0; q < nst[k]; q++) tot[k] += ev[k][q];
    }
    CHECK_MSG(nst[0] == 11 && nst[1] == 11, "fourier_every: %d and %d stage lines, want 11", nst[0], nst[1]);
    for (q = 0; q < 11 && q < nst[0] && q < nst[1]; q++)
        CHECK_MSG(fabs(epv[1][q] - epv[0][q]) <= 1e-10 * epv[0][q] && fabs(amp[1][q] - amp[0][q]) <= 1e-6,
                  "fourier_every 3: stage %d E/V %.12e amp %.6f, every stage %.12e %.6f", q + 1, epv[1][q], amp[1][q], epv[0][q], amp[0][q]);
    CHECK_MSG(tot[1] < tot[0], "fourier_every 3: %ld evaluations, every stage %ld", tot[1], tot[0]);
    /* stop inside stage 3 (its blocks kept from stage 1): 5 evaluations into it */
    snprintf(text, sizeof text, "%sout = fe2\nfourier_every = 3\nstop_after = %ld\n", sc, ev[1][0] + ev[1][1] + 5);
    drv_put("fe.scene", text, -1);
    rc = drv_run("$B/lce-fem fe.scene");
    CHECK_MSG(rc == 130, "fourier_every, interrupted: exit %d, want 130", rc);
    CHECK_MSG(drv_has("fe2.log", "# interrupted at stage 3 "), "fourier_every: not interrupted in stage 3");
    snprintf(text, sizeof text, "%sout = fe2\nfourier_every = 3\n", sc);
    drv_put("fe.scene", text, -1);
    rc = drv_run("$B/lce-fem -r fe.scene");
    CHECK_MSG(rc == 0 && !drv_sanitizer(), "fourier_every, resumed: exit %d", rc);
    summaries_equal("fe1_summary.txt", "fe2_summary.txt", "fourier_every, resumed");
    scene(1, "fourier_every has no effect without fourier = measured", "fourier_every = 2\n");
}

static void test_resume(void)
{
    char text[4096];
    const char *ramp = "ramp = lambda_s\nramp_from = 1.2\nramp_to = 1.8\nramp_step = 0.3\nheight = 0\nsvg = 0\n";
    int k;
    for (k = 0; k < 3; k++) {
        /* k = 0: stages converge; k = 1: every stage ends at max_steps, the interrupted one too;
           k = 2: the tangent preconditioner, interrupted after its build (76 evaluations) */
        const char *lim = k == 2 ? "ftol = 1e-9\nprecond = tangent\n" : k ? "ftol = 1e-12\nmax_steps = 300\n" : "ftol = 1e-9\n";
        int rc;
        snprintf(text, sizeof text, "%s%s%sout = a%d\n", BASE, ramp, lim, k);
        drv_put("a.scene", text, -1);
        snprintf(text, sizeof text, "%s%s%sout = b%d\nstop_after = %d\n", BASE, ramp, lim, k, k == 2 ? 120 : k ? 450 : 60);
        drv_put("b.scene", text, -1);
        rc = drv_run("$B/lce-fem a.scene");
        CHECK_MSG(rc == 0, "uninterrupted run: exit %d", rc);
        rc = drv_run("$B/lce-fem b.scene");
        CHECK_MSG(rc == 130, "interrupted run: exit %d, want 130", rc);
        CHECK(drv_has("err.txt", "lce-fem -r b.scene"));
        snprintf(text, sizeof text, "%s%s%sout = b%d\n", BASE, ramp, lim, k);
        drv_put("b.scene", text, -1);
        rc = drv_run("$B/lce-fem -r b.scene");
        CHECK_MSG(rc == 0 && !drv_sanitizer(), "resumed run: exit %d", rc);
        snprintf(text, sizeof text, "a%d_summary.txt", k);
        {
            char bn[64];
            snprintf(bn, sizeof bn, "b%d_summary.txt", k);
            summaries_equal(text, bn, k == 2 ? "tangent preconditioner" : k ? "stage at max_steps" : "converging stages");
        }
    }
}

int main(void)
{
    static const char *progs[4] = {"lce-eval", "lce-fem", "lce-relax", "lce-stab"};
    char cmd[4096];
    int k;
    if (drv_setup() != 0) { CHECK(0); return TEST_REPORT(); }

    /* ---- class: command-line convention (same in all four) ---- */
    for (k = 0; k < 4; k++) {
        snprintf(cmd, sizeof cmd, "$B/%s", progs[k]);
        expect(2, "usage:", cmd);                                  /* no arguments: short usage */
        {
            static char e[8192];
            int lines = 0;
            char *p;
            drv_read("err.txt", e, sizeof e);
            for (p = e; *p; p++) lines += *p == '\n';
            CHECK_MSG(lines <= 2, "%s without arguments prints %d lines", progs[k], lines);
        }
        snprintf(cmd, sizeof cmd, "$B/%s -h", progs[k]);
        expect(0, NULL, cmd);
        CHECK(drv_has("out.txt", "-h, --help"));
        snprintf(cmd, sizeof cmd, "$B/%s --frobnicate", progs[k]);
        expect(2, "unknown option", cmd);
        {
            char e[256], want[64];
            drv_read("err.txt", e, sizeof e);
            snprintf(want, sizeof want, "%s: ", progs[k]);
            CHECK_MSG(strncmp(e, want, strlen(want)) == 0, "error line does not start with the program name: %s", e);
        }
    }
    /* --quiet / -q everywhere, --threads / -t where there are threads */
    drv_put("s.scene", BASE, -1);
    expect(0, NULL, "$B/lce-fem -q -t 1 --check s.scene");
    expect(0, NULL, "$B/lce-fem --quiet --threads 1 -n s.scene");
    expect(0, NULL, "echo 1 0 0 0 1 0 0 0 1 | $B/lce-eval --law ni -q");
    expect(0, NULL, "$B/lce-stab --law nh-spont --theta-steps 4 --quiet");
    expect(0, NULL, "$B/lce-stab --law nh-spont --theta-steps 4 -q --richardson --transpose");
    expect(0, NULL, "$B/lce-relax -q -t 1 --no-checkpoint --grid 2,2,2,2 --starts 2 --starts1 2 -o tiny.lcet");
    expect(0, NULL, "$B/lce-relax --quiet --threads 1 --grid 3,3,2,2 --starts 2 --starts1 2 -o t2.lcet");
    expect(2, "needs a value", "$B/lce-fem -t");
    expect(2, "needs a value", "$B/lce-eval --law");

    /* ---- class: numbers parsed in full and range-checked, the option or file:line named ---- */
    expect(2, "--alpha 'abc'", "$B/lce-relax --alpha abc -o x.lcet");
    expect(2, "--order '1.9'", "$B/lce-relax --order 1.9 -o x.lcet");
    expect(2, "--starts '-1'", "$B/lce-relax --starts -1 -o x.lcet");
    expect(2, "-t 'abc'", "$B/lce-relax -t abc -o x.lcet");
    expect(2, "--threads '-2'", "$B/lce-fem --threads -2 s.scene");
    expect(2, "--seed '1e5'", "$B/lce-relax --seed 1e5 -o x.lcet");
    expect(2, "--grid", "$B/lce-relax --grid 3,4,3 -o x.lcet");
    expect(2, "--n0 '1,0,0,5'", "echo 1 0 0 0 1 0 0 0 1 | $B/lce-eval --law ni --n0 1,0,0,5");
    expect(2, "--alpha 'abc'", "$B/lce-stab --law ni --alpha abc");
    expect(2, "--theta-steps '-3'", "$B/lce-stab --law nh-spont --theta-steps -3");
    expect(2, "--theta-steps '1e9'", "$B/lce-stab --law nh-spont --theta-steps 1e9");
    expect(2, "--mu 'inf'", "echo 1 0 0 0 1 0 0 0 1 | $B/lce-eval --law nh --mu inf");
    scene(1, "s.scene:9: seed = '1e5'", "seed = 1e5\n");
    drv_put("s.scene", "Lx = 0.1\nLy = 0.01\nLz = 0.1\nnx = 2.5\n", -1);
    expect(1, "s.scene:4: nx = '2.5'", "$B/lce-fem s.scene");
    scene(1, "s.scene:9: mu = 'nan'", "mu = nan\n");
    scene(1, "s.scene:9: n0 = '1 0 0 5'", "n0 = 1 0 0 5\n");
    scene(1, "s.scene:9: max_steps = '-5'", "max_steps = -5\n");

    /* ---- class: counts derived from user numbers are bounded (the unload_to = 1e300 crash) ---- */
    scene(1, "s.scene:12: unload_to = '1e300'", "ramp = lambda_s\nramp_to = 1.1\nunload = 1\nunload_to = 1e300\n");
    scene(1, "more than 100000 stages", "ramp = lambda_s\nramp_to = 1.1\nramp_step = 1e-300\n");
    scene(1, "more than 100000 stages", "ramp = lambda_s\nramp_to = 2\nramp_step = 1e-6\nunload = 1\nunload_to = 0.5\n");
    drv_put("s.scene", "Lx = 1\nLy = 1\nLz = 1\nnx = 100000\nny = 100000\nnz = 100000\nlaw = nh\n", -1);
    expect(1, "nodes", "$B/lce-fem s.scene");
    expect(2, "more than 1e7", "$B/lce-relax --grid 1000,1000,1000,1000 -o x.lcet");

    /* ---- class: non-finite results are errors naming the input ---- */
    expect(3, "stdin:1", "echo 1e155 0 0 0 1 0 0 0 1 | $B/lce-eval --law nh");
    expect(3, "stdin:2", "printf \"1 0 0 0 1 0 0 0 1\\n1e200 0 0 0 1e-200 0 0 0 1\\n\" | $B/lce-eval --law ni");
    expect(1, "stdin:1", "echo 1e999 0 0 0 1 0 0 0 1 | $B/lce-eval --law nh");
    expect(2, "--lambda-s '1e-300'", "echo 1 0 0 0 1 0 0 0 1 | $B/lce-eval --law ni --lambda-s 1e-300");
    expect(2, "--lambda-s '1e300'", "$B/lce-stab --law nh-spont --lambda-s 1e300");
    scene(1, "s.scene:9: mu = '1e300'", "mu = 1e300\n");
    drv_put("s.scene", "Lx = 1e-300\nLy = 0.01\nLz = 0.1\nnx = 10\nny = 1\nnz = 8\nlaw = nh-spont\n", -1);
    expect(1, "s.scene:1: Lx = '1e-300'", "$B/lce-fem s.scene");

    /* ---- class: ignored input is an error ---- */
    scene(1, "s.scene:9: ramp = f: law nh-spont has no parameter f", "ramp = f\nramp_to = 1\n");
    scene(1, "s.scene:9: unload has no effect", "unload = 1\n");
    scene(1, "s.scene:11: unload_to has no effect", "ramp = lambda_s\nramp_to = 1.2\nunload_to = 1.0\n");
    scene(1, "s.scene:9: law nh-spont has no parameter alpha", "alpha = 0.1\n");
    scene(1, "s.scene:9: table is read only", "table = x.lcet\n");
    scene(1, "damping has no effect", "solver = fire\ndamping = 3\n");
    scene(1, "s.scene:10: contact has no effect with top = clamped", "top = clamped\ncontact = 0.5\n");
    scene(1, "s.scene:9: contact = '-1'", "contact = -1\n");
    scene(1, "s.scene:9: precond has no effect with solver = damped", "precond = tangent\nsolver = damped\n");
    scene(1, "s.scene:10: precond = tangent does not combine with contact", "contact = 0.5\nprecond = tangent\n");
    scene(1, "s.scene:9: precond = 'newton'", "precond = newton\n");
    scene(1, "s.scene:9: tangent_modes has no effect without precond = tangent", "tangent_modes = 0\n");
    scene(1, "s.scene:10: tangent_modes = '-1'", "precond = tangent\ntangent_modes = -1\n");
    scene(1, "s.scene:9: fourier has no effect with solver = damped", "fourier = measured\nsolver = damped\n");
    scene(1, "s.scene:11: fourier has no effect with precond = tangent and tangent_modes = 0", "precond = tangent\ntangent_modes = 0\nfourier = measured\n");
    scene(1, "s.scene:9: fourier = 'exact'", "fourier = exact\n");
    scene(1, "give lambda_s or ramp_from", "lambda_s = 1.1\nramp = lambda_s\nramp_from = 1.2\nramp_to = 1.5\n");
    {
        const char *r2 = "Lx = 0.05\nLy = 0.05\nLz = 0.025\nnx = 3\nny = 3\nnz = 3\nlaw = r2\ntable = tiny.lcet\nprogress = 0\n";
        char t[1024];
        snprintf(t, sizeof t, "%slambda_s = 1.5\n", r2);
        drv_put("s.scene", t, -1);
        expect(1, "s.scene:10: lambda_s = 1.5, but table 'tiny.lcet' was built for lambda_s = 2", "$B/lce-fem s.scene");
        snprintf(t, sizeof t, "%salpha = 0.3\n", r2);
        drv_put("s.scene", t, -1);
        expect(1, "s.scene:10: alpha = 0.3", "$B/lce-fem s.scene");
        snprintf(t, sizeof t, "%slambda_s = 2\nalpha = 0.05\n", r2);
        drv_put("s.scene", t, -1);
        expect(0, "scene ok", "$B/lce-fem -n s.scene >&2");
        snprintf(t, sizeof t, "%sramp = lambda_s\nramp_to = 2.5\n", r2);
        drv_put("s.scene", t, -1);
        expect(1, "fixed by its table", "$B/lce-fem s.scene");
    }
    drv_put("nul.txt", "1 0 0 0 1 0 0 0 1\n\0 1 0 0 0 1 0 0 0 1\n", 38);
    expect(1, "stdin:2: NUL byte", "$B/lce-eval --law nh < nul.txt");
    drv_put("s.scene", "Lx = 0.1\n\0Ly = 2\n", 17);
    expect(1, "s.scene:2: NUL byte", "$B/lce-fem s.scene");
    expect(2, "--f: law nh", "echo 1 0 0 0 1 0 0 0 1 | $B/lce-eval --law nh --f 0.5");
    expect(2, "--n0: law nh", "echo 1 0 0 0 1 0 0 0 1 | $B/lce-eval --law nh --n0 0,1,0");
    expect(2, "--f: law nh-spont", "$B/lce-stab --law nh-spont --f 0.9");
    expect(2, "apply to --find only", "$B/lce-stab --law nh-spont --ptol 1e-3");
    expect(2, "--svg-values applies", "$B/lce-stab --law nh-spont --svg-values 2,2.1");
    expect(2, "--merge takes the parameters", "$B/lce-relax --merge --order 1 -o m.lcet tiny.lcet");
    expect(2, "read only with --merge", "$B/lce-relax -o m.lcet tiny.lcet");
    expect(1, "does not match the table", "$B/lce-stab --law r2 --table tiny.lcet --lambda-s 1.5 -q");

    /* ---- class: the name mix means one thing: gone as a law, a mixture is --f with an LCE law ---- */
    expect(2, "--law ni --f", "echo 1 0 0 0 1 0 0 0 1 | $B/lce-eval --law mix");
    expect(2, "--law r2 --f", "$B/lce-stab --law mix");
    expect(0, NULL, "echo 1 0 0 0 1 0 0 0 1 | $B/lce-eval --law ni --f 0.6");
    expect(0, NULL, "$B/lce-stab --law r2 --table tiny.lcet --f 0.95 --no-exact --theta-steps 3 -q");

    /* ---- class: a scene value of several words (wave: an amplitude, then integer pairs) ---- */
    scene(1, "the first number is the amplitude", "wave = 0.5 1 0\n");
    scene(1, "1 to 4 pairs", "wave = 0.1 1\n");
    scene(1, "1 to 4 pairs", "wave = 0.1 1 x\n");
    scene(1, "1 to 4 pairs", "wave = 0.1 1 0 1 0 1 0 1 0 1 0\n");
    scene(1, "plane strain has no y-variation", "wave = 0.1 1 1\n");
    scene(0, NULL, "wave = 0.05 1 0 2 0\n");

    /* ---- class: outputs: write failures are errors, non-directory prefixes refused ---- */
    scene(1, "out = '/dev/null': names an existing file", "out = /dev/null\n");
    scene(1, "'/dev/null' is not a directory", "out = /dev/null/run\n");
    drv_run("mkdir -p d/run_summary.txt d/run_amplitude.svg");
    scene(3, "cannot write d/run_summary.txt", "out = d/run\nheight = 0\nsvg = 0\n");
    CHECK(!drv_exists("d/run_summary.txt.tmp"));
    scene(3, "cannot write d/run_amplitude.svg", "out = d/run\nheight = 0\nsummary = 0\nramp = lambda_s\nramp_to = 1.1\n");
    scene(1, "names an existing directory", "out = d\n");
    {
        char t[1024];
        snprintf(t, sizeof t, "%sout = e/run\nheight = 0\nsvg = 0\nsummary = 0\n", BASE);
        drv_put("s.scene", t, -1);
        expect(3, "cannot write the summary to stdout", "$B/lce-fem s.scene > /dev/full");
    }
    expect(3, "cannot write", "echo 1 0 0 0 1 0 0 0 1 | $B/lce-eval --law ni > /dev/full");
    expect(3, "cannot write", "$B/lce-stab --law nh-spont --theta-steps 3 -q > /dev/full");
    expect(3, "cannot write", "$B/lce-relax --info tiny.lcet > /dev/full");
    expect(3, "-o nodir/x.csv", "$B/lce-stab --law nh-spont --theta-steps 3 -q -o nodir/x.csv");
    expect(0, NULL, "$B/lce-relax --info tiny.lcet | cat > info.txt");
    CHECK(drv_has("info.txt", "order       2"));

    /* ---- class: exit codes survive the sanitizers (no leaks on error exits) ---- */
    expect(1, "cannot open", "$B/lce-fem nonexistent.scene");
    expect(1, "--table", "echo 1 0 0 0 1 0 0 0 1 | $B/lce-eval --law r2 --table nonexistent.lcet");
    expect(1, "--table", "$B/lce-stab --law r2 --table nonexistent.lcet");
    expect(1, "--info", "$B/lce-relax --info nonexistent.lcet");
    expect(1, "stdin:1", "echo 1 0 0 | $B/lce-eval --law r2 --table tiny.lcet");
    if (drv_have_timeout) { /* SIGINT during a build: 130, the message, the checkpoint kept. timeout
                               signals the child and then its process group, so the child gets two
                               SIGINTs microseconds apart: the handler must survive the first (it did
                               not with glibc's System V signal() under -std=c99, and CI lost the run
                               to the second). A signal that lands before lce-relax installed its
                               handler (a starved start) kills it silently: then try again, later. */
        int k, rc = 0, ok = 0;
        for (k = 0; k < 3 && !ok; k++) {
            rc = drv_run("rm -f big.lcet.ckpt; timeout --preserve-status -s INT %d $B/lce-relax -q --grid 11,11,11,11 -o big.lcet", 3 << k);
            ok = rc == 130 && drv_has("err.txt", "interrupted") && drv_exists("big.lcet.ckpt") && !drv_sanitizer();
        }
        CHECK_MSG(ok, "SIGINT during lce-relax: exit %d, 'interrupted' %s", rc, drv_has("err.txt", "interrupted") ? "printed" : "missing");
    }

    /* ---- tables with non-finite values or out-of-range parameters are refused at load (lce.h) ---- */
    {
        /* layout of a 2x2x2x2 table: 128-byte header (mu at 56, lambda_s 64, alpha 72, l3max 88),
           then W[16], P[9*16], ms[15*16], ... */
        long P0 = 128 + 8 * 16, M0 = 128 + 8 * 16 * 10;
        damaged_table("tiny.lcet", "nanP.lcet", P0 + 8 * 3, NAN);
        damaged_table("tiny.lcet", "infM.lcet", M0 + 8 * 7, INFINITY);
        damaged_table("tiny.lcet", "bigls.lcet", 64, 1e300);
        damaged_table("tiny.lcet", "negalpha.lcet", 72, -1.0);
        damaged_table("tiny.lcet", "nanmu.lcet", 56, NAN);
        expect(1, "nanP.lcet", "echo 1 0 0 0 1 0 0 0 1 | $B/lce-eval --law r2 --table nanP.lcet");
        expect(1, "infM.lcet", "echo 1 0 0 0 1 0 0 0 1 | $B/lce-eval --law r2 --table infM.lcet");
        expect(1, "bigls.lcet", "$B/lce-relax --info bigls.lcet");
        expect(1, "negalpha.lcet", "$B/lce-relax --info negalpha.lcet");
        expect(1, "nanmu.lcet", "$B/lce-relax --info nanmu.lcet");
    }

    /* ---- resume equals an uninterrupted run ---- */
    test_resume();
    test_precond_auto();
    test_presolve();
    test_fourier_every();

    /* ---- start = a checkpoint of another mesh: interpolated (mesh sequencing) ---- */
    {
        static char lg[8192];
        const char *flat = "lambda_s = 1.8\nftol = 1e-9\nheight = 0\nsvg = 0\nnoise = 0\n";
        const char *fine = "Lx = 0.1\nLy = 0.01\nLz = 0.1\nnx = 20\nny = 1\nnz = 15\nlaw = nh-spont\nprogress = 0\n";
        char text[2048], *p;
        double E[2] = {0, 0};
        long ev[2] = {0, 0};
        int k;
        snprintf(text, sizeof text, "%s%sout = seqc\n", BASE, flat);
        drv_put("seqc.scene", text, -1);
        expect(0, NULL, "$B/lce-fem seqc.scene");
        snprintf(text, sizeof text, "%s%sstart = seqc.ckpt\nout = seqf\n", fine, flat);
        drv_put("seqf.scene", text, -1);
        expect(0, "seqc.ckpt (10 x 1 x 8 nodes on 0.1 x 0.01 x 0.1) interpolated onto 20 x 1 x 15", "$B/lce-fem seqf.scene");
        CHECK(drv_has("seqf.log", "# start: seqc.ckpt (10 x 1 x 8 nodes) interpolated onto this mesh"));
        /* a stage without a ramp is labelled by f when the scene gives f, else by lambda_s */
        CHECK(drv_has("seqf.log", "stage 1 lambda_s=1.800000 "));
        drv_put("mixf.scene", "Lx = 0.1\nLy = 0.01\nLz = 0.1\nnx = 6\nny = 1\nnz = 5\nlaw = ideal\nlambda_s = 1.5\nf = 0.5\n"
                              "noise = 0\nftol = 1e-2\nheight = 0\nsvg = 0\nprogress = 0\nout = mixf\n", -1);
        expect(0, NULL, "$B/lce-fem mixf.scene");
        CHECK(drv_has("mixf.log", "stage 1 f=0.500000 "));
        /* stability = 1: the flat NH-spont slab (plane strain, h = t/16) is a minimum at lambda_s =
           2.2 and a saddle at 2.6 (its linear threshold on this mesh lies between, docs/VALIDATION.md);
           without saddle_escape the static solver stays on the saddle and says so, with it the
           stage leaves it for a patterned minimum */
        {
            const char *st = "Lx = 0.1\nLy = 0.00625\nLz = 0.1\nnx = 16\nny = 1\nnz = 17\nlaw = nh-spont\nramp = lambda_s\n"
                             "ramp_from = 2.2\nramp_to = 2.6\nramp_step = 0.4\nsolver = static\nnoise = 0\nftol = 1e-8\n"
                             "stability = 1\nheight = 0\nsvg = 0\nprogress = 0\n";
            char amp[64];
            snprintf(text, sizeof text, "%sout = stab\n", st);
            drv_put("stab.scene", text, -1);
            expect(0, "stage 2 (lambda_s = 2.6000): the equilibrium is a saddle", "$B/lce-fem stab.scene");
            CHECK(drv_has("stab.log", "amp/t=0.000000") && drv_has("stab.log", " lowest_eig=-"));
            CHECK(drv_field("stab.log", "stage 1 ", "lowest_eig=", amp, sizeof amp) && atof(amp) > 0);
            /* the plane-strain slab is uniform along x, so its eigenmodes are single Fourier
               waves along x (along n0): the unstable one has wave numbers (m, 0), m >= 1 */
            {
                int mxw = 0, myw = -1;
                CHECK(drv_field("stab.log", "stage 2 ", "eig_wave=", amp, sizeof amp) && sscanf(amp, "(%d,%d)", &mxw, &myw) == 2 &&
                      mxw >= 1 && myw == 0);
                CHECK(drv_field("stab.log", "stage 2 ", "eig_angle=", amp, sizeof amp) && atof(amp) == 0);
            }
            snprintf(text, sizeof text, "%ssaddle_escape = 0.1\nout = stabe\n", st);
            drv_put("stabe.scene", text, -1);
            expect(0, "pushing along its mode and solving again", "$B/lce-fem stabe.scene");
            CHECK(drv_field("stabe.log", "stage 2 ", "amp/t=", amp, sizeof amp) && atof(amp) > 0.05);
            CHECK(drv_field("stabe.log", "stage 2 ", "lowest_eig=", amp, sizeof amp) && atof(amp) > 0);
            CHECK(drv_has("stabe.log", " escaped=1"));
            /* the second wave of the height map and its power relative to the first, in [0, 1] */
            CHECK(drv_field("stabe.log", "stage 2 ", "power2/power1=", amp, sizeof amp) && atof(amp) >= 0 && atof(amp) <= 1);
            scene(1, "s.scene:9: saddle_escape has no effect without stability = 1", "saddle_escape = 0.1\n");
        }
        /* scripts/cell_meshes.sh: the same cell on a finer mesh from its state; whole spacings only */
        expect(0, NULL, "LCE_FEM=$B/lce-fem sh $B/../scripts/cell_meshes.sh seqc.scene cm 20 > cm.txt");
        CHECK(drv_has("cm.txt", "mesh t/20 20x2x21: stage 1 lambda_s=1.800000 ") && drv_has("cm/t20.scene", "\nstart = seqc.ckpt\n"));
        expect(1, "Ly/h = 0.01/(0.1/15) is not a whole number", "LCE_FEM=$B/lce-fem sh $B/../scripts/cell_meshes.sh seqc.scene cm 15");
        snprintf(text, sizeof text, "%s%sout = seqd\n", fine, flat);
        drv_put("seqd.scene", text, -1);
        expect(0, NULL, "$B/lce-fem seqd.scene");
        for (k = 0; k < 2; k++) {
            drv_read(k ? "seqd.log" : "seqf.log", lg, sizeof lg);
            if ((p = strstr(lg, " evals=")) != NULL) ev[k] = strtol(p + 7, NULL, 10);
            if ((p = strstr(lg, " E/V=")) != NULL) E[k] = strtod(p + 5, NULL);
        }
        /* the flat state is linear in z: carried exactly (without noise), nothing left to relax */
        CHECK_MSG(E[0] > 0 && fabs(E[0] - E[1]) <= 1e-8 * E[1], "sequenced E/V %.12g, direct %.12g", E[0], E[1]);
        CHECK_MSG(ev[0] > 0 && 3 * ev[0] < ev[1], "sequenced %ld evaluations, direct %ld", ev[0], ev[1]);
        snprintf(text, sizeof text, "Lx = 0.1\nLy = 0.01\nLz = 0.12\nnx = 20\nny = 1\nnz = 15\nlaw = nh-spont\nprogress = 0\n%s"
                                    "start = seqc.ckpt\nout = seqt\n", flat);
        drv_put("s.scene", text, -1);
        expect(1, "s.scene:14: start checkpoint 'seqc.ckpt' is of a slab with Lz = 0.1", "$B/lce-fem s.scene");
        drv_put("s.scene", "Lx = 0.1\nLy = 0.01\nLz = 0.1\nnx = 20\nny = 1\nnz = 15\nlaw = nh-spont\nstart = seqc.scene\n", -1);
        expect(1, "s.scene:8: start checkpoint 'seqc.scene': not an lce-fem checkpoint", "$B/lce-fem s.scene");
    }

    /* ---- every shipped scene is valid (same keys, same stage counts as before the move) ---- */
    {
        static const char *sc[] = {"default 12", "nh_crease 113", "nh_crease_small 20", "ni_clamped 21",
                                   "ni_clamped_small 5", "ni_free 21", "ni_free_small 5", "r2_coarsening 1",
                                   "r2_small 3", "nh_crease_unload 58", "nh_crease_kuhn 113", NULL};
        for (k = 0; sc[k]; k++) {
            char name[64], want[96];
            int n;
            sscanf(sc[k], "%63s %d", name, &n);
            snprintf(cmd, sizeof cmd, "cd \"%s\" && \"$B/lce-fem\" -n scenes/%s.scene >&2", drv_root, name);
            snprintf(want, sizeof want, "%d stage", n);
            expect(0, want, cmd);
        }
    }

    /* ---- lce-smooth: negative sample counts refused before any work ---- */
    expect(2, "counts >= 0", "$B/lce-smooth --samples-soft -3 x.lcet -o y.lces");
    expect(2, "counts >= 0", "$B/lce-smooth --samples -1 x.lcet -o y.lces");

    /* ---- tools/crease_branches: a synthetic ramp whose creased stages lie above the flat
       branch E = l^2 by 0.01 (l - 1.9), crossing it at 1.9 on unloading ---- */
    {
        char txt[4096];
        size_t o = 0;
        int s = 1;
        double l;
        for (l = 1.70; l < 2.4001; l += 0.05, s++) /* loading: flat to 2.2, creased above */
            o += (size_t)snprintf(txt + o, sizeof txt - o, "stage %3d lambda_s %.6f amp/t %.6f E/V %.10e steps 5 converged\n", s,
                                  l, l > 2.2 ? 0.3 : 0.0, l * l - (l > 2.2 ? 0.01 * (l - 1.9) : 0));
        for (l = 2.35; l > 1.6999; l -= 0.05, s++) /* unloading: creased down to 1.85 */
            o += (size_t)snprintf(txt + o, sizeof txt - o, "stage %3d lambda_s %.6f amp/t %.6f E/V %.10e steps 5 converged\n", s,
                                  l, l > 1.82 ? 0.2 : 0.0, l * l - (l > 1.82 ? 0.01 * (l - 1.9) : 0));
        drv_put("ramp_summary.txt", txt, -1);
        snprintf(cmd, sizeof cmd, "\"%s/build/crease_branches\" -o br \"a b=ramp_summary.txt\" > br.txt", drv_root);
        expect(0, NULL, cmd);
        CHECK(drv_has("br.txt", "onset on loading 2.250, last creased on unloading 1.850, creased = flat energy at 1.9000"));
        CHECK(drv_has("br.csv", "a b,") && drv_exists("br.svg"));
        expect(2, "LABEL=FILE", "\"$B/../build/crease_branches\" nolabel");
        expect(1, "cannot open", "\"$B/../build/crease_branches\" x=missing.txt");
    }

    /* ---- lce-frames: a checkpoint to an annotated, tiled PNG and a waves row; summaries ---- */
    drv_put("fr.scene", "Lx = 0.1\nLy = 0.05\nLz = 0.1\nnx = 8\nny = 4\nnz = 4\nlaw = nh-spont\nlambda_s = 1.2\n"
                        "progress = 0\nmax_steps = 300\nout = fr\nnoise = 0.05\n", -1);
    expect(0, NULL, "$B/lce-fem fr.scene");
    CHECK(drv_has("fr_summary.txt", "surface curvature: max |kappa| t = "));
    CHECK(drv_has("fr_summary.txt", "surface curvature, pattern scale: max |kappa| t = "));
    CHECK(drv_has("fr_summary.txt", "volume change J: elements "));
    expect(0, NULL, "$B/lce-frames -o tile --tile 3 2 fr.scene fr.ckpt fr_height.csv");
    CHECK(drv_exists("tile_0001.png") && drv_exists("tile_0002.png"));
    CHECK(drv_has("tile_waves.csv", "a1_over_t,a2_over_t,curvature_max_t,curvature_t2_t,curvature_t4_t,curvature_t8_t\n"));
    {
        static char w[4096];
        int rows = 0;
        char *p;
        drv_read("tile_waves.csv", w, sizeof w);
        for (p = w; *p; p++) rows += *p == '\n';
        CHECK_MSG(rows == 3, "tile_waves.csv: %d lines, want a header and 2 rows", rows);
    }
    {   /* the PNG is the annotated map: larger than the bare 24 x 8 samples would be */
        static char png[1 << 16];
        long n = drv_read("tile_0001.png", png, sizeof png);
        CHECK(n > 24 && !memcmp(png + 1, "PNG", 3));
        if (n > 24) {
            const unsigned char *q = (const unsigned char *)png + 16;
            long wpx = ((long)q[0] << 24) | ((long)q[1] << 16) | ((long)q[2] << 8) | q[3];
            CHECK_MSG(wpx > 600, "tiled map %ld px wide (no axes or colour bar?)", wpx);
        }
    }
    drv_put("bad.ckpt", "LCEFEMC2 not a checkpoint", -1);
    expect(1, "bad.ckpt", "$B/lce-frames -o bad fr.scene bad.ckpt");

    /* ---- make install / uninstall ---- */
    if (getenv("LCE_SKIP_INSTALL_TEST") == NULL) {
        snprintf(cmd, sizeof cmd, "make -s -C \"%s\" install PREFIX=\"$PWD/inst\" >&2 && ls inst/include/lce.h inst/bin/lce-fem "
                                  "inst/bin/lce-eval inst/bin/lce-relax inst/bin/lce-stab inst/lib/pkgconfig/lce.pc >&2", drv_root);
        expect(0, NULL, cmd);
        if (system("command -v pkg-config > /dev/null 2>&1") == 0) {
            expect(0, NULL, "PKG_CONFIG_PATH=$PWD/inst/lib/pkgconfig pkg-config --cflags --libs lce > pc.txt");
            CHECK(drv_has("pc.txt", "inst/include") && drv_has("pc.txt", "-lm"));
        }
        snprintf(cmd, sizeof cmd, "make -s -C \"%s\" uninstall PREFIX=\"$PWD/inst\" >&2 && test ! -e inst/include/lce.h "
                                  "&& test ! -e inst/bin/lce-fem && test ! -e inst/lib/pkgconfig/lce.pc", drv_root);
        expect(0, NULL, cmd);
    }
    drv_cleanup();
    return TEST_REPORT();
}
