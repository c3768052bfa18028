/* Validation of the smooth evaluator (lce.h section 7.6) against exact re-minimisation, the paper's
   checks and the cubic route (make validate). Usage:
     build/validate_smooth [TABLE.lcet [SMOOTH.lces [R1TABLE.lcet]]]
   defaults data/r2_ls2_a0.05.lcet, data/r2_ls2_a0.05.lces, build/r1_ls2_a0.05.lcet (the
   order-1 table validate_relax builds; skipped if absent). About a minute.
   [1] energy and stress at 1000 held-out F against exact re-minimisation (the cubic route beside)
   [2] rank-one convexity, 20000 random (F, a, m, f); W_R2 <= W_NI (and <= W_R1) at 20000 F
   [3] stripe domains (validate_relax [4]): energies and the plateau stress from the smooth stress
   [4] P(I), frame independence at I; stress = dW/dF at 2000 random F; continuity scans
   [3b] the soft valley (the fit's kind-2 samples, another seed): energy and stress against the
       full exact search, the cubic route beside */
#define LCE_IMPLEMENTATION
#include "lce.h"
#include "harness.h"

static void random_iso(double F[9], lce_rng_t *r, double l3max)
{
    double R1[9], R2[9], D[9] = {0, 0, 0, 0, 0, 0, 0, 0, 0}, T[9], L3, L1;
    L3 = 1 + (l3max - 1) * lce_rng_uniform(r);
    L1 = lce_inv_l1_from_t(lce_rng_uniform(r), L3);
    D[0] = L1; D[4] = 1 / (L1 * L3); D[8] = L3;
    lce_m3_rot_random(R1, r);
    lce_m3_rot_random(R2, r);
    lce_m3_mul(T, R1, D);
    lce_m3_mul(F, T, R2);
}
static void random_F(double F[9], lce_rng_t *r)
{
    int i;
    if (lce_rng_uniform(r) < 0.1) {
        for (i = 0; i < 9; i++) F[i] = (i % 4 == 0) + 1e-3 * (2 * lce_rng_uniform(r) - 1) / 3;
    } else {
        double R1[9], R2[9], D[9] = {0, 0, 0, 0, 0, 0, 0, 0, 0}, T[9];
        for (i = 0; i < 3; i++) D[4 * i] = 0.6 + lce_rng_uniform(r);
        lce_m3_rot_random(R1, r);
        lce_m3_rot_random(R2, r);
        lce_m3_mul(T, R1, D);
        lce_m3_mul(F, T, R2);
    }
}
static int cmp_d(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}
static void dev(double D[9], const double P[9], const double F[9])
{
    double Fi[9], pf = lce_m3_ddot(P, F) / 3;
    int i;
    lce_m3_inv(Fi, F);
    for (i = 0; i < 9; i++) D[i] = P[i] - pf * Fi[3 * (i % 3) + i / 3];
}
/* |dev(P - Px)| / |Px| (Frobenius) */
static double dev_err(const double P[9], const double Px[9], const double F[9])
{
    double D[9], Dx[9], d = 0, nx = 0;
    int i;
    dev(D, P, F); dev(Dx, Px, F);
    for (i = 0; i < 9; i++) {
        d += (D[i] - Dx[i]) * (D[i] - Dx[i]);
        nx += Px[i] * Px[i];
    }
    return sqrt(d / nx);
}

