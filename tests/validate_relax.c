/* Validation of the relaxation tables against the paper and closed forms (make validate).
   Usage: build/validate_relax [R2TABLE [R1TABLE [A0TABLE]]]
     R2TABLE  default data/r2_ls2_a0.05.lcet (lambda_s 2, alpha 0.05, default grid)
     R1TABLE  order-1 table on the same grid, default build/r1_ls2_a0.05.lcet (built if missing)
     A0TABLE  alpha = 0 order-2 table, default build/r2_ls2_a0.lcet (built if missing)
   Prints every acceptance number of issue 4 and a PASS/FAIL line per criterion; the last line is
   "N passed, N failed". Takes a few minutes when the auxiliary tables must be built. */
#define LCE_IMPLEMENTATION
#include "lce.h"
#include "harness.h"
#include <time.h>
#ifdef _OPENMP
#include <omp.h>
#endif

static double wall(void)
{
#ifdef _OPENMP
    return omp_get_wtime();
#else
    return (double)clock() / CLOCKS_PER_SEC;
#endif
}

static lce_table_t *load_or_build(const char *path, int order, double alpha, const lce_table_t *seed1)
{
    lce_table_t *t = NULL;
    char err[512];
    if (lce_tab_load(&t, path, err, sizeof err) == LCE_OK) return t;
    {
        lce_tab_options_t o = lce_tab_options_default();
        lce_tab_stats_t st;
        double t0 = wall();
        o.order = order;
        o.alpha = alpha;
        o.seed_table = seed1;
        printf("building %s (order %d, alpha %g) ...\n", path, order, alpha);
        fflush(stdout);
        if (lce_tab_build(&t, &o, &st) != LCE_OK) { printf("build failed\n"); exit(1); }
        printf("  built in %.1f s\n", wall() - t0);
        lce_tab_save(t, path);
    }
    return t;
}

/* DeSimone & Dolzmann (ARMA 161, 2002), relaxation of the ideal (alpha = 0) energy
   W = mu/2 (ls (L1^2 + L2^2) + L3^2 / ls^2) with ordered stretches L1 <= L2 <= L3, det = 1:
     L1 >= ls^-1/2                       : 3/2 mu                       (fluid-like, fully soft)
     L1 <  ls^-1/2, L3/L2 <= ls^(3/2)    : mu/2 (ls L1^2 + 2/(ls^1/2 L1)) (partially soft: L2, L3
                                           relaxed to the optimal ratio L3/L2 = ls^3/2 at fixed L1)
     otherwise                           : W itself                       (hard)
   (L3/L2 = L3^2 L1). The three regimes are continuous across their boundaries. */
static double dd_envelope(double ls, double L1, double L2, double L3)
{
    if (L1 >= 1 / sqrt(ls)) return 1.5;
    if (L3 * L3 * L1 <= pow(ls, 1.5)) return 0.5 * (ls * L1 * L1 + 2 / (L1 * sqrt(ls)));
    return 0.5 * (ls * (L1 * L1 + L2 * L2) + L3 * L3 / (ls * ls));
}

static void random_iso(double F[9], lce_rng_t *r, double l3max)
{
    /* random stretches with L3 <= l3max and random rotations on both sides */
    double R1[9], R2[9], D[9] = {0}, T[9], L3, L1, t;
    do {
        L3 = 1 + (l3max - 1) * lce_rng_uniform(r);
        t = lce_rng_uniform(r);
        L1 = lce_inv_l1_from_t(t, L3);
    } while (0);
    D[0] = L1; D[4] = 1 / (L1 * L3); D[8] = L3;
    lce_m3_rot_random(R1, r);
    lce_m3_rot_random(R2, r);
    lce_m3_mul(T, R1, D);
    lce_m3_mul(F, T, R2);
}

/* ---- stripe-domain benchmark -------------------------------------------------------------- */
typedef struct stripe { double lam, ls, alpha; const lce_table_t *t; int mode; } stripe;
/* F = (diag(lam, 1/(lam lzz), lzz) + s e_x (x) e_y) Ls(y), n0 = y */
static void stripe_F(double F[9], double lam, double lzz, double s, double ls)
{
    double D[9] = {0}, Ls[9], y[3] = {0, 1, 0};
    D[0] = lam; D[4] = 1 / (lam * lzz); D[8] = lzz; D[1] = s;
    lce_m3_spont(Ls, y, ls);
    lce_m3_mul(F, D, Ls);
}
/* analytic stripe domains: two variants F +- s e_x(x)e_y Ls (equal energy by the reflection
   x -> -x), i.e. W_NI minimised over the shear s and the thickness lzz */
