/* Timings of section 9 and what accuracy costs: one evaluation, one full theta sweep, a threshold
   search, and how the threshold moves with the finite-difference step (and, with a relaxation
   table, with the table: exact seeded re-minimisation vs interpolation, fine vs a tiny table).
   Table: $LCE_STAB_TABLE or data/r2_ls2_a0.05.lcet (skipped if absent). No timing asserts. */
#define LCE_IMPLEMENTATION
#include "../lce.h"
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

static double now(void)
{
#if defined(CLOCK_MONOTONIC) && !defined(__STRICT_ANSI__)
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec + 1e-9 * ts.tv_nsec;
#else
    return (double)clock() / CLOCKS_PER_SEC;
#endif
}

typedef struct { double B, h; } nhctx;
static lce_result nh_at(void *c, double ls, double A[81])
{
    nhctx *x = (nhctx *)c;
    lce_material_t m = lce_material_default(LCE_LAW_NH_SPONT);
    lce_stab_fd_options_t o = lce_stab_fd_options_default();
    double F0[9], g;
    lce_result r;
    m.bulk = x->B; m.lambda_s = ls;
    o.h = x->h;
    r = lce_stab_base_state(&m, &g, NULL);
    if (r != LCE_OK) return r;
    lce_m3_identity(F0); F0[8] += g;
    return lce_stab_moduli(A, &m, F0, &o, NULL);
}

typedef struct { const lce_table_t *t; double h; int exact; long calls; } mixctx;
static lce_result mix_at(void *c, double f, double A[81])
{
    mixctx *x = (mixctx *)c;
    lce_stab_fd_options_t o = lce_stab_fd_options_default();
    o.h = x->h;
    x->calls++;
    if (x->exact) return lce_stab_relaxed_moduli(A, NULL, x->t, 1.0, 100.0, f, &o, NULL, NULL);
    {
        lce_material_t m = lce_material_default(LCE_LAW_R2);
        double F0[9], g;
        lce_result r = lce_tab_material(&m, x->t, 0);
        if (r != LCE_OK) return r;
        m.bulk = 100; m.f = f;
        r = lce_stab_base_state(&m, &g, NULL);
        if (r != LCE_OK) return r;
        lce_m3_identity(F0); F0[8] += g;
        return lce_stab_moduli(A, &m, F0, &o, NULL);
    }
}

