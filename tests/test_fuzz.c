/* Seeded fuzz test of the drivers (issue 12): mutated scenes for lce-fem, random lines for
   lce-eval, damaged tables for lce-eval and lce-relax --info. Every run must end with a
   documented exit status (0 ok, 1 bad input, 2 usage, 3 I/O or numerical failure, 130
   interrupted) - never a signal, a hang (timeout) or a sanitizer report.
   Bounded in time: FUZZ_SECONDS (default 4) of wall time or FUZZ_CASES (default 600) cases,
   whichever comes first; FUZZ_SEED (default 1) picks the sequence, so a failure is reproduced
   with the same seed (the case number is printed). make fuzz runs it alone. */
#include "drv.h"
#include "harness.h"
#include <math.h>
#include <stdint.h>
#include <time.h>

static uint64_t rs;
static uint64_t rnd(void)
{
    uint64_t z = (rs += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}
static int rint_(int n) { return (int)(rnd() % (uint64_t)n); }

static double now_s(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

static const char *SCENE =
    "Lx = 0.02\nLy = 0.01\nLz = 0.02\nnx = 4\nny = 2\nnz = 3\nlaw = ni\nmu = 1\nalpha = 0.05\n"
    "ramp = lambda_s\nramp_from = 1.0\nramp_to = 1.2\nramp_step = 0.1\nunload = 1\nunload_to = 1.1\n"
    "max_steps = 40\nsolver = auto\nnoise = 0.01\nseed = 3\nout = run/x\nvtk = final\nprogress = 0\n";
static const char *KEYS[] = {"Lx", "Ly", "Lz", "nx", "ny", "nz", "top", "split", "volumetric", "law", "mu", "bulk",
                             "lambda_s", "alpha", "f", "n0", "table", "ramp", "ramp_from", "ramp_to", "ramp_step",
                             "unload", "unload_to", "solver", "rho", "dt_factor", "damping", "ftol", "ketol",
                             "max_steps", "fire_dtmax", "noise", "noise_each_stage", "seed", "start", "out", "vtk",
                             "height", "svg", "log", "summary", "checkpoint", "checkpoint_every", "log_every",
                             "threads", "progress", "pattern_threshold", "director_far", "stop_after", "bogus", ""};
#define NKEYS (int)(sizeof KEYS / sizeof KEYS[0])
static const char *TOK[] = {"0", "1", "-1", "2", "3", "0.5", "1.1", "2.5", "1e300", "-1e300", "1e-300", "1e999",
                            "nan", "inf", "-inf", "abc", "", " ", "1 2 3", "1,0,0,5", "0 0 0", "1 0 0", "r2", "nh",
                            "nh-spont", "ideal", "fire", "damped", "auto", "f", "lambda_s", "none", "final",
                            "stages", "free", "clamped", "kuhn", "element", "0x10", "+1", "1e5", "=",
                            "18446744073709551616", "/dev/null", "x/", "reference", "missing.ckpt", "tiny.lcet",
                            "#", "1.2", "0.05", "0.999"};
#define NTOK (int)(sizeof TOK / sizeof TOK[0])

static int ok_code(int rc, const int *allowed)
{
    for (; *allowed >= 0; allowed++) if (rc == *allowed) return 1;
    return 0;
}

/* one mutated scene: up to 3 line-level or byte-level mutations of SCENE */
static long mutate_scene(char *out, long cap)
{
    static char lines[64][256];
    int n = 0, m, k, nm = 1 + rint_(3);
    long len = 0;
    const char *p = SCENE;
    while (*p && n < 60) {
        const char *e = strchr(p, '\n');
        size_t l = (size_t)(e - p);
        memcpy(lines[n], p, l); lines[n][l] = 0;
        n++; p = e + 1;
    }
    for (m = 0; m < nm; m++) {
        int op = rint_(5), i = rint_(n);
        char *eq;
        switch (op) {
        case 0: /* replace a value */
            eq = strchr(lines[i], '=');
            if (eq) snprintf(eq + 1, sizeof lines[i] - (size_t)(eq + 1 - lines[i]), " %s", TOK[rint_(NTOK)]);
            break;
        case 1: /* delete a line */
            for (k = i; k < n - 1; k++) strcpy(lines[k], lines[k + 1]);
            if (n > 1) n--;
            break;
        case 2: /* duplicate a line */
            if (n < 60) { for (k = n; k > i; k--) strcpy(lines[k], lines[k - 1]); n++; }
            break;
        case 3: /* insert a key with a random value */
            if (n < 60) {
                for (k = n; k > i; k--) strcpy(lines[k], lines[k - 1]);
                snprintf(lines[i], sizeof lines[i], "%s = %s", KEYS[rint_(NKEYS)], TOK[rint_(NTOK)]);
                n++;
            }
            break;
        default: /* rename a key */
            eq = strchr(lines[i], '=');
            if (eq) {
                char val[200];
                snprintf(val, sizeof val, "%.190s", eq);
                snprintf(lines[i], sizeof lines[i], "%s %s", KEYS[rint_(NKEYS)], val);
            }
        }
    }
    for (k = 0; k < n && len < cap - 300; k++) len += snprintf(out + len, (size_t)(cap - len), "%s\n", lines[k]);
    /* keep every output inside the temporary directory: no absolute path except /dev/null */
    if (rint_(4) == 0 && len > 0) { /* byte damage */
        static const char bytes[] = {0, '=', '#', '\r', '\n', ' ', (char)0xff, 'x', '1', '.'};
        int q, nb = 1 + rint_(3);
        for (q = 0; q < nb; q++) out[rint_((int)len)] = bytes[rint_((int)sizeof bytes)];
    }
    if (rint_(8) == 0 && len > 0) len = rint_((int)len);
    return len;
}

static void fuzz_scene(int c)
{
    static char text[32768];
    static const int allowed[] = {0, 1, 2, 3, 130, -1};
    long n = mutate_scene(text, sizeof text);
    int rc;
    drv_put("f.scene", text, n);
    rc = drv_run("rm -rf run; mkdir -p run; $B/lce-fem -q f.scene");
    CHECK_MSG(ok_code(rc, allowed) && !drv_sanitizer(), "case %d (scene): exit %d\n--- scene:\n%.*s", c, rc, (int)n, text);
}

static void fuzz_eval(int c)
{
    static const char *opts[] = {"--law nh", "--law ni --f 0.3", "--law nh-spont --bulk 100", "--law ideal",
                                 "--law ni --lambda-s 1.5 --alpha 0.2 --n0 0,1,1", "--law r2 --table tiny.lcet",
                                 "--law r1 --table tiny.lcet", "--law r2 --table tiny.lcet --exact"};
    static const char *num[] = {"1", "0", "-1", "2", "0.5", "1e155", "1e-300", "1e308", "nan", "inf", "abc", "1e999",
                                "0x1p3", ",", "#", "1.0000001", "-0", "0.97", "1.05"};
    static char text[8192];
    static const int allowed[] = {0, 1, 3, -1};
    long n = 0;
    int l, nl = 1 + rint_(4), rc, o = rint_(8);
    for (l = 0; l < nl; l++) {
        int k, nk = rint_(4) ? 9 : rint_(12);
        if (rint_(3) == 0) { /* a plausible F: near identity */
            n += snprintf(text + n, sizeof text - (size_t)n, "%.3f 0.01 0 0 %.3f 0 0 0 %.3f", 0.8 + 0.4 * (double)rint_(100) / 100,
                          0.9 + 0.2 * (double)rint_(100) / 100, 0.9 + 0.2 * (double)rint_(100) / 100);
        } else
            for (k = 0; k < nk; k++) n += snprintf(text + n, sizeof text - (size_t)n, "%s ", num[rint_((int)(sizeof num / sizeof num[0]))]);
        if (rint_(10) == 0) text[n++] = (char)(rint_(3) == 0 ? 0 : 1 + rint_(255));
        text[n++] = '\n';
    }
    drv_put("f.txt", text, n);
    rc = drv_run("$B/lce-eval -q %s < f.txt", opts[o]);
    CHECK_MSG(ok_code(rc, allowed) && !drv_sanitizer(), "case %d (eval %s): exit %d", c, opts[o], rc);
}

static uint64_t fnv(uint64_t h, const unsigned char *p, size_t n)
{
    size_t i;
    for (i = 0; i < n; i++) { h ^= p[i]; h *= 0x100000001B3ull; }
    return h;
}

static void fuzz_table(int c, const unsigned char *orig, long n0)
{
    static unsigned char buf[1 << 16];
    static const int allowed_eval[] = {0, 1, 3, -1}, allowed_info[] = {0, 1, -1};
    static const double special[] = {NAN, INFINITY, -INFINITY, 1e300, -1.0, 0.0, 1e-320, 7.0};
    long n = n0;
    int op = rint_(4), k, rc;
    memcpy(buf, orig, (size_t)n0);
    if (op == 0) { for (k = 0; k < 1 + rint_(4); k++) buf[rint_((int)n)] ^= (unsigned char)(1u << rint_(8)); }
    else if (op == 1) n = rint_((int)n);
    else if (op == 2) { for (k = 0; k < 1 + rint_(16); k++) buf[n++] = (unsigned char)rint_(256); }
    else { /* a special value in a random double, checksums made valid again: the values must be checked */
        long off = 56 + 8 * (long)rint_((int)((n - 64) / 8));
        double v = special[rint_((int)(sizeof special / sizeof special[0]))];
        uint64_t ck;
        if (off >= 96 && off < 128) off = 56; /* keep seed/count/time, the checksum slot */
        memcpy(buf + off, &v, 8);
        ck = fnv(0xCBF29CE484222325ull, buf, 120);
        memcpy(buf + 120, &ck, 8);
        ck = fnv(0xCBF29CE484222325ull, buf, (size_t)n - 8);
        memcpy(buf + n - 8, &ck, 8);
    }
    drv_put("d.lcet", (const char *)buf, n);
    rc = drv_run("echo 1.02 0.01 0 0 0.99 0 0 0 0.99 | $B/lce-eval -q --law r2 --table d.lcet");
    CHECK_MSG(ok_code(rc, allowed_eval) && !drv_sanitizer(), "case %d (table op %d, eval): exit %d", c, op, rc);
    rc = drv_run("$B/lce-relax --info d.lcet");
    CHECK_MSG(ok_code(rc, allowed_info) && !drv_sanitizer(), "case %d (table op %d, info): exit %d", c, op, rc);
}

int main(void)
{
    const char *e;
    double secs = 4, t0;
    long maxc = 600, c;
    static unsigned char tab[1 << 16];
    long ntab;
    int counts[3] = {0, 0, 0};
    rs = 1;
    if ((e = getenv("FUZZ_SEED")) != NULL) rs = strtoull(e, NULL, 10);
    if ((e = getenv("FUZZ_SECONDS")) != NULL) secs = atof(e);
    if ((e = getenv("FUZZ_CASES")) != NULL) maxc = atol(e);
    if (drv_setup() != 0) { CHECK(0); return TEST_REPORT(); }
    CHECK(drv_run("$B/lce-relax -q --no-checkpoint --grid 2,2,2,2 --starts 2 --starts1 2 -o tiny.lcet") == 0);
    ntab = drv_read("tiny.lcet", (char *)tab, sizeof tab);
    CHECK(ntab > 128);
    t0 = now_s();
    for (c = 0; c < maxc && now_s() - t0 < secs; c++) {
        int fam = (int)(c % 3);
        counts[fam]++;
        if (fam == 0) fuzz_scene((int)c);
        else if (fam == 1) fuzz_eval((int)c);
        else if (ntab > 128) fuzz_table((int)c, tab, ntab);
    }
    printf("fuzz (seed %llu): %ld cases in %.1f s: %d scenes, %d lce-eval inputs, %d damaged tables\n",
           (unsigned long long)(getenv("FUZZ_SEED") ? strtoull(getenv("FUZZ_SEED"), NULL, 10) : 1), c, now_s() - t0,
           counts[0], counts[1], counts[2]);
    drv_cleanup();
    return TEST_REPORT();
}