/* ---- stripe domains (as validate_relax [4]) ---- */
typedef struct stripe { double lam, ls, alpha; const lce_table_t *t; const lce_tab_smooth_t *s; int mode; } stripe;
static void stripe_F(double F[9], double lam, double lzz, double s, double ls)
{
    double D[9] = {0, 0, 0, 0, 0, 0, 0, 0, 0}, Ls[9], y[3] = {0, 1, 0};
    D[0] = lam; D[4] = 1 / (lam * lzz); D[8] = lzz; D[1] = s;
    lce_m3_spont(Ls, y, ls);
    lce_m3_mul(F, D, Ls);
}
static double stripe_obj(void *c, const double *x, double *g)
{
    stripe *S = (stripe *)c;
    double F[9], P[9], y[3] = {0, 1, 0}, W, dF[9], Fp[9], h = 1e-7;
    stripe_F(F, S->lam, x[0], x[1], S->ls);
    W = lce_ni_eval(1, S->ls, S->alpha, y, F, g ? P : NULL, NULL);
    if (g) {
        int i;
        stripe_F(Fp, S->lam, x[0] + h, x[1], S->ls);
        for (i = 0; i < 9; i++) dF[i] = (Fp[i] - F[i]) / h;
        stripe_F(Fp, S->lam, x[0] - h, x[1], S->ls);
        for (i = 0; i < 9; i++) dF[i] = (dF[i] * h + (F[i] - Fp[i])) / (2 * h);
        g[0] = lce_m3_ddot(P, dF);
        stripe_F(Fp, S->lam, x[0], x[1] + 1, S->ls);
        for (i = 0; i < 9; i++) dF[i] = Fp[i] - F[i];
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
/* mode 0: cubic table, 2: smooth; W at (lam, lzz), and the stress dW/dlam along the path */
static double stripe_W(const stripe *S, double lzz, double *sig)
{
    double F[9], W, P[9], y[3] = {0, 1, 0}, Ls[9], E[9] = {0, 0, 0, 0, 0, 0, 0, 0, 0}, dF[9];
    stripe_F(F, S->lam, lzz, 0, S->ls);
    if (S->mode == 0) lce_tab_eval(S->t, y, F, &W, P, NULL);
    else lce_tab_smooth_eval(S->s, y, F, &W, P);
    if (sig) { /* dF/dlam = diag(1, -1/(lam^2 lzz), 0) Ls */
        E[0] = 1; E[4] = -1 / (S->lam * S->lam * lzz);
        lce_m3_spont(Ls, y, S->ls);
        lce_m3_mul(dF, E, Ls);
        *sig = lce_m3_ddot(P, dF);
    }
    return W;
}
static double stripe_min(const lce_table_t *t, const lce_tab_smooth_t *s, double lam, int mode, double lzz0, double *sig)
{
    stripe S;
    double a = lzz0 * 0.8, b = lzz0 * 1.25, gr = 0.5 * (sqrt(5.0) - 1), c, d, fc, fd;
    int k;
    S.lam = lam; S.ls = 2; S.alpha = 0.05; S.t = t; S.s = s; S.mode = mode;
    c = b - gr * (b - a); d = a + gr * (b - a);
    fc = stripe_W(&S, c, NULL); fd = stripe_W(&S, d, NULL);
    for (k = 0; k < 60; k++) {
        if (fc < fd) { b = d; d = c; fd = fc; c = b - gr * (b - a); fc = stripe_W(&S, c, NULL); }
        else { a = c; c = d; fc = fd; d = a + gr * (b - a); fd = stripe_W(&S, d, NULL); }
    }
    return stripe_W(&S, fc < fd ? c : d, sig);
}

int main(int argc, char **argv)
{
    const char *tp = argc > 1 ? argv[1] : "data/r2_ls2_a0.05.lcet";
    const char *sp = argc > 2 ? argv[2] : "data/r2_ls2_a0.05.lces";
    const char *p1 = argc > 3 ? argv[3] : "build/r1_ls2_a0.05.lcet";
    lce_table_t *t = NULL, *t1 = NULL;
    lce_tab_smooth_t *s = NULL;
    char err[512];
    lce_rng_t rng;
    int k, i;
    double x0[3] = {1, 0, 0};
    if (lce_tab_load(&t, tp, err, sizeof err) != LCE_OK || lce_tab_smooth_load(&s, sp, t, err, sizeof err) != LCE_OK) {
        printf("%s\n", err);
        CHECK(0);
        return TEST_REPORT();
    }
    if (lce_tab_load(&t1, p1, err, sizeof err) != LCE_OK) t1 = NULL;
    /* the comparison routes are the cubic interpolation of the tables: pin it (a .lces beside a
       table is otherwise its default evaluation, and "cubic" would be the smooth route again) */
    lce_tab_set_interp(t, LCE_TAB_CUBIC);
    if (t1) lce_tab_set_interp(t1, LCE_TAB_CUBIC);

    /* [1] held-out accuracy */
    {
        enum { N = 1000 };
        double sm = 0, sx = 0, cm = 0, cx = 0, pm = 0, px = 0, pcm = 0, pcx = 0, wh[4] = {0, 0, 0, 0}, whW[4] = {0, 0, 0, 0};
        lce_rng_seed(&rng, 99991);
        for (k = 0; k < N; k++) {
            double F[9], Wx, Px[9], W, P[9], Wc, Pc[9], e, d, dc, L[3];
            random_iso(F, &rng, 3.95);
            lce_tab_exact(t, NULL, F, NULL, &Wx, Px, NULL, NULL);
            lce_tab_smooth_eval(s, NULL, F, &W, P);
            lce_tab_eval(t, NULL, F, &Wc, Pc, NULL);
            e = fabs(W - Wx) / Wx; sm += e / N;
            if (e > sx) { sx = e; lce_inv_decompose(F, NULL, whW, L, NULL, NULL); }
            e = fabs(Wc - Wx) / Wx; cm += e / N; if (e > cx) cx = e;
            d = dev_err(P, Px, F); dc = dev_err(Pc, Px, F);
            pm += d / N; pcm += dc / N;
            if (d > px) { px = d; lce_inv_decompose(F, NULL, wh, L, NULL, NULL); }
            if (dc > pcx) pcx = dc;
        }
        printf("[1] %d held-out F (L3 <= 3.95) against exact re-minimisation:\n"
               "    energy |W - Wx|/Wx: smooth mean %.2e max %.2e (at t %.3f L3 %.3f theta %.3f phi %.3f); cubic mean %.2e max %.2e\n"
               "    stress |dev(P - Px)|/|Px|: smooth mean %.2e max %.2e (at t %.3f L3 %.3f theta %.3f phi %.3f); cubic mean %.2e max %.2e\n",
               N, sm, sx, whW[0], whW[1], whW[2], whW[3], cm, cx, pm, px, wh[0], wh[1], wh[2], wh[3], pcm, pcx);
        CHECK_MSG(sm <= 2.63e-4 && sx <= 2.73e-3 * 1.1, "energy error mean %g max %g", sm, sx);
        CHECK_MSG(pm <= 5e-3, "stress error mean %g", pm);
    }

    /* [2] rank-one convexity; W <= W_NI (<= W_R1) */
    {
        double worst = 0, wrel = 0, wF = 0, winv[4] = {0, 0, 0, 0}, oni = 0, or1 = 0;
        int n = 20000;
        lce_rng_seed(&rng, 2024);
        for (k = 0; k < n; k++) {
            double F[9], Fi[9], m[3], a[3], c[3], F1[9], F2[9], W, W1, W2, f, amp, d, L[3];
            int j;
            random_iso(F, &rng, 3.2);
            for (j = 0; j < 3; j++) { m[j] = lce_rng_normal(&rng); a[j] = lce_rng_normal(&rng); }
            lce_v3_normalize(m);
            lce_m3_inv(Fi, F);
            lce_m3_mtv(c, Fi, m);
            d = lce_v3_dot(a, c) / lce_v3_dot(c, c);
            for (j = 0; j < 3; j++) a[j] -= d * c[j];
            lce_v3_normalize(a);
            amp = 0.4 * lce_rng_uniform(&rng);
            f = lce_rng_uniform(&rng);
            for (j = 0; j < 9; j++) {
                F1[j] = F[j] + (1 - f) * amp * a[j / 3] * m[j % 3];
                F2[j] = F[j] - f * amp * a[j / 3] * m[j % 3];
            }
            lce_tab_smooth_eval(s, NULL, F, &W, NULL);
            lce_tab_smooth_eval(s, NULL, F1, &W1, NULL);
            lce_tab_smooth_eval(s, NULL, F2, &W2, NULL);
            d = W - (f * W1 + (1 - f) * W2);
            if (d > worst) { worst = d; wF = W; lce_inv_decompose(F, NULL, winv, L, NULL, NULL); }
            if (d / W > wrel) wrel = d / W;
            d = (W - lce_ni_eval(1, 2, 0.05, x0, F, NULL, NULL)) / W;
            if (d > oni) oni = d;
            if (t1) {
                double Wr1;
                lce_tab_eval(t1, NULL, F, &Wr1, NULL, NULL);
                if ((W - Wr1) / W > or1) or1 = (W - Wr1) / W;
            }
        }
        printf("[2] rank-one convexity, %d random (F, a, m, f), |a| <= 0.4: worst violation %.3e (W = %.4f, at t %.2f"
               " L3 %.2f theta %.2f phi %.2f), worst relative %.2e (cubic route: 8.9e-4, bound 3e-3)\n"
               "    largest (W_R2 - W_NI)/W_R2 %.2e; (W_R2 - W_R1(cubic table))/W_R2 %s%.2e\n",
               n, worst, wF, winv[0], winv[1], winv[2], winv[3], wrel, oni, t1 ? "" : "(no R1 table) ", or1);
        CHECK_MSG(wrel < 3e-3, "rank-one convexity violated by %g relative", wrel);
        /* W_NI bound to the interpolation accuracy (the held-out max error) */
        CHECK_MSG(oni < 2.73e-3, "W above W_NI by %g relative", oni);
        if (t1) CHECK_MSG(or1 < 2.73e-3, "W_R2 above W_R1 by %g relative", or1);
    }

    /* [3] stripe domains */
    {
        static const double lams[] = {1.0, 1.005, 1.01, 1.015, 1.02, 1.03, 1.05, 1.1, 1.2, 1.3, 1.4, 1.5, 1.6,
                                      1.7, 1.8, 1.9, 2.0, 2.1, 2.2, 2.3, 2.4, 2.5, 2.6, 2.7, 2.8, 2.9, 3.0, 3.1, 3.2};
        int q, nq = (int)(sizeof lams / sizeof lams[0]);
        double es = 0, ec = 0, dsc = 0, dsa = 0, dca = 0, h = 1e-3, pl_s_lo = HUGE_VAL, pl_s_hi = -HUGE_VAL;
        double pl_c_lo = HUGE_VAL, pl_c_hi = -HUGE_VAL, in_s = 0, in_c = 0;
        printf("[3] stripe domains (n0 = y), energies - 3/2 and stresses dW/dlambda (from each route's P):\n"
               "    lambda   analytic      cubic         smooth        stress: analytic  cubic     smooth\n");
        for (q = 0; q < nq; q++) {
            double lzz, lam = lams[q], Wa = stripe_analytic(lam, 2, 0.05, &lzz), Wc, Ws, ss, sa, sc;
            Wc = stripe_min(t, s, lam, 0, lzz, &sc);
            Ws = stripe_min(t, s, lam, 2, lzz, &ss);
            sa = (stripe_analytic(lam + h, 2, 0.05, NULL) - stripe_analytic(lam - h, 2, 0.05, NULL)) / (2 * h);
            printf("    %.3f   %.8f    %.8f    %.8f    %.5f           %.5f   %.5f\n", lam, Wa - 1.5, Wc - 1.5, Ws - 1.5, sa, sc, ss);
            if (fabs(Ws - Wa) / Wa > es) es = fabs(Ws - Wa) / Wa;
            if (fabs(Wc - Wa) / Wa > ec) ec = fabs(Wc - Wa) / Wa;
            if (fabs(Ws - Wc) > dsc) dsc = fabs(Ws - Wc);
            if (lam >= 1.02 && lam <= 2.9) {
                if (fabs(ss - sa) > dsa) dsa = fabs(ss - sa);
                if (fabs(sc - sa) > dca) dca = fabs(sc - sa);
                if (sc < pl_c_lo) pl_c_lo = sc;
                if (sc > pl_c_hi) pl_c_hi = sc;
                if (ss < pl_s_lo) pl_s_lo = ss;
                if (ss > pl_s_hi) pl_s_hi = ss;
            }
            if (lam >= 1.05 && lam <= 2.8) { /* inside the plateau, away from its kinks */
                if (fabs(ss - sa) > in_s) in_s = fabs(ss - sa);
                if (fabs(sc - sa) > in_c) in_c = fabs(sc - sa);
            }
        }
        printf("    max relative energy error vs analytic: smooth %.2e, cubic %.2e; max |W_smooth - W_cubic| %.2e\n"
               "    plateau lambda in [1.02, 2.9]: stress smooth %.5f .. %.5f, max |dev| %.2e; cubic %.5f .. %.5f, max |dev| %.2e"
               " (analytic 0.05782 .. 0.17118)\n"
               "    inside the plateau (lambda 1.05 .. 2.8): max |dev| smooth %.2e, cubic %.2e\n",
               es, ec, dsc, pl_s_lo, pl_s_hi, dsa, pl_c_lo, pl_c_hi, dca, in_s, in_c);
        CHECK_MSG(es < 1e-2, "stripe energy (smooth) off by %g", es);
        CHECK_MSG(es <= ec * 1.05, "stripe energies less accurate than the cubic's: %g vs %g", es, ec);
        CHECK_MSG(dsa <= dca * 1.05, "plateau stress less accurate than the cubic's: %g vs %g", dsa, dca);
    }

    /* [3b] the soft valley: held-out samples of the fit's kind 2 (another seed), full search */
    {
        enum { N = 2000 };
        static double buf[19 * N];
        double sm = 0, sx = 0, cm = 0, cx = 0, pm = 0, px = 0, pcm = 0, pcx = 0;
        int n = 0;
        lce_tab_smooth_samples(buf, N, t, 31337, 3.95, 2, 0);
        for (k = 0; k < N; k++) {
            double *F = buf + 19 * k, Wx = buf[19 * k + 9], *Px = buf + 19 * k + 10, W, P[9], Wc, Pc[9], e;
            double d, dc;
            if (!(Wx < HUGE_VAL)) continue;
            lce_tab_smooth_eval(s, NULL, F, &W, P);
            lce_tab_eval(t, NULL, F, &Wc, Pc, NULL);
            e = fabs(W - Wx) / Wx; sm += e; if (e > sx) sx = e;
            e = fabs(Wc - Wx) / Wx; cm += e; if (e > cx) cx = e;
            d = dev_err(P, Px, F); dc = dev_err(Pc, Px, F);
            pm += d; pcm += dc;
            if (d > px) px = d;
            if (dc > pcx) pcx = dc;
            n++;
        }
        sm /= n; cm /= n; pm /= n; pcm /= n;
        printf("[3b] soft valley (the ground state stretched across n0, perturbed), %d held-out F:\n"
               "    energy: smooth mean %.2e max %.2e; cubic mean %.2e max %.2e\n"
               "    stress |dev(P - Px)|/|Px|: smooth mean %.2e max %.2e; cubic mean %.2e max %.2e\n",
               n, sm, sx, cm, cx, pm, px, pcm, pcx);
        CHECK(n > N / 2);
        CHECK_MSG(sm <= cm && pm <= pcm, "soft valley: smooth less accurate than cubic (%g, %g vs %g, %g)", sm, pm, cm, pcm);
    }

    /* [4] P(I); stress = dW/dF; continuity scans against the cubic route */
    {
        double I[9], W, PI[9], Wt, PIt[9], e2 = 0, dPI = 0;
        enum { N = 2000 };
        static double e[N];
        lce_material_t m = lce_material_default(LCE_LAW_R2);
        lce_m3_identity(I);
        lce_tab_smooth_eval(s, NULL, I, &W, PI);
        lce_tab_eval(t, NULL, I, &Wt, PIt, NULL);
        lce_rng_seed(&rng, 5);
        for (k = 0; k < 50; k++) {
            double R[9], F[9], P[9];
            lce_m3_rot_random(R, &rng);
            for (i = 0; i < 9; i++) F[i] = I[i] + 1e-12 * R[i];
            lce_tab_smooth_eval(s, NULL, F, &W, P);
            for (i = 0; i < 9; i++) if (fabs(P[i] - PI[i]) > e2) e2 = fabs(P[i] - PI[i]);
        }
        for (i = 0; i < 9; i++) if (fabs(PI[i] - PIt[i]) > dPI) dPI = fabs(PI[i] - PIt[i]);
        printf("[4] P(I) = diag(%.6f, %.6f, %.6f), table diag(%.6f, %.6f, %.6f): max difference %.1e;"
               " over 50 frames of I + 1e-12 R: %.1e\n", PI[0], PI[4], PI[8], PIt[0], PIt[4], PIt[8], dPI, e2);
        CHECK(dPI < 1e-4);
        CHECK(e2 < 1e-10);
        m.bulk = 100;
        lce_tab_smooth_material(&m, s, NULL);
        lce_rng_seed(&rng, 6);
        for (k = 0; k < N; k++) {
            double F[9], P[9], em = 0, hh = 1e-6;
            random_F(F, &rng);
            lce_law_pk1(&m, F, &W, P, NULL);
            for (i = 0; i < 9; i++) {
                double Fp[9], Fm[9], Wp, Wm;
                memcpy(Fp, F, sizeof Fp); memcpy(Fm, F, sizeof Fm);
                Fp[i] += hh; Fm[i] -= hh;
                lce_law_energy(&m, Fp, &Wp);
                lce_law_energy(&m, Fm, &Wm);
                if (fabs((Wp - Wm) / (2 * hh) - P[i]) > em) em = fabs((Wp - Wm) / (2 * hh) - P[i]);
            }
            e[k] = em / lce_m3_norm(P);
        }
        qsort(e, N, sizeof e[0], cmp_d);
        printf("    stress vs central differences of lce_law_pk1 energies (bulk 100), %d F: median %.2e 95th %.2e max %.2e\n",
               N, e[N / 2], e[(95 * N) / 100], e[N - 1]);
        CHECK(e[N / 2] <= 1e-6 && e[(95 * N) / 100] <= 1e-4);
        /* continuity: largest |P(F') - P(F)| over F' = F + eps R (random R) at F on the singular
           sets of (t, L3, theta, phi), eps = 1e-8 and 1e-10: a continuous P shrinks with eps */
        {
            double js = 0, jc = 0, js2 = 0, jc2 = 0;
            for (k = 0; k < 400; k++) {
                double Fa[9], Fb[9], R[9], Pa[9], Pb[9], Pca[9], Pcb[9], Wd, L3 = 1 + 2.5 * lce_rng_uniform(&rng), L1;
                int kind = k % 4;
                L1 = kind == 0 ? 1 / (L3 * L3) : kind == 1 ? 1 / sqrt(L3) : lce_inv_l1_from_t(lce_rng_uniform(&rng), L3);
                lce_inv_test_deformation(Fa, L1, L3, kind == 2 ? 0.5 * LCE__PI : 1.5 * lce_rng_uniform(&rng),
                                         kind == 3 ? 0.0 : 1.5 * lce_rng_uniform(&rng));
                lce_m3_rot_random(R, &rng);
                lce_tab_smooth_eval(s, NULL, Fa, &Wd, Pa);
                lce_tab_eval(t, NULL, Fa, &Wd, Pca, NULL);
                for (i = 0; i < 9; i++) Fb[i] = Fa[i] + 1e-8 * R[i];
                lce_tab_smooth_eval(s, NULL, Fb, &Wd, Pb);
                lce_tab_eval(t, NULL, Fb, &Wd, Pcb, NULL);
                for (i = 0; i < 9; i++) {
                    if (fabs(Pa[i] - Pb[i]) > js) js = fabs(Pa[i] - Pb[i]);
                    if (fabs(Pca[i] - Pcb[i]) > jc) jc = fabs(Pca[i] - Pcb[i]);
                }
                for (i = 0; i < 9; i++) Fb[i] = Fa[i] + 1e-10 * R[i];
                lce_tab_smooth_eval(s, NULL, Fb, &Wd, Pb);
                lce_tab_eval(t, NULL, Fb, &Wd, Pcb, NULL);
                for (i = 0; i < 9; i++) {
                    if (fabs(Pa[i] - Pb[i]) > js2) js2 = fabs(Pa[i] - Pb[i]);
                    if (fabs(Pca[i] - Pcb[i]) > jc2) jc2 = fabs(Pca[i] - Pcb[i]);
                }
            }
            printf("    continuity at 400 F on the singular sets (t = 0, 1; theta = pi/2; phi = 0): largest |dP|"
                   " for steps 1e-8 / 1e-10: smooth %.1e / %.1e, cubic %.1e / %.1e\n", js, js2, jc, jc2);
            CHECK(js < 1e-5 && js2 < 2e-2 * js + 1e-12);
        }
    }
    lce_tab_smooth_free(s);
    lce_tab_free(t);
    lce_tab_free(t1);
    return TEST_REPORT();
}
