/* validate_static: long runs of the static solver (fem_static.h), minutes.
   1. (c) the relaxed law R2 (table route) at f = 1 on a 2t x 2t x t slab of 20 x 20 x 11 nodes
      from F = I + noise: damped dynamics and L-BFGS with the same budget of force evaluations,
      residual and E/V along the way (the table's stress is not yet the exact derivative of its
      energy: the line search may fall back to forces only; the run says whether it did).
   2. the creased ramp 36 x 1 x 31, lambda_s 2.1 -> 2.45 step 0.05, each stage from the last:
      evaluations, time, E/V and crease amplitude per stage, L-BFGS and damped dynamics.
   3. the time-left estimate: predicted remaining evaluations at 25% and 50% of an L-BFGS run
      against the evaluations it then took.
   4. the paper-size slab of scenes/nh_crease.scene: its first stage, cost per evaluation.
   5. the flat slab's linear threshold (lowest stiffness eigenvalue through zero) against Biot's.
   Usage: validate_static [1][2][3][4][5] (default 1235; 2L / 2D: the ramp with L-BFGS / damped only) */
#define _POSIX_C_SOURCE 200809L
#define LCE_IMPLEMENTATION
#include "../lce.h"
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

static double now_s(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

static lce_fem_mesh_options_t mesh(double Lx, double Ly, double Lz, int nx, int ny, int nz)
{
    lce_fem_mesh_options_t o = lce_fem_mesh_options_default();
    o.L[0] = Lx; o.L[1] = Ly; o.L[2] = Lz; o.n[0] = nx; o.n[1] = ny; o.n[2] = nz;
    return o;
}

/* residual trace at evaluation marks */
typedef struct { long mark[8]; double fres[8], E[8]; int n, k; double V; } trace_t;
static int trace(void *ctx, lce_fem_t *fem, const lce_fem_stats_t *st)
{
    trace_t *t = (trace_t *)ctx;
    (void)fem;
    while (t->k < t->n && st->steps >= t->mark[t->k]) {
        t->fres[t->k] = st->fres; t->E[t->k] = st->energy / t->V; t->k++;
    }
    return 0;
}

static void relaxed(void)
{
    lce_fem_mesh_options_t o = mesh(0.05, 0.05, 0.025, 20, 20, 11);
    lce_material_t m = lce_material_default(LCE_LAW_NH_SPONT);
    lce_table_t *tab = NULL;
    lce_fem_t fem;
    lce_rng_t rng;
    char err[256];
    double *u0;
    long budget = getenv("VALIDATE_BUDGET") ? atol(getenv("VALIDATE_BUDGET")) : 1000;
    int q, k;
    printf("\n1. relaxed law R2 (table), f = 1, 20x20x11 nodes (24000 tets), from F = I + 0.01 hz noise, %ld evaluations each\n", budget);
    if (lce_tab_load(&tab, "results/r2_ls2_a0.05.lcet", err, sizeof err) != LCE_OK) {
        printf("   skipped: %s\n", err);
        return;
    }
    lce_tab_material(&m, tab, 0);
    m.bulk = 100; m.f = 1;
    lce_fem_create(&fem, &o);
    lce_rng_seed(&rng, 4);
    lce_fem_perturb(&fem, 0.01 * fem.h[2], &rng);
    u0 = (double *)malloc(3 * fem.nnodes * sizeof(double));
    memcpy(u0, fem.u, 3 * fem.nnodes * sizeof(double));
    for (q = 0; q < 2; q++) {
        lce_fem_solve_options_t so = lce_fem_solve_options_default();
        lce_fem_static_options_t sp = lce_fem_static_options_default();
        lce_fem_static_t S;
        lce_fem_stats_t st;
        trace_t tr;
        double t0 = now_s();
        lce_result r;
        memset(&tr, 0, sizeof tr);
        tr.n = 5; tr.V = o.L[0] * o.L[1] * o.L[2];
        tr.mark[0] = budget / 8; tr.mark[1] = budget / 4; tr.mark[2] = budget / 2; tr.mark[3] = 3 * budget / 4; tr.mark[4] = budget - 2;
        memcpy(fem.u, u0, 3 * fem.nnodes * sizeof(double));
        lce_fem_solver_reset(&fem);
        so.ftol = 1e-6; so.max_steps = budget; so.monitor = trace; so.monitor_ctx = &tr; so.monitor_every = 1;
        if (q == 0) {
            so.method = LCE_FEM_DAMPED;
            r = lce_fem_relax(&fem, &m, &so, &st);
        } else {
            lce_fem_static_create(&S, &fem, &sp);
            r = lce_fem_minimize(&fem, &m, &so, &sp, &S, &st, NULL);
        }
        printf("   %-7s %6ld evals %8.1f s  residual %.2e  E/V %.10f  %s", q ? "lbfgs" : "damped", st.steps,
               now_s() - t0, st.fres, st.energy / tr.V, lce_result_string(r));
        if (q) { printf("  (forces-only line search: %s, rejected trials %ld)", S.force_mode ? "yes" : "no", S.rejected); lce_fem_static_free(&S); }
        printf("\n      residual at");
        for (k = 0; k < tr.k; k++) printf("  %ld: %.2e", tr.mark[k], tr.fres[k]);
        printf("\n");
        fflush(stdout);
    }
    free(u0);
    lce_fem_free(&fem);
    lce_tab_free(tab);
}

static void ramp(int q0, int q1)
{
    lce_fem_mesh_options_t o = mesh(0.12, 0.12 / 36, 0.1, 36, 1, 31);
    lce_material_t m = lce_material_default(LCE_LAW_NH_SPONT);
    lce_fem_t fem;
    int q;
    printf("\n2. creased ramp 36x1x31 (plane strain, Lx = 1.2 t), lambda_s 2.1 -> 2.45 step 0.05, noise 0.03 hz at each stage, ftol 1e-8\n");
    printf("   %-7s %6s %8s %9s %16s %8s\n", "solver", "ls", "evals", "time s", "E/V", "amp/t");
    m.bulk = 100;
    for (q = q0; q <= q1; q++) {
        lce_rng_t rng;
        double ttot = 0, ls;
        long etot = 0;
        lce_fem_create(&fem, &o);
        lce_rng_seed(&rng, 1);
        for (ls = 2.1; ls < 2.45 + 1e-9; ls += 0.05) {
            lce_fem_solve_options_t so = lce_fem_solve_options_default();
            lce_fem_stats_t st;
            double t0 = now_s(), hg[64], mn = 1e300, mx = -1e300;
            long ev = 0;
            int i;
            lce_result r;
            m.lambda_s = ls;
            lce_fem_perturb(&fem, 0.03 * fem.h[2], &rng);  /* as lce-fem: noise at each stage */
            so.ftol = 1e-8; so.max_steps = 400000;
            lce_fem_solver_reset(&fem);
            if (q == 0) r = lce_fem_minimize(&fem, &m, &so, NULL, NULL, &st, &ev);
            else { so.method = LCE_FEM_DAMPED; r = lce_fem_relax(&fem, &m, &so, &st); ev = st.steps + 1; }
            ttot += now_s() - t0; etot += ev;
            lce_fem_height(&fem, hg);
            for (i = 0; i < fem.nx; i++) { if (hg[i] < mn) mn = hg[i]; if (hg[i] > mx) mx = hg[i]; }
            printf("   %-7s %6.2f %8ld %9.2f %16.10f %8.4f %s\n", q ? "damped" : "lbfgs", ls, ev, now_s() - t0,
                   st.energy / (o.L[0] * o.L[1] * o.L[2]), (mx - mn) / o.L[2], r == LCE_OK ? "" : lce_result_string(r));
            fflush(stdout);
        }
        printf("   %-7s total %8ld evals %8.2f s\n", q ? "damped" : "lbfgs", etot, ttot);
        lce_fem_free(&fem);
    }
}

/* predicted remaining evaluations at 25% / 50% of the run, against what it then took */
typedef struct { lce_fem_static_t *S; long at[64]; double eta[64]; int n; } eta_t;
static int eta_mon(void *ctx, lce_fem_t *fem, const lce_fem_stats_t *st)
{
    eta_t *e = (eta_t *)ctx;
    (void)fem;
    if (e->n < 64) { e->at[e->n] = e->S->evals; e->eta[e->n] = e->S->eta_evals; e->n++; }
    (void)st;
    return 0;
}

static void eta(void)
{
    static const char *name[2] = {"flat 30x15x31 ls 2.2", "creased 2.40 -> 2.45"};
    lce_fem_mesh_options_t oa = mesh(0.1, 0.05, 0.1, 30, 15, 31), ob = mesh(0.1, 0.1 / 30, 0.1, 30, 1, 31);
    int q, k;
    printf("\n3. time-left estimate (eta_evals) against the evaluations actually left, L-BFGS\n");
    for (q = 0; q < 2; q++) {
        lce_fem_t fem;
        lce_material_t m = lce_material_default(LCE_LAW_NH_SPONT);
        lce_fem_solve_options_t so = lce_fem_solve_options_default();
        lce_fem_static_t S;
        lce_fem_stats_t st;
        lce_rng_t rng;
        static eta_t e;
        long total = 0;
        m.bulk = 100; m.lambda_s = q ? 2.45 : 2.2;
        lce_fem_create(&fem, q ? &ob : &oa);
        if (q && lce_fem_load(&fem, "build/bench_static_b240.ckpt", NULL, 0, NULL) != LCE_OK) {
            printf("   %s: skipped (run make bench first: it writes the 2.40 state)\n", name[q]);
            lce_fem_free(&fem);
            continue;
        }
        if (!q) { lce_rng_seed(&rng, 4); lce_fem_perturb(&fem, 0.03 * fem.h[2], &rng); }
        lce_fem_static_create(&S, &fem, NULL);
        memset(&e, 0, sizeof e); e.S = &S;
        so.ftol = 1e-8; so.max_steps = 400000; so.monitor = eta_mon; so.monitor_ctx = &e;
        so.monitor_every = q ? 60 : 4;
        lce_fem_minimize(&fem, &m, &so, NULL, &S, &st, &total);
        printf("   %-22s total %ld evals; at evals (predicted left / actual left):", name[q], total);
        for (k = 1; k < e.n; k++)
            if (e.at[k] >= total / 4 && (k == 1 || e.at[k - 1] < total / 4 || (e.at[k] >= total / 2 && e.at[k - 1] < total / 2)))
                printf("  %ld (%.0f / %ld)", e.at[k], e.eta[k], total - e.at[k]);
        printf("\n");
        lce_fem_static_free(&S);
        lce_fem_free(&fem);
    }
}

/* the paper-size slab of scenes/nh_crease.scene (151 x 151 x 31 nodes, 4.1M tets): its first
   stage (reference -> lambda_s = 1.02, noise 0.03 hz) with L-BFGS, and the cost of one force
   evaluation and of one preconditioner application, for an extrapolation of the whole scene */
static void paper(void)
{
    lce_fem_mesh_options_t o = mesh(0.5, 0.5, 0.1, 151, 151, 31);
    lce_material_t m = lce_material_default(LCE_LAW_NH_SPONT);
    lce_fem_solve_options_t so = lce_fem_solve_options_default();
    lce_fem_static_options_t sp = lce_fem_static_options_default();
    lce_fem_static_t S;
    lce_fem_stats_t st;
    lce_fem_t fem;
    lce_rng_t rng;
    double t0, tf, tp, E;
    long ev = 0;
    int k;
    lce_result r;
    m.bulk = 100; m.lambda_s = 1.02;
    printf("\n4. paper-size slab 151x151x31 (4.1M tets), stage 1.0 -> 1.02 from the reference, noise 0.03 hz, ftol 1e-8\n");
    if (lce_fem_create(&fem, &o) != LCE_OK) { printf("   skipped: no memory\n"); return; }
    lce_rng_seed(&rng, 1);
    lce_fem_perturb(&fem, 0.03 * fem.h[2], &rng);
    t0 = now_s();
    for (k = 0; k < 3; k++) lce_fem_forces(&fem, &m, fem.u, fem.f, &E);
    tf = (now_s() - t0) / 3;
    if (lce_fem_static_create(&S, &fem, &sp) != LCE_OK) { printf("   skipped: no memory\n"); lce_fem_free(&fem); return; }
    t0 = now_s();
    lce__fst_precond(&fem, &m, 0, S.dinv);
    { long ev0 = 0; lce__fst_fourier_setup(&S, &fem, &m, 0, 0, &ev0); }
    tp = now_s() - t0;
    t0 = now_s();
    for (k = 0; k < 3; k++) lce__fst_fourier_apply(&S, &fem, fem.f, S.xt);
    printf("   one force evaluation %.3f s, preconditioner setup %.2f s, one application %.3f s\n", tf, tp, (now_s() - t0) / 3);
    fflush(stdout);
    so.ftol = 1e-8; so.max_steps = 3000;
    t0 = now_s();
    r = lce_fem_minimize(&fem, &m, &so, &sp, &S, &st, &ev);
    printf("   lbfgs: %ld evals %.1f s, residual %.2e, E/V %.12f %s\n", ev, now_s() - t0, st.fres,
           st.energy / (o.L[0] * o.L[1] * o.L[2]), lce_result_string(r));
    lce_fem_static_free(&S);
    lce_fem_free(&fem);
}

/* 5. the linear threshold of the flat NH-spont slab (plane strain, Lx = t, n0 = x, B = 100 mu):
   the lambda_s where the lowest stiffness eigenvalue of the homogeneous state (lce_fem_lowest_mode)
   crosses zero, by regula falsi (Illinois), on meshes h = t/24, t/48, t/96. The slab's modes of
   wavelength t/m, m >= 2, hardly feel the clamp (e^-4pi), so as h -> 0 the threshold tends to
   Biot's half-space value 2.2428 (lce-stab --law nh-spont --find lambda-s), from above: the mesh
   stiffens the short waves. */
static double flat_lowest(int nz, double ls, double *mode, long *ev)
{
    lce_fem_t fem;
    lce_fem_mesh_options_t o = mesh(0.1, 0.1 / (nz - 1), 0.1, nz - 1, 1, nz);
    lce_material_t m = lce_material_default(LCE_LAW_NH_SPONT);
    lce_fem_solve_options_t so = lce_fem_solve_options_default();
    lce_fem_stats_t st;
    lce_fem_stability_t s;
    m.bulk = 100; m.lambda_s = ls; m.n0[0] = 1; m.n0[1] = m.n0[2] = 0;
    if (lce_fem_create(&fem, &o) != LCE_OK) return NAN;
    so.ftol = 1e-10; so.max_steps = 2000;
    lce_fem_minimize(&fem, &m, &so, NULL, NULL, &st, NULL);
    lce_fem_lowest_mode(&fem, &m, NULL, 1e-4, 2000, mode, &s);
    *ev += s.evals;
    lce_fem_free(&fem);
    return s.lambda;
}
static void threshold(void)
{
    int meshes[3] = {25, 49, 97}, q;
    double th[3];
    printf("\n5. linear threshold of the flat NH-spont slab (plane strain, Lx = t), lambda_s where the lowest\n"
           "   stiffness eigenvalue crosses zero; Biot (half-space, B = 100 mu): 2.2428\n");
    for (q = 0; q < 3; q++) {
        int nz = meshes[q], it, side = 0;
        long ev = 0;
        double a = 2.1, b = 2.7, fa, fb, c = 0, fc, t0 = now_s();
        double *mode = (double *)calloc(3 * (size_t)nz * nz, sizeof(double));
        fa = flat_lowest(nz, a, NULL, &ev); fb = flat_lowest(nz, b, NULL, &ev);
        th[q] = NAN;
        if (!(fa > 0 && fb < 0)) { printf("   nz %d: no sign change on [%.2f, %.2f] (%g, %g)\n", nz, a, b, fa, fb); free(mode); continue; }
        for (it = 0; it < 40 && b - a > 1e-5; it++) {   /* Illinois regula falsi */
            c = (a * fb - b * fa) / (fb - fa);
            fc = flat_lowest(nz, c, mode, &ev);
            if (fc > 0) { a = c; fa = fc; if (side == 1) fb /= 2; side = 1; }
            else { b = c; fb = fc; if (side == -1) fa /= 2; side = -1; }
            if (fabs(fc) < 1e-5) break;   /* lambda in mu/t^2: ~3e-7 in lambda_s */
        }
        th[q] = c;
        printf("   h = t/%-3d (%3d x 1 x %3d nodes): threshold %.5f  (%d steps, %ld evaluations, %.1f s)\n",
               nz - 1, nz - 1, nz, c, it, ev, now_s() - t0);
        fflush(stdout);
        free(mode);
    }
    {   /* the meshes halve h: order and limit from the three */
        double d1 = th[0] - th[1], d2 = th[1] - th[2], p = d1 > 0 && d2 > 0 ? log(d1 / d2) / log(2.0) : NAN;
        printf("   from t/%d, t/%d, t/%d: observed order %.2f, Richardson limit %.4f\n", meshes[0] - 1, meshes[1] - 1,
               meshes[2] - 1, p, p > 0 ? th[2] - d2 / (pow(2.0, p) - 1) : NAN);
    }
}

int main(int argc, char **argv)
{
    const char *w = argc > 1 ? argv[1] : "1235";
    if (strchr(w, '3')) eta();
    if (strchr(w, '2')) ramp(strchr(w, 'D') ? 1 : 0, strchr(w, 'L') ? 0 : 1);  /* 2L: L-BFGS only, 2D: damped only */
    if (strchr(w, '1')) relaxed();
    if (strchr(w, '4')) paper();
    if (strchr(w, '5')) threshold();
    return 0;
}