int main(void)
{
    double A[81], v, t0, t1, th, e, pc, tc;
    int i, n = 2000;
    lce_stab_sweep_options_t so = lce_stab_sweep_options_default();
    nhctx nc;
    const char *tp = getenv("LCE_STAB_TABLE");
    lce_table_t *tab = NULL, *tiny = NULL;
    char err[256];

    printf("== lce_stab_eval (6x6 shift-invert Schur), paper f_c moduli\n");
    lce_stab_moduli_paper(A, LCE_STAB_PAPER_FC, 1, NULL);
    t0 = now();
    for (i = 0; i < n; i++) lce_stab_eval(&v, A, 0.3 + 1e-4 * i, LCE_STAB_NORM_IMPEDANCE, NULL);
    t1 = now();
    printf("impedance: %.2f us per angle\n", 1e6 * (t1 - t0) / n);
    t0 = now();
    for (i = 0; i < n; i++) lce_stab_eval(&v, A, 0.3 + 1e-4 * i, LCE_STAB_NORM_PAPER, NULL);
    t1 = now();
    printf("paper:     %.2f us per angle\n", 1e6 * (t1 - t0) / n);
    lce_stab_moduli_paper(A, LCE_STAB_PAPER_LCE, 0, NULL);
    t0 = now();
    for (i = 0; i < n; i++) lce_stab_eval(&v, A, 0.3 + 1e-4 * i, LCE_STAB_NORM_IMPEDANCE, NULL);
    t1 = now();
    printf("vanishing moduli (pure-LCE list, 2 infinite roots): %.2f us per angle\n", 1e6 * (t1 - t0) / n);

    printf("== one full theta sweep (51 angles + golden-section refinement to 1e-7 rad)\n");
    lce_stab_moduli_paper(A, LCE_STAB_PAPER_FC, 1, NULL);
    t0 = now();
    for (i = 0; i < 20; i++) lce_stab_sweep(&th, &e, NULL, A, &so, NULL);
    t1 = now();
    printf("sweep: %.3f ms (theta_min/pi %.5f, eig %.3g)\n", 1e3 * (t1 - t0) / 20, th / LCE__PI, e);
    nc.B = 1e5; nc.h = 1e-4;
    t0 = now();
    nh_at(&nc, 2.25, A);
    t1 = now();
    printf("NH-spont base state + FD moduli (36 PK1): %.3f ms\n", 1e3 * (t1 - t0));

    printf("== threshold search (Illinois on min_theta min_eig; each step: base state, moduli, sweep)\n");
    so.steps = 20;
    t0 = now();
    lce_stab_find(&pc, &tc, nh_at, &nc, 1.8, 2.8, 1e-7, &so, NULL);
    t1 = now();
    printf("NH-spont, B = 1e5: lambda_s_c = %.7f (ratio %.5f), theta_c/pi = %.3f, %.1f ms\n", pc, pow(pc, 1.5),
           tc / LCE__PI, 1e3 * (t1 - t0));

    printf("== threshold vs FD step h (NH-spont, B = 1e5; Biot's ratio 3.38298)\n");
    printf("%10s %12s %12s %10s\n", "h", "lambda_s_c", "ratio", "ms");
    {
        static const double hs[8] = {1e-2, 3e-3, 1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8};
        for (i = 0; i < 8; i++) {
            nc.h = hs[i];
            t0 = now();
            if (lce_stab_find(&pc, &tc, nh_at, &nc, 1.8, 2.8, 1e-8, &so, NULL) != LCE_OK) { printf("%10.0e failed\n", hs[i]); continue; }
            t1 = now();
            printf("%10.0e %12.7f %12.6f %10.1f\n", hs[i], pc, pow(pc, 1.5), 1e3 * (t1 - t0));
        }
    }

    if (!tp) tp = "data/r2_ls2_a0.05.lcet";
    if (lce_tab_load(&tab, tp, err, sizeof err) != LCE_OK) {
        printf("== relaxed law: table %s not loaded (%s): skipped\n", tp, err);
    } else {
        mixctx mc;
        static const double hs[4] = {1e-3, 3e-4, 1e-4, 3e-5};
        lce_tab_info_t ti;
        lce_tab_get_info(tab, &ti);
        printf("== relaxed mixture f W_R2 + (1-f) W_NH, B = 100 (table %s: %d x %d x %d x %d)\n", tp, ti.n[0], ti.n[1],
               ti.n[2], ti.n[3]);
        printf("%8s %6s %12s %10s %8s %10s\n", "h", "exact", "f_c", "theta_c/pi", "calls", "s");
        mc.t = tab;
        for (i = 0; i < 4; i++) {
            mc.h = hs[i]; mc.exact = 1; mc.calls = 0;
            t0 = now();
            if (lce_stab_find(&pc, &tc, mix_at, &mc, 0.9, 1.0, 1e-5, &so, NULL) != LCE_OK) { printf("%8.0e failed\n", hs[i]); continue; }
            t1 = now();
            printf("%8.0e %6d %12.6f %10.4f %8ld %10.2f\n", hs[i], 1, pc, tc / LCE__PI, mc.calls, t1 - t0);
        }
        mc.h = 1e-4; mc.exact = 0; mc.calls = 0;
        t0 = now();
        if (lce_stab_find(&pc, &tc, mix_at, &mc, 0.9, 1.0, 1e-5, &so, NULL) == LCE_OK)
            printf("%8.0e %6d %12.6f %10.4f %8ld %10.2f   (interpolated table)\n", 1e-4, 0, pc, tc / LCE__PI, mc.calls, now() - t0);
        else printf("interpolated table: no threshold in [0.9, 1]\n");
        /* table resolution: a tiny 3 x 4 x 3 x 3 table (its microstructures only seed the exact CG) */
        {
            lce_tab_options_t o = lce_tab_options_default();
            o.n[0] = 3; o.n[1] = 4; o.n[2] = 3; o.n[3] = 3; o.l3_max = 2.5; o.starts = 4; o.starts1 = 4;
            o.max_sweeps = 2; o.threads = 1; o.lambda_s = ti.lambda_s; o.alpha = ti.alpha;
            t0 = now();
            if (lce_tab_build(&tiny, &o, NULL) == LCE_OK) {
                double tb = now() - t0;
                mc.t = tiny; mc.exact = 1; mc.calls = 0;
                t0 = now();
                if (lce_stab_find(&pc, &tc, mix_at, &mc, 0.9, 1.0, 1e-5, &so, NULL) == LCE_OK)
                    printf("%8.0e %6d %12.6f %10.4f %8ld %10.2f   (tiny 3x4x3x3 table, built in %.1f s)\n", 1e-4, 1, pc,
                           tc / LCE__PI, mc.calls, now() - t0, tb);
                mc.exact = 0; mc.calls = 0;
                t0 = now();
                if (lce_stab_find(&pc, &tc, mix_at, &mc, 0.9, 1.0, 1e-5, &so, NULL) == LCE_OK)
                    printf("%8.0e %6d %12.6f %10.4f %8ld %10.2f   (tiny table, interpolated)\n", 1e-4, 0, pc, tc / LCE__PI,
                           mc.calls, now() - t0);
                else printf("tiny table, interpolated: no threshold in [0.9, 1]\n");
            }
        }
        lce_tab_free(tiny);
        lce_tab_free(tab);
    }
    return 0;
}