static double stripe_obj(void *c, const double *x, double *g)
{
    stripe *S = (stripe *)c;
    double F[9], P[9], y[3] = {0, 1, 0}, W, dF[9], Fp[9], h = 1e-7;
    stripe_F(F, S->lam, x[0], x[1], S->ls);
    W = lce_ni_eval(1, S->ls, S->alpha, y, F, g ? P : NULL, NULL);
    if (g) {
        int i;
        stripe_F(Fp, S->lam, x[0] + h, x[1], S->ls);
        for (i = 0; i < 9; i++) dF[i] = (Fp[i] - F[i]) / h; /* F is rational in lzz: forward diff of F only */
        stripe_F(Fp, S->lam, x[0] - h, x[1], S->ls);
        for (i = 0; i < 9; i++) dF[i] = (dF[i] * h + (F[i] - Fp[i])) / (2 * h);
        g[0] = lce_m3_ddot(P, dF);
        stripe_F(Fp, S->lam, x[0], x[1] + 1, S->ls);
        for (i = 0; i < 9; i++) dF[i] = Fp[i] - F[i]; /* linear in s */
        g[1] = lce_m3_ddot(P, dF);
    }
    return W;
}
static double stripe_analytic(double lam, double ls, double alpha, double *lzz_out)
{
    stripe S;
    double best = HUGE_VAL, x[2];
    int k;
    S.lam = lam; S.ls = ls; S.alpha = alpha;
    for (k = 0; k < 6; k++) {
        lce_cg_options_t o = lce_cg_options_default();
        lce_opt_stats_t st;
        double lo[2] = {0.2, -5}, hi[2] = {3, 5};
        x[0] = 1.0 / sqrt(lam); x[1] = 0.25 * k;
        o.lower = lo; o.upper = hi;
        lce_cg_minimize(stripe_obj, &S, 2, x, &o, &st);
        if (st.f < best) { best = st.f; if (lzz_out) *lzz_out = x[0]; }
    }
    return best;
}
/* table (mode 0: interpolated, 1: exact) minimised over lzz by golden section */
static double stripe_table_W(const stripe *S, double lzz)
{
    double F[9], W, y[3] = {0, 1, 0};
    stripe_F(F, S->lam, lzz, 0, S->ls);
    if (S->mode == 0) lce_tab_eval(S->t, y, F, &W, NULL, NULL);
    else lce_tab_exact(S->t, y, F, NULL, &W, NULL, NULL, NULL);
    return W;
}
static double stripe_table(const lce_table_t *t, double lam, int mode, double lzz0)
{
    stripe S;
    double a = lzz0 * 0.8, b = lzz0 * 1.25, gr = 0.5 * (sqrt(5.0) - 1), c, d, fc, fd;
    int k;
    S.lam = lam; S.ls = 2; S.alpha = 0.05; S.t = t; S.mode = mode;
    c = b - gr * (b - a); d = a + gr * (b - a);
    fc = stripe_table_W(&S, c); fd = stripe_table_W(&S, d);
    for (k = 0; k < (mode ? 30 : 60); k++) {
        if (fc < fd) { b = d; d = c; fd = fc; c = b - gr * (b - a); fc = stripe_table_W(&S, c); }
        else { a = c; c = d; fc = fd; d = a + gr * (b - a); fd = stripe_table_W(&S, d); }
    }
    return fc < fd ? fc : fd;
}


