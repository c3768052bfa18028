/* lce-smooth: fit the smooth (variational) evaluator of a relaxed-energy table: a B-spline of W
   (quadratic, C1, by default) over smooth invariants of C = F^T F with n0, fitted to the table's
   energies and stresses and to extra exactly re-minimised samples: random, uniform in the SI
   angles, and on the soft valley (lce.h section 7.6).

     lce-smooth data/r2_ls2_a0.05.lcet -o data/r2_ls2_a0.05.lces
     lce-smooth --grid 36,12,12,8 --samples 40000 --iter 400 TABLE.lcet -o OUT.lces

   Progress and an estimate of the time left go to stderr; the fit statistics to stdout. */
#ifndef LCE_LINKED /* make links one shared build of the implementation, build/lce.o */
#define LCE_IMPLEMENTATION
#endif
#include "lce.h"
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#ifdef _OPENMP
#include <omp.h>
#endif

static double now_s(void)
{
#ifdef _OPENMP
    return omp_get_wtime();
#else
    return (double)clock() / CLOCKS_PER_SEC;
#endif
}

typedef struct params {
    lce_tab_smooth_options_t o;
    const char *table, *out, *cache;
    int quiet;
} params;

static void usage(FILE *f)
{
    lce_tab_smooth_options_t d = lce_tab_smooth_options_default();
    fprintf(f,
        "usage: lce-smooth [options] TABLE.lcet -o OUT.lces\n"
        "Fits the smooth evaluator of a relaxed-energy table (lce.h section 7.6).\n"
        "  --grid A,B,C,D   spline intervals along the invariant coordinates (default %d,%d,%d,%d)\n"
        "  --samples N      extra exactly re-minimised samples, random frames (default %d)\n"
        "  --samples-angles N  and samples uniform in the SI angles (default %d)\n"
        "  --samples-soft N and samples on the soft valley: the ground state stretched across n0 (default %d)\n"
        "  --iter N         CGLS iterations (default %d)\n"
        "  --delta X        scale of the coordinates near F = I (default %g)\n"
        "  --grad-weight X  weight of the stress data (default %g)\n"
        "  --reg X          second-difference regulariser (default %g)\n"
        "  --seed N         seed of the samples (default %llu)\n"
        "  --samples-cache F  read the samples from F (random frames), F.angles and F.soft if they hold\n"
        "                   exactly as many as asked, else compute and write them there (raw doubles:\n"
        "                   F[9], W, P[9] per sample; the files do not record --seed: one set per seed)\n"
        "  --threads N      OpenMP threads (default: all)\n"
        "  -q               no progress on stderr\n"
        "  -h, --help       this help\n",
        d.n[0], d.n[1], d.n[2], d.n[3], d.extra, d.extra_angles, d.extra_soft, d.max_iter, d.delta, d.grad_weight, d.reg,
        (unsigned long long)d.seed);
}

static int progress(void *user, int stage, long done, long total)
{
    static double t0 = -1;
    params *p = (params *)user;
    if (p->quiet) return 0;
    if (stage == 1) { fprintf(stderr, "%ld samples ready\n", done); t0 = now_s(); return 0; }
    if (done % 10 == 0 || done == total) {
        double el = now_s() - t0;
        fprintf(stderr, "\rCGLS %ld / %ld, %.0f s left   ", done, total, done ? el / done * (total - done) : 0.0);
        if (done == total) fputc('\n', stderr);
    }
    return 0;
}

int main(int argc, char **argv)
{
    params p;
    lce_table_t *t = NULL;
    lce_tab_smooth_t *s = NULL;
    lce_tab_smooth_stats_t st;
    char err[512];
    int a;
    lce_result r;
    memset(&p, 0, sizeof p);
    p.o = lce_tab_smooth_options_default();
    for (a = 1; a < argc; a++) {
        const char *k = argv[a], *v = a + 1 < argc ? argv[a + 1] : NULL;
        if (!strcmp(k, "-h") || !strcmp(k, "--help")) { usage(stdout); return 0; }
        else if (!strcmp(k, "-q")) p.quiet = 1;
        else if (!v && k[0] == '-') { fprintf(stderr, "lce-smooth: %s needs a value\n", k); return 2; }
        else if (!strcmp(k, "-o")) { p.out = v; a++; }
        else if (!strcmp(k, "--grid")) {
            if (sscanf(v, "%d,%d,%d,%d", &p.o.n[0], &p.o.n[1], &p.o.n[2], &p.o.n[3]) != 4) {
                fprintf(stderr, "lce-smooth: --grid wants A,B,C,D, got '%s'\n", v); return 2;
            }
            a++;
        }
        else if (!strcmp(k, "--samples")) { p.o.extra = atoi(v); a++; }
        else if (!strcmp(k, "--samples-angles")) { p.o.extra_angles = atoi(v); a++; }
        else if (!strcmp(k, "--samples-soft")) { p.o.extra_soft = atoi(v); a++; }
        else if (!strcmp(k, "--iter")) { p.o.max_iter = atoi(v); a++; }
        else if (!strcmp(k, "--delta")) { p.o.delta = atof(v); a++; }
        else if (!strcmp(k, "--grad-weight")) { p.o.grad_weight = atof(v); a++; }
        else if (!strcmp(k, "--reg")) { p.o.reg = atof(v); a++; }
        else if (!strcmp(k, "--seed")) { p.o.seed = strtoull(v, NULL, 10); a++; }
        else if (!strcmp(k, "--threads")) { p.o.threads = atoi(v); a++; }
        else if (!strcmp(k, "--samples-cache")) { p.cache = v; a++; }
        else if (k[0] == '-') { fprintf(stderr, "lce-smooth: unknown option %s (-h for help)\n", k); return 2; }
        else p.table = k;
    }
    if (!p.table || !p.out) { usage(stderr); return 2; }
    if (p.o.extra < 0 || p.o.extra_angles < 0 || p.o.extra_soft < 0) {
        fprintf(stderr, "lce-smooth: --samples, --samples-angles and --samples-soft want counts >= 0\n");
        return 2;
    }
    if (lce_tab_load(&t, p.table, err, sizeof err) != LCE_OK) { fprintf(stderr, "lce-smooth: %s\n", err); return 1; }
    p.o.progress = progress;
    p.o.user = &p;
    if (p.cache && (long)p.o.extra + p.o.extra_angles + p.o.extra_soft > 0) {
        long ne = (long)p.o.extra + p.o.extra_angles + p.o.extra_soft;
        double *smp = (double *)malloc(sizeof(double) * 19 * (size_t)(ne > 0 ? ne : 1));
        int kind;
        lce_tab_info_t in;
        if (!smp) { fprintf(stderr, "lce-smooth: out of memory\n"); return 1; }
        lce_tab_get_info(t, &in);
        for (kind = 0; kind < 3; kind++) {
            static const char *suffix[3] = {"", ".angles", ".soft"};
            long n = kind == 0 ? p.o.extra : kind == 1 ? p.o.extra_angles : p.o.extra_soft, got = 0;
            double *q = smp + 19 * (kind == 0 ? 0 : kind == 1 ? (long)p.o.extra : (long)p.o.extra + p.o.extra_angles);
            char path[1100];
            FILE *fp;
            snprintf(path, sizeof path, "%s%s", p.cache, suffix[kind]);
            if (n == 0) continue;
            fp = fopen(path, "rb");
            if (fp) {
                got = (long)fread(q, sizeof(double) * 19, (size_t)n, fp);
                if (fgetc(fp) != EOF) got = -1; /* more samples than asked: another run's file */
                fclose(fp);
            }
            if (got != n) {
                if (!p.quiet) fprintf(stderr, "sampling %ld exact points into %s ...\n", n, path);
                lce_tab_smooth_samples(q, n, t, p.o.seed + (uint64_t)kind, p.o.extra_l3 > 1 ? p.o.extra_l3 : in.l3_max,
                                       kind, p.o.threads);
                fp = fopen(path, "wb");
                if (!fp || fwrite(q, sizeof(double) * 19, (size_t)n, fp) != (size_t)n)
                    fprintf(stderr, "lce-smooth: %s: cannot write the samples (continuing)\n", path);
                if (fp) fclose(fp);
            } else if (!p.quiet) fprintf(stderr, "%ld samples read from %s\n", n, path);
        }
        p.o.samples = smp;
        p.o.nsamples = ne;
    } else if (!p.quiet) fprintf(stderr, "sampling %d + %d + %d exact points ...\n", p.o.extra, p.o.extra_angles, p.o.extra_soft);
    r = lce_tab_smooth_fit(&s, t, &p.o, &st);
    if (r != LCE_OK) { fprintf(stderr, "lce-smooth: fit failed: %s\n", lce_result_string(r)); lce_tab_free(t); return 1; }
    printf("%s: %ld samples, %ld coefficients, %d CGLS iterations, %.1f s\n"
           "  residuals at the samples: energy rms %.2e max %.2e (relative), stress rms %.2e (relative)\n",
           p.out, st.samples, st.coefficients, st.iterations, st.seconds, st.rms_W, st.max_W, st.rms_P);
    r = lce_tab_smooth_save(s, p.out);
    if (r != LCE_OK) fprintf(stderr, "lce-smooth: %s: %s\n", p.out, lce_result_string(r));
    lce_tab_smooth_free(s);
    lce_tab_free(t);
    return r == LCE_OK ? 0 : 1;
}