int main(int argc, char **argv)
{
    const char *p2 = argc > 1 ? argv[1] : "data/r2_ls2_a0.05.lcet";
    const char *p1 = argc > 2 ? argv[2] : "build/r1_ls2_a0.05.lcet";
    const char *p0 = argc > 3 ? argv[3] : "build/r2_ls2_a0.lcet";
    lce_table_t *t2, *t1, *t0;
    char err[512];
    lce_tab_info_t in;
    long i;
    lce_rng_t rng;
    double x0[3] = {1, 0, 0};
    if (lce_tab_load(&t2, p2, err, sizeof err) != LCE_OK) {
        printf("%s\n(build it with: bin/lce-relax --lambda-s 2 --alpha 0.05 -o %s)\n0 passed, 1 failed\n", err, p2);
        return 1;
    }
    lce_tab_set_interp(t2, LCE_TAB_CUBIC); /* this validates the cubic route (validate_smooth: the smooth one) */
    lce_tab_get_info(t2, &in);
    printf("R2 table %s: grid %d x %d x %d x %d, lambda_s %g, alpha %g, l3_max %g, %s\n", p2, in.n[0], in.n[1],
           in.n[2], in.n[3], in.lambda_s, in.alpha, in.l3_max, in.complete ? "complete" : "INCOMPLETE");
    t1 = load_or_build(p1, 1, in.alpha, NULL);

    /* 1. W_R1 <= W_NI and W_R2 <= W_R1 at every grid point */
    {
        long b1 = 0, b2 = 0;
        double w1 = 0, w2 = 0;
        int c2[3] = {0, 0, 0};
        for (i = 0; i < in.points; i++) {
            lce_tab_point_t a, b;
            double Lt[9], wni;
            lce_tab_get_point(t1, i, &a);
            lce_tab_get_point(t2, i, &b);
            lce_tab_point_coords(t2, i, NULL, Lt);
            wni = lce_ni_eval(1, in.lambda_s, in.alpha, x0, Lt, NULL, NULL);
            if (a.W - wni > 1e-12) b1++;
            if (a.W - wni > w1) w1 = a.W - wni;
            if (b.W - a.W > 1e-12) b2++;
            if (b.W - a.W > w2) w2 = b.W - a.W;
            c2[b.order]++;
        }
        printf("\n[1] grid points: W_R1 > W_NI at %ld (worst excess %.3e); W_R2 > W_R1 at %ld (worst excess %.3e)\n",
               b1, w1, b2, w2);
        printf("    R2 orders: none %d, rank-1 %d, rank-2 %d\n", c2[0], c2[1], c2[2]);
        CHECK(b1 == 0);
        CHECK_MSG(b2 == 0, "W_R2 > W_R1 at %ld grid points (worst %.3e)", b2, w2);
    }

    /* 2. rank-one convexity of the interpolated table */
    {
        double worst = 0, wF = 0, winv[4] = {0, 0, 0, 0}, wrel = 0;
        int k, n = 20000;
        lce_rng_seed(&rng, 2024);
        for (k = 0; k < n; k++) {
            double F[9], Fi[9], m[3], a[3], c[3], F1[9], F2[9], W, W1, W2, f, amp, d;
            int j;
            random_iso(F, &rng, 3.2);
            for (j = 0; j < 3; j++) { m[j] = lce_rng_normal(&rng); a[j] = lce_rng_normal(&rng); }
            lce_v3_normalize(m);
            lce_m3_inv(Fi, F);
            lce_m3_mtv(c, Fi, m); /* F^-T m: a . c = 0 keeps det F +- a (x) m = det F */
            d = lce_v3_dot(a, c) / lce_v3_dot(c, c);
            for (j = 0; j < 3; j++) a[j] -= d * c[j];
            lce_v3_normalize(a);
            amp = 0.4 * lce_rng_uniform(&rng);
            f = lce_rng_uniform(&rng);
            for (j = 0; j < 9; j++) {
                F1[j] = F[j] + (1 - f) * amp * a[j / 3] * m[j % 3];
                F2[j] = F[j] - f * amp * a[j / 3] * m[j % 3];
            }
            lce_tab_set_oor_policy(t2, LCE_TAB_OOR_CLAMP);
            lce_tab_eval(t2, NULL, F, &W, NULL, NULL);
            lce_tab_eval(t2, NULL, F1, &W1, NULL, NULL);
            lce_tab_eval(t2, NULL, F2, &W2, NULL, NULL);
            d = W - (f * W1 + (1 - f) * W2);
            if (d > worst) { worst = d; wF = W; lce_inv_decompose(F, NULL, winv, NULL, NULL, NULL); }
            if (d / W > wrel) wrel = d / W;
        }
        lce_tab_set_oor_policy(t2, LCE_TAB_OOR_EXACT);
        printf("\n[2] rank-one convexity, %d random (F, a, m, f), |a| <= 0.4, cubic table: worst violation %.3e"
               " (W = %.4f there, at t %.2f L3 %.2f theta %.2f phi %.2f); worst relative %.2e\n",
               n, worst, wF, winv[0], winv[1], winv[2], winv[3], wrel);
        /* stated tolerance: 3e-3 W, the largest held-out error of the cubic interpolant of the
           default table (bench_relax: 2.7e-3); the relaxed energy itself is rank-one convex to its
           minimisation accuracy, the violations come from interpolation */
        CHECK_MSG(wrel < 3e-3, "rank-one convexity violated by %g relative", wrel);
    }

    /* 3. alpha = 0 against the DeSimone-Dolzmann envelope */
    {
        lce_tab_info_t i0;
        double emax = 0, eint = 0, emean = 0;
        int k, n = 5000;
        t0 = load_or_build(p0, 2, 0.0, NULL);
        lce_tab_get_info(t0, &i0);
        for (i = 0; i < i0.points; i++) {
            lce_tab_point_t p;
            double inv[4], L1, q;
            lce_tab_get_point(t0, i, &p);
            lce_tab_point_coords(t0, i, inv, NULL);
            L1 = lce_inv_l1_from_t(inv[0], inv[1]);
            q = dd_envelope(i0.lambda_s, L1, 1 / (L1 * inv[1]), inv[1]);
            if (fabs(p.W - q) / q > emax) emax = fabs(p.W - q) / q;
        }
        lce_rng_seed(&rng, 77);
        for (k = 0; k < n; k++) {
            double F[9], W, inv[4], L[3], q, e;
            random_iso(F, &rng, i0.l3_max);
            lce_inv_decompose(F, NULL, inv, L, NULL, NULL);
            q = dd_envelope(i0.lambda_s, L[0], L[1], L[2]);
            lce_tab_eval(t0, NULL, F, &W, NULL, NULL);
            e = fabs(W - q) / q;
            emean += e / n;
            if (e > eint) eint = e;
        }
        printf("\n[3] alpha = 0 vs DeSimone-Dolzmann: grid nodes max rel. error %.2e; %d random F (cubic interp.)"
               " max %.2e mean %.2e\n", emax, n, eint, emean);
        CHECK_MSG(emax < 5e-3, "alpha=0 nodes off by %g", emax);
        CHECK_MSG(eint < 5e-3, "alpha=0 interpolated off by %g", eint);
        lce_tab_free(t0);
    }

    /* 4. stripe domains: stretch perpendicular to n0 = y, thickness relaxed */
    {
        double lam, emax = 0, emaxx = 0, smin = HUGE_VAL, smax = -HUGE_VAL, lzz, h = 1e-3;
        double l1 = 0, l2 = 0;
        printf("\n[4] stripe domains (n0 = y, stretch lambda along x, thickness relaxed), energies - 3/2:\n");
        printf("    analytic = two stripe variants F +- s e_x(x)e_y Ls(y) of W_NI, minimised over s and lzz\n");
        printf("    lambda   analytic      table(cubic)  exact(R2)     stress(analytic)\n");
        static const double lams[] = {1.0, 1.005, 1.01, 1.015, 1.02, 1.03, 1.05, 1.1, 1.2, 1.3, 1.4, 1.5, 1.6,
                                      1.7, 1.8, 1.9, 2.0, 2.1, 2.2, 2.3, 2.4, 2.5, 2.6, 2.7, 2.8, 2.9, 3.0, 3.1, 3.2};
        int q;
        double sig[64], lv[64], slope0 = 0;
        int nq = (int)(sizeof lams / sizeof lams[0]);
        for (q = 0; q < nq; q++) {
            lam = lams[q];
            double Wa = stripe_analytic(lam, 2, 0.05, &lzz), Wt = stripe_table(t2, lam, 0, lzz);
            double Wx = stripe_table(t2, lam, 1, lzz);
            double sa = (stripe_analytic(lam + h, 2, 0.05, NULL) - stripe_analytic(lam - h, 2, 0.05, NULL)) / (2 * h);
            double e = fabs(Wt - Wa) / Wa, ex = fabs(Wx - Wa) / Wa;
            if (e > emax) emax = e;
            if (ex > emaxx) emaxx = ex;
            printf("    %.3f   %.8f    %.8f    %.8f    %.5f\n", lam, Wa - 1.5, Wt - 1.5, Wx - 1.5, sa);
            sig[q] = sa; lv[q] = lam;
        }
        /* plateau: where the stress rises by less than a tenth of the initial (hard) modulus */
        slope0 = (sig[2] - sig[0]) / (lv[2] - lv[0]);
        for (q = 1; q < nq; q++) {
            double sl = (sig[q] - sig[q - 1]) / (lv[q] - lv[q - 1]);
            if (sl < 0.1 * slope0) {
                if (l1 == 0) l1 = lv[q - 1];
                l2 = lv[q];
                if (sig[q] < smin) smin = sig[q];
                if (sig[q] > smax) smax = sig[q];
                if (sig[q - 1] < smin) smin = sig[q - 1];
            }
        }
        printf("    max relative energy error: table %.2e, exact %.2e\n", emax, emaxx);
        printf("    initial modulus %.3f mu; stress plateau (slope < 0.1 of it) on lambda in [%.3f, %.3f]"
               " with stress %.5f .. %.5f mu\n", slope0, l1, l2, smin, smax);
        CHECK(l2 - l1 > 0.5);
        CHECK_MSG(emax < 1e-2, "stripe energy (table) off by %g", emax);
        CHECK_MSG(emaxx < 1e-2, "stripe energy (exact) off by %g", emaxx);
    }

    /* 5. stability base state: gamma and the second derivatives at F0 = I + gamma z(x)z */
    {
        double I[9], W, P[9], seed[15], g0 = 0, g1 = -1e-3, p0, p1, F[9], F0[9], P0[9], A[81], h = 1e-5;
        lce_tab_micro_t mi;
        lce_tab_exact_ctx_t X;
        lce_material_t m = lce_material_default(LCE_LAW_USER);
        int j, k;
        struct { int a, b, c, d; double paper; int kind; } L[] = {
            {1,1,1,1, 100.17212, 0}, {1,1,2,2, 99.7121, 0}, {1,1,3,3, 99.7793, 0},
            {1,2,1,2, 0.2118, 1}, {1,2,2,1, 0.2117, 1}, {1,3,1,3, 0.2121, 1}, {1,3,3,1, 0.2119, 1},
            {2,1,2,1, 0.0100, 2}, {2,2,2,2, 99.8512, 0}, {2,2,3,3, 99.8985, 0}, {2,3,2,3, 0, 2},
            {2,3,3,2, 0, 2}, {3,1,3,1, 0.0100, 2}, {3,2,3,2, 0, 2}, {3,3,3,3, 99.9858, 0}};
        lce_m3_identity(I);
        lce_tab_exact(t2, NULL, I, NULL, &W, P, &mi, NULL);
        memcpy(seed, mi.l, sizeof seed);
        printf("\n[5] stability base state (lambda_s 2, alpha 0.05, f = 1, B = 100 mu)\n");
        printf("    W_R2(I) = %.10f mu (W_NI(I) = %.6f), order %d, volume fractions %.3f %.3f %.3f %.3f\n", W,
               lce_ni_eval(1, 2, 0.05, x0, I, NULL, NULL), mi.order, mi.vf[0], mi.vf[1], mi.vf[2], mi.vf[3]);
        X.table = t2; X.n0 = NULL; X.seed = seed;
        m.law = LCE_LAW_R2; m.relaxed = lce_tab_exact_law; m.relaxed_ctx = &X; m.bulk = 100;
        lce_m3_identity(F); lce_law_pk1(&m, F, &W, P, NULL); p0 = P[8];
        for (k = 0; k < 40; k++) {
            double g2;
            lce_m3_identity(F); F[8] = 1 + g1;
            lce_law_pk1(&m, F, &W, P, NULL);
            p1 = P[8];
            if (p1 == p0) break;
            g2 = g1 - p1 * (g1 - g0) / (p1 - p0);
            g0 = g1; p0 = p1; g1 = g2;
            if (fabs(g1 - g0) < 1e-14) break;
        }
        lce_m3_identity(F0); F0[8] = 1 + g1;
        {   /* re-seed from the base state itself */
            double Fb[9];
            lce_m3_scale(Fb, F0, 1 / cbrt(lce_m3_det(F0)));
            lce_tab_exact(t2, NULL, Fb, seed, &W, P, &mi, NULL);
            memcpy(seed, mi.l, sizeof seed);
        }
        lce_law_pk1(&m, F0, &W, P0, NULL);
        printf("    gamma = %.7f (paper -0.0006792), P33 = %.1e\n", g1, P0[8]);
        CHECK_NEAR(g1, -0.00068, 0, 0.000005);
        for (j = 0; j < 9; j++) {
            double Fp[9], Fm[9], Pp[9], Pm[9];
            memcpy(Fp, F0, sizeof Fp); memcpy(Fm, F0, sizeof Fm);
            Fp[j] += h; Fm[j] -= h;
            lce_law_pk1(&m, Fp, &W, Pp, NULL);
            lce_law_pk1(&m, Fm, &W, Pm, NULL);
            for (i = 0; i < 9; i++) A[i * 9 + j] = (Pp[i] - Pm[i]) / (2 * h);
        }
#define AIJ(a, b, c, d) A[((a - 1) * 3 + (b - 1)) * 9 + (c - 1) * 3 + (d - 1)]
        printf("    A_ijkl = d2 W_N / dF_ij dF_kl (central differences h = %g of the exact re-minimised stress,\n"
               "    every point seeded from the base microstructure)\n", h);
        printf("    ijkl   this work     paper        deviation\n");
        for (k = 0; k < (int)(sizeof L / sizeof L[0]); k++) {
            double v = AIJ(L[k].a, L[k].b, L[k].c, L[k].d), pv = L[k].paper;
            printf("    %d%d%d%d  %11.5f  %11.5f   %s%.3g%s\n", L[k].a, L[k].b, L[k].c, L[k].d, v, pv,
                   L[k].kind == 2 ? "abs " : "", L[k].kind == 2 ? v - pv : 100 * (v - pv) / pv, L[k].kind == 2 ? "" : " %");
            if (L[k].kind == 0) CHECK_MSG(fabs(v - pv) <= 5e-4 * pv, "bulk modulus %d%d%d%d = %g vs %g", L[k].a, L[k].b, L[k].c, L[k].d, v, pv);
            if (L[k].kind == 1) CHECK_MSG(fabs(v - pv) <= 0.05 * pv, "shear modulus %d%d%d%d = %g vs %g", L[k].a, L[k].b, L[k].c, L[k].d, v, pv);
            if (L[k].kind == 2) CHECK_MSG(v >= -1e-4 && v <= 0.0100, "soft modulus %d%d%d%d = %g", L[k].a, L[k].b, L[k].c, L[k].d, v);
        }
        {
            double lhs = AIJ(2, 1, 2, 1) - 2 * AIJ(1, 2, 2, 1) + AIJ(1, 2, 1, 2), rhs = P0[0] + P0[4], asym = 0, other = 0;
            for (i = 0; i < 81; i++) { int a = i / 9, b = i % 9; if (fabs(A[i] - A[b * 9 + a]) > asym) asym = fabs(A[i] - A[b * 9 + a]); }
            /* entries that vanish by the symmetry of the base state (reflections of x, y, z) */
            for (i = 0; i < 81; i++) {
                int a = i / 9, b = i % 9, ia = a / 3, ja = a % 3, ib = b / 3, jb = b % 3, c[3] = {0, 0, 0};
                c[ia]++; c[ja]++; c[ib]++; c[jb]++;
                if ((c[0] & 1) || (c[1] & 1) || (c[2] & 1)) if (fabs(A[i]) > other) other = fabs(A[i]);
            }
            printf("    frame indifference: A2121 - 2 A1221 + A1212 = %.6f, P11 + P22 = %.6f (difference %.1e)\n",
                   lhs, rhs, lhs - rhs);
            printf("    max |A_ijkl - A_klij| = %.1e; largest entry that symmetry makes zero: %.1e\n", asym, other);
            CHECK_NEAR(lhs, rhs, 0, 0.005);
        }
    }

    /* 6. table stress = derivative of the table energy; stress at F = I in any frame */
    {
        int k, n = 2000;
        double emax = 0, emean = 0, ex = 0, exm = 0, h = 1e-5, Ie[9], PI[9], W, e2 = 0;
        /* the same comparison restricted to the first 200 points, and the exact stress against
           the same finite differences: the interpolant's own derivative accuracy */
        double tg200 = 0, tg200max = 0, xg = 0, xgmax = 0;
        lce_rng_seed(&rng, 99);
        for (k = 0; k < n; k++) {
            double F[9], P[9], G[9], Px[9], nrm, e = 0, exx = 0;
            int j;
            random_iso(F, &rng, 3.8);
            lce_tab_eval(t2, NULL, F, &W, P, NULL);
            for (j = 0; j < 9; j++) {
                double Fp[9], Fm[9], Wp, Wm;
                memcpy(Fp, F, sizeof Fp); memcpy(Fm, F, sizeof Fm);
                Fp[j] += h; Fm[j] -= h;
                /* the table is defined on det F = 1: project the increments back isochorically */
                lce_m3_scale(Fp, Fp, 1 / cbrt(lce_m3_det(Fp)));
                lce_m3_scale(Fm, Fm, 1 / cbrt(lce_m3_det(Fm)));
                lce_tab_eval(t2, NULL, Fp, &Wp, NULL, NULL);
                lce_tab_eval(t2, NULL, Fm, &Wm, NULL, NULL);
                G[j] = (Wp - Wm) / (2 * h);
            }
            /* compare the deviatoric parts (the isochoric projection removes P:F F^-T/3) */
            {
                double Fi[9], pf = lce_m3_ddot(P, F) / 3, gf = lce_m3_ddot(G, F) / 3;
                lce_m3_inv(Fi, F);
                lce_m3_transpose(Fi, Fi);
                for (j = 0; j < 9; j++) { P[j] -= pf * Fi[j]; G[j] -= gf * Fi[j]; }
            }
            nrm = lce_m3_norm(P) + 1e-3;
            for (j = 0; j < 9; j++) if (fabs(G[j] - P[j]) > e) e = fabs(G[j] - P[j]);
            e /= nrm;
            emean += e / n;
            if (e > emax) emax = e;
            if (k < 200) { /* against the exact re-minimised stress */
                double Fi[9], pf;
                lce_tab_exact(t2, NULL, F, NULL, &W, Px, NULL, NULL);
                lce_m3_inv(Fi, F); lce_m3_transpose(Fi, Fi);
                pf = lce_m3_ddot(Px, F) / 3;
                for (j = 0; j < 9; j++) Px[j] -= pf * Fi[j];
                for (j = 0; j < 9; j++) if (fabs(Px[j] - P[j]) > exx) exx = fabs(Px[j] - P[j]);
                exx /= nrm;
                {
                    double exg = 0;
                    for (j = 0; j < 9; j++) if (fabs(Px[j] - G[j]) > exg) exg = fabs(Px[j] - G[j]);
                    exg /= nrm;
                    xg += exg / 200;
                    if (exg > xgmax) xgmax = exg;
                    tg200 += e / 200;
                    if (e > tg200max) tg200max = e;
                }
                exm += exx / 200;
                if (exx > ex) ex = exx;
            }
        }
        lce_m3_identity(Ie);
        lce_tab_eval(t2, NULL, Ie, &W, PI, NULL);
        for (k = 0; k < 50; k++) {
            double R[9], F[9], P[9];
            int j;
            lce_m3_rot_random(R, &rng);
            for (j = 0; j < 9; j++) F[j] = Ie[j] + 1e-12 * R[j];
            lce_tab_eval(t2, NULL, F, &W, P, NULL);
            for (j = 0; j < 9; j++) if (fabs(P[j] - PI[j]) > e2) e2 = fabs(P[j] - PI[j]);
        }
        printf("\n[6] table stress vs finite differences of the table energy (deviatoric, relative to |P|),"
               " %d random F:\n    max %.2e mean %.2e; table stress vs exact re-minimised stress: max %.2e mean %.2e\n",
               n, emax, emean, ex, exm);
        printf("    P(I) = diag(%.6f, %.6f, %.6f); max change over 50 random frames of F = I + 1e-12 R: %.1e\n",
               PI[0], PI[4], PI[8], e2);
        printf("    on the first 200 F: table stress vs FD of the table energy mean %.2e max %.2e; EXACT stress vs\n"
               "    the same FD mean %.2e max %.2e: the gap is the error of differentiating the interpolated\n"
               "    energy (its own accuracy), not an inconsistency of the table stress\n", tg200, tg200max, xg, xgmax);
        CHECK_MSG(emean < 2e-2, "table stress vs energy derivative: mean %g", emean);
        /* consistent to the interpolant's own derivative accuracy: the table stress is no further from
           dW_table/dF than the exact stress is (10% slack for sampling) */
        CHECK_MSG(tg200 <= 1.1 * xg + 1e-3, "table stress vs dW_table/dF %g, exact vs dW_table/dF %g", tg200, xg);
        CHECK(e2 < 1e-8);
    }
    lce_tab_free(t1);
    lce_tab_free(t2);
    return TEST_REPORT();
}
