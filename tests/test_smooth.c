/* Tests of the smooth evaluation of the relaxed tables (lce.h section 7.6): the contract, not the fit.
   Needs data/r2_ls2_a0.05.lcet and its fit data/r2_ls2_a0.05.lces (bin/lce-smooth).
   1. stress = dW/dF (central differences, through lce_law_pk1 with the bulk wrapper)
   2. continuity across the coordinates' singular sets and the table's edges
   3. objectivity, material symmetry, other n0
   4. accuracy at held-out points against exact re-minimisation (a small sample; the full
      numbers are in bench_smooth / validate_smooth), P(I), W <= W_NI
   5. file round trip and corruption, out-of-range counting, the material plug-in, the FEM */
#define LCE_IMPLEMENTATION
#include "lce.h"
#include "harness.h"

static const char *TABLE = "data/r2_ls2_a0.05.lcet", *SMOOTH = "data/r2_ls2_a0.05.lces";

/* random F for the derivative checks: 10% within 1e-3 of I, else stretches in [0.6, 1.6] with
   random frames on both sides (det F != 1: the bulk wrapper is exercised) */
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

static int cmp_d(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

/* max_ij |P_ij(Fa) - P_ij(Fb)| and |W(Fa) - W(Fb)| */
static void jump(const lce_tab_smooth_t *s, const double n0[3], const double Fa[9], const double Fb[9],
                 double *dW, double *dP)
{
    double Wa, Wb, Pa[9], Pb[9];
    int i;
    lce_tab_smooth_eval(s, n0, Fa, &Wa, Pa);
    lce_tab_smooth_eval(s, n0, Fb, &Wb, Pb);
    *dW = fabs(Wa - Wb);
    *dP = 0;
    for (i = 0; i < 9; i++) if (fabs(Pa[i] - Pb[i]) > *dP) *dP = fabs(Pa[i] - Pb[i]);
}

int main(void)
{
    lce_table_t *t = NULL;
    lce_tab_smooth_t *s = NULL;
    char err[512];
    lce_rng_t rng;
    int i, k;
    if (lce_tab_load(&t, TABLE, err, sizeof err) != LCE_OK) {
        fprintf(stderr, "%s\n", err);
        CHECK(0);
        return TEST_REPORT();
    }
    if (lce_tab_smooth_load(&s, SMOOTH, t, err, sizeof err) != LCE_OK) {
        fprintf(stderr, "%s (build it with: bin/lce-smooth %s -o %s)\n", err, TABLE, SMOOTH);
        CHECK(0);
        lce_tab_free(t);
        return TEST_REPORT();
    }

    /* 1. stress = dW/dF through the law with the bulk wrapper: central differences, h = 1e-6
       (truncation ~h^2 |W'''| ~ 1e-12, round-off ~1e-16 |W| / h ~ 1e-9 relative): the issue's
       bounds are 1e-6 median and 1e-4 at the 95th percentile of max_ij |FD - P| / |P| */
    {
        lce_material_t m = lce_material_default(LCE_LAW_R2);
        enum { N = 300 };
        double e[N];
        m.bulk = 10;
        CHECK(lce_tab_smooth_material(&m, s, NULL) == LCE_OK);
        lce_rng_seed(&rng, 11);
        for (k = 0; k < N; k++) {
            double F[9], W, P[9], nrm, em = 0, h = 1e-6;
            random_F(F, &rng);
            CHECK(lce_law_pk1(&m, F, &W, P, NULL) == LCE_OK);
            nrm = lce_m3_norm(P);
            for (i = 0; i < 9; i++) {
                double Fp[9], Fm[9], Wp, Wm;
                memcpy(Fp, F, sizeof Fp); memcpy(Fm, F, sizeof Fm);
                Fp[i] += h; Fm[i] -= h;
                lce_law_energy(&m, Fp, &Wp);
                lce_law_energy(&m, Fm, &Wm);
                if (fabs((Wp - Wm) / (2 * h) - P[i]) > em) em = fabs((Wp - Wm) / (2 * h) - P[i]);
            }
            e[k] = em / nrm;
        }
        qsort(e, N, sizeof e[0], cmp_d);
        printf("stress vs central differences of the energy (bulk 10): median %.2e, 95th %.2e, max %.2e\n",
               e[N / 2], e[(95 * N) / 100], e[N - 1]);
        CHECK_MSG(e[N / 2] <= 1e-6, "median %g", e[N / 2]);
        CHECK_MSG(e[(95 * N) / 100] <= 1e-4, "95th percentile %g", e[(95 * N) / 100]);
    }

    /* 2. continuity: W and P at F and at F moved by 1e-9 across each singular set of the old
       coordinates change by O(1e-9) (Lipschitz constants of W, P are O(10) here: bound 1e-7) */
    {
        double worstW = 0, worstP = 0, dW, dP;
        double ths[3] = {0.0, 0.5 * LCE__PI, 0.7}, phs[3] = {0.0, 0.5 * LCE__PI, 0.3};
        int a, b, q;
        lce_rng_seed(&rng, 12);
        for (q = 0; q < 20; q++) {
            double R1[9], R2[9], D[9] = {0, 0, 0, 0, 0, 0, 0, 0, 0}, Fa[9], Fb[9], T[9], L = 1 + lce_rng_uniform(&rng);
            lce_m3_rot_random(R1, &rng);
            lce_m3_rot_random(R2, &rng);
            /* equal stretches L2 = L3, then L1 = L2 */
            for (b = 0; b < 2; b++) {
                D[0] = b ? L : 1 / (L * L); D[4] = L; D[8] = b ? 1 / (L * L) : L;
                lce_m3_mul(T, R1, D); lce_m3_mul(Fa, T, R2);
                D[b ? 8 : 4] *= 1 + 1e-9;
                lce_m3_mul(T, R1, D); lce_m3_mul(Fb, T, R2);
                jump(s, NULL, Fa, Fb, &dW, &dP);
                if (dW > worstW) worstW = dW;
                if (dP > worstP) worstP = dP;
            }
            /* F = I */
            for (i = 0; i < 9; i++) { Fa[i] = i % 4 == 0; Fb[i] = Fa[i] + 1e-9 * R1[i]; }
            jump(s, NULL, Fa, Fb, &dW, &dP);
            if (dW > worstW) worstW = dW;
            if (dP > worstP) worstP = dP;
        }
        /* theta, phi = 0, pi/2 on the SI test deformation */
        for (a = 0; a < 3; a++)
            for (b = 0; b < 3; b++) {
                double Fa[9], Fb[9], L3 = 2.3, L1 = lce_inv_l1_from_t(0.4, L3);
                lce_inv_test_deformation(Fa, L1, L3, ths[a], phs[b]);
                lce_inv_test_deformation(Fb, L1, L3, ths[a] + (a < 2 ? (a ? -1e-9 : 1e-9) : 0), phs[b] + (b < 2 ? (b ? -1e-9 : 1e-9) : 0));
                jump(s, NULL, Fa, Fb, &dW, &dP);
                if (dW > worstW) worstW = dW;
                if (dP > worstP) worstP = dP;
            }
        /* the table's edge L3 = l3_max (policy: the spline's continuation) */
        {
            double Fa[9], Fb[9], L1 = lce_inv_l1_from_t(0.5, 4.0);
            lce_inv_test_deformation(Fa, L1, 4.0 * (1 - 1e-9), 0.3, 0.4);
            lce_inv_test_deformation(Fb, L1, 4.0 * (1 + 1e-9), 0.3, 0.4);
            jump(s, NULL, Fa, Fb, &dW, &dP);
            if (dW > worstW) worstW = dW;
            if (dP > worstP) worstP = dP;
        }
        printf("continuity across equal stretches, theta/phi = 0, pi/2, F = I, L3 = l3_max (steps 1e-9): "
               "|dW| %.1e, |dP| %.1e\n", worstW, worstP);
        CHECK_MSG(worstW < 1e-7 && worstP < 1e-7, "jumps %g %g", worstW, worstP);
    }

    /* 3. objectivity W(QF) = W(F), P(QF) = Q P(F); symmetry W(F Q0) = W(F) for Q0 n0 = +-n0;
       another n0 through F Q (Q x = n0). Round-off: 1e-12 */
    {
        double eo = 0, es = 0, en = 0;
        lce_rng_seed(&rng, 13);
        for (k = 0; k < 50; k++) {
            double F[9], Q[9], QF[9], W, P[9], W2, P2[9], QP[9], ax[3] = {1, 0, 0}, Q0[9], FQ[9];
            double n0[3], R[9], x0[3] = {1, 0, 0}, FR[9];
            random_iso(F, &rng, 3.5);
            lce_m3_rot_random(Q, &rng);
            lce_m3_mul(QF, Q, F);
            lce_tab_smooth_eval(s, NULL, F, &W, P);
            lce_tab_smooth_eval(s, NULL, QF, &W2, P2);
            lce_m3_mul(QP, Q, P);
            for (i = 0; i < 9; i++) if (fabs(QP[i] - P2[i]) > eo) eo = fabs(QP[i] - P2[i]);
            if (fabs(W - W2) > eo) eo = fabs(W - W2);
            lce_m3_rot_axis(Q0, ax, 6.283 * lce_rng_uniform(&rng));
            lce_m3_mul(FQ, F, Q0);
            lce_tab_smooth_eval(s, NULL, FQ, &W2, NULL);
            if (fabs(W - W2) > es) es = fabs(W - W2);
            /* n0 = R x: W_n0(F R^T) = W_x(F) */
            lce_m3_rot_random(R, &rng);
            lce_m3_mv(n0, R, x0);
            lce_m3_mul_nt(FR, F, R);
            lce_tab_smooth_eval(s, n0, FR, &W2, NULL);
            if (fabs(W - W2) > en) en = fabs(W - W2);
        }
        CHECK_MSG(eo < 1e-11, "objectivity %g", eo);
        CHECK_MSG(es < 1e-11, "symmetry about n0 %g", es);
        CHECK_MSG(en < 1e-11, "other n0 %g", en);
    }

    /* 4. accuracy: 40 held-out points against exact re-minimisation (the bound is the cubic
       route's, measured on 300 points in bench_smooth: mean 2.6e-4, max 2.7e-3; on 40 points the
       mean gets a 2x slack); P(I) against the table's (1e-4, the bound); W <= W_NI */
    {
        double em = 0, ex = 0, W, Wx, PI[9], PIt[9], I[9], dPI = 0, over = 0;
        int n = 40;
        lce_rng_seed(&rng, 14);
        for (k = 0; k < n; k++) {
            double F[9], e, x0[3] = {1, 0, 0};
            random_iso(F, &rng, 3.9);
            lce_tab_smooth_eval(s, NULL, F, &W, NULL);
            lce_tab_exact(t, NULL, F, NULL, &Wx, NULL, NULL, NULL);
            e = fabs(W - Wx) / Wx;
            em += e / n;
            if (e > ex) ex = e;
            e = (W - lce_ni_eval(1, 2, 0.05, x0, F, NULL, NULL)) / W;
            if (e > over) over = e;
        }
        printf("held-out (%d points): energy error mean %.2e max %.2e; largest (W - W_NI) / W %.2e\n", n, em, ex, over);
        CHECK_MSG(em < 5e-4 && ex < 2.7e-3, "held-out energy error mean %g max %g", em, ex);
        /* where W_R2 = W_NI (no microstructure) the fit error can put W above W_NI: the bound is
           the interpolation accuracy (2.7e-3 relative, as for the cubic route) */
        CHECK_MSG(over < 2.7e-3, "W above W_NI by %g relative", over);
        lce_m3_identity(I);
        lce_tab_smooth_eval(s, NULL, I, &W, PI);
        lce_tab_eval(t, NULL, I, &Wx, PIt, NULL);
        for (i = 0; i < 9; i++) if (fabs(PI[i] - PIt[i]) > dPI) dPI = fabs(PI[i] - PIt[i]);
        printf("P(I) = diag(%.6f, %.6f, %.6f) (table %.6f, %.6f, %.6f), W(I) = %.7f (table %.7f)\n",
               PI[0], PI[4], PI[8], PIt[0], PIt[4], PIt[8], W, Wx);
        CHECK_MSG(dPI < 1e-4, "P(I) differs from the table's by %g", dPI);
        CHECK_NEAR(W, Wx, 0, 1e-4);
        CHECK_NEAR(PI[4], PI[8], 0, 1e-12); /* transversely isotropic about x */
        CHECK_NEAR(PI[1], 0, 0, 1e-12);
    }

    /* 5a. file round trip, corruption detected */
    {
        lce_tab_smooth_t *s2 = NULL;
        double F[9], W1, W2;
        FILE *fp;
        long sz;
        unsigned char b;
        lce_rng_seed(&rng, 15);
        random_iso(F, &rng, 3);
        CHECK(lce_tab_smooth_save(s, "build/test_smooth.lces") == LCE_OK);
        CHECK(lce_tab_smooth_load(&s2, "build/test_smooth.lces", t, err, sizeof err) == LCE_OK);
        lce_tab_smooth_eval(s, NULL, F, &W1, NULL);
        if (s2) lce_tab_smooth_eval(s2, NULL, F, &W2, NULL);
        CHECK(s2 && W1 == W2);
        lce_tab_smooth_free(s2);
        fp = fopen("build/test_smooth.lces", "r+b");
        CHECK(fp != NULL);
        if (fp) {
            fseek(fp, 0, SEEK_END); sz = ftell(fp);
            fseek(fp, sz / 2, SEEK_SET); b = (unsigned char)fgetc(fp);
            fseek(fp, sz / 2, SEEK_SET); fputc(b ^ 1, fp);
            fclose(fp);
            s2 = NULL;
            CHECK(lce_tab_smooth_load(&s2, "build/test_smooth.lces", t, err, sizeof err) == LCE_ERR_FORMAT && !s2);
            CHECK(strstr(err, "checksum") != NULL);
        }
        remove("build/test_smooth.lces");
    }
    /* 5a'. the soft-valley samples (kind 2 of the fit's data): isochoric; unperturbed ones (k & 2)
       are R D Ls with n0 = x an eigenvector of C, eigenvalue (ls / (lambda l))^2, the other two
       (lambda^2, l^2) / ls; lambda in the stated thirds; W the exact re-minimisation's (to the
       sampler's 3e-4); kind 3 refused */
    {
        enum { NS = 60 };
        double buf[19 * NS], x0[3] = {1, 0, 0}, ls = 2, pe = pow(2.0, 1.5);
        long k;
        CHECK(lce_tab_smooth_samples(buf, NS, t, 11, 3.95, 2, 1) == LCE_OK);
        CHECK(lce_tab_smooth_samples(buf, 1, t, 11, 3.95, 3, 1) == LCE_ERR_ARGS);
        { /* above l3max: skipped (l3max = 1.0001: every isochoric F but I lies above it) */
            double b2[19 * 6];
            int nb = 0;
            CHECK(lce_tab_smooth_samples(b2, 6, t, 11, 1.0001, 2, 1) == LCE_OK);
            for (k = 0; k < 6; k++) nb += !(b2[19 * k + 9] < HUGE_VAL);
            CHECK_MSG(nb == 6, "soft samples above l3max kept: %d of 6 skipped", nb);
        }
        for (k = 0; k < NS; k++) {
            const double *F = buf + 19 * k;
            double C[9], Ft[9], a[3], r, Wx, Px[9];
            lce_m3_transpose(Ft, F);
            lce_m3_mul(C, Ft, F);
            CHECK_NEAR(lce_m3_det(F), 1, 0, 1e-12);
            CHECK(buf[19 * k + 9] < HUGE_VAL);
            CHECK(lce_tab_exact(t, x0, F, NULL, &Wx, Px, NULL, NULL) == LCE_OK);
            CHECK_MSG(fabs(buf[19 * k + 9] - Wx) <= 3e-4 * Wx, "soft sample %ld: W %.12g, the seedless search %.12g", k,
                      buf[19 * k + 9], Wx); /* the sampler's policy: seeded, seedless when 3e-4 above the table */
            if (!(k & 2)) continue;
            lce_m3_mv(a, C, x0);
            r = a[1] * a[1] + a[2] * a[2];
            CHECK_MSG(r < 1e-24 * a[0] * a[0], "soft sample %ld: n0 not an eigenvector of C (%g)", k, r);
            /* eigenvalues of C across n0 (its yz block): lambda^2 / ls and l^2 / ls, one of the two
               assignments with l within e^+-0.2 of lambda^-1/2 and lambda in its third's range */
            {
                double m = 0.5 * (C[4] + C[8]), q = sqrt(0.25 * (C[4] - C[8]) * (C[4] - C[8]) + C[5] * C[5]);
                double e2[2] = {sqrt((m + q) * ls), sqrt((m - q) * ls)}, lo, hi;
                int ok = 0, w;
                if (k % 3 == 0) { lo = 1; hi = 1.12; }
                else if (k % 3 == 1) { lo = 1; hi = 1.15 * pe; }
                else { lo = 0.88 * pe; hi = 1.12 * pe; }
                for (w = 0; w < 2; w++) {
                    double lam = e2[w], l = e2[1 - w], g = log(l) + 0.5 * log(lam);
                    if (lam >= lo - 1e-12 && lam <= hi + 1e-12 && fabs(g) <= 0.2 + 1e-12) ok = 1;
                }
                CHECK_MSG(ok, "soft sample %ld: stretches %g, %g across n0 outside the stated ranges", k, e2[0], e2[1]);
                CHECK_NEAR(a[0] * e2[0] * e2[0] * e2[1] * e2[1], ls * ls, 1e-10, 0);
            }
        }
    }
    /* 5b. out of range: counted; continuation by default, W_NI on request */
    {
        double F[9], W, P[9], x0[3] = {1, 0, 0};
        lce_tab_smooth_reset_out_of_range(s);
        lce_inv_test_deformation(F, lce_inv_l1_from_t(0.5, 4.3), 4.3, 0.2, 0.2);
        CHECK(lce_tab_smooth_eval(s, NULL, F, &W, P) == LCE_OK && W - W == 0);
        CHECK(lce_tab_smooth_out_of_range(s) == 1);
        lce_tab_smooth_set_oor(s, LCE_TAB_OOR_NI, NULL);
        lce_tab_smooth_eval(s, NULL, F, &W, P);
        CHECK_NEAR(W, lce_ni_eval(1, 2, 0.05, x0, F, NULL, NULL), 1e-14, 0);
        CHECK(lce_tab_smooth_out_of_range(s) == 2);
        lce_tab_smooth_set_oor(s, LCE_TAB_OOR_CLAMP, NULL);
        lce_inv_test_deformation(F, lce_inv_l1_from_t(0.5, 3.9), 3.9, 0.2, 0.2);
        lce_tab_smooth_eval(s, NULL, F, &W, P);
        CHECK(lce_tab_smooth_out_of_range(s) == 2);
        CHECK(lce_tab_smooth_eval(s, NULL, F, NULL, NULL) == LCE_OK);
        F[0] = -F[0]; F[1] = -F[1]; F[2] = -F[2];
        CHECK(lce_tab_smooth_eval(s, NULL, F, &W, P) == LCE_ERR_INVERTED);
    }
    /* 5c. the material: mu scaling, n0, director */
    {
        lce_material_t m = lce_material_default(LCE_LAW_R2);
        double F[9], W, P[9], n[3], Ws, Ps[9], y[3] = {0, 1, 0};
        m.mu = 2.5;
        m.n0[0] = 0; m.n0[1] = 1; m.n0[2] = 0;
        CHECK(lce_tab_smooth_material(&m, s, t) == LCE_OK);
        CHECK(m.law == LCE_LAW_R2 && m.lambda_s == 2 && m.alpha == 0.05);
        lce_rng_seed(&rng, 16);
        random_iso(F, &rng, 2.5);
        CHECK(lce_law_pk1(&m, F, &W, P, n) == LCE_OK);
        lce_tab_smooth_eval(s, y, F, &Ws, Ps);
        CHECK_NEAR(W, 2.5 * Ws, 1e-14, 0);
        CHECK_NEAR(P[5], 2.5 * Ps[5], 1e-13, 1e-14);
        CHECK_NEAR(lce_v3_norm(n), 1, 0, 1e-12);
    }
    /* 5c2. lce_law_pk1's one-pass wrapper of the smooth law against the wrapper written out:
       Fb = J^-1/3 F, Wb, Pb = lce_tab_smooth_eval at Fb (mixed with mu/2 |Fb|^2 for f < 1),
       W = Wb + B/2 (J-1)^2, P = J^-1/3 (Pb - (Pb:Fb)/3 Fb^-T) + B (J-1) cof F: agreement to
       round-off (1e-12 relative) for f = 1, 0.5, 0, mu = 2.5, J from 0.5 to 2, near I, and
       out of range under each policy (counted once per evaluation) */
    {
        double fs[3] = {1.0, 0.5, 0.0}, worst = 0, Js[4] = {0.5, 0.97, 1.0 + 1e-9, 2.0};
        int q, jq, cnt_ok = 1, pol;
        lce_rng_seed(&rng, 19);
        for (q = 0; q < 3; q++)
            for (jq = 0; jq < 4; jq++)
                for (k = 0; k < 20; k++) {
                    lce_material_t m = lce_material_default(LCE_LAW_R2);
                    double F[9], Fb[9], W, P[9], Wb, Pb[9], Wn, Wr, Pr[9], cof[9], c, J, pf, sc, e;
                    m.mu = 2.5; m.bulk = 30; m.f = fs[q];
                    m.n0[0] = 0.6; m.n0[1] = 0.8; m.n0[2] = 0;
                    CHECK(lce_tab_smooth_material(&m, s, NULL) == LCE_OK);
                    if (k < 2) lce_inv_test_deformation(Fb, lce_inv_l1_from_t(0.3, k ? 1.0 + 1e-7 : 3.5), k ? 1.0 + 1e-7 : 3.5, 0.4, 0.2);
                    else random_iso(Fb, &rng, 3.5);
                    c = cbrt(Js[jq]);
                    for (i = 0; i < 9; i++) F[i] = c * Fb[i];
                    J = lce_m3_det(F);
                    c = cbrt(J);
                    for (i = 0; i < 9; i++) Fb[i] = F[i] / c;
                    CHECK(lce_law_pk1(&m, F, &W, P, NULL) == LCE_OK);
                    {
                        double n0[3] = {0.6, 0.8, 0};
                        lce_tab_smooth_eval(s, n0, Fb, &Wb, Pb);
                    }
                    Wn = 0.5 * m.mu * lce_m3_ddot(Fb, Fb);
                    Wb = m.f * 2.5 * Wb + (1 - m.f) * Wn;
                    for (i = 0; i < 9; i++) Pb[i] = m.f * 2.5 * Pb[i] + (1 - m.f) * m.mu * Fb[i];
                    Wr = Wb + 0.5 * m.bulk * (J - 1) * (J - 1);
                    lce_m3_cof(cof, F);
                    pf = lce_m3_ddot(Pb, Fb) / 3;
                    for (i = 0; i < 9; i++) Pr[i] = Pb[i] / c + (m.bulk * (J - 1) - pf / (c * c * c)) * cof[i];
                    sc = lce_m3_norm(Pr) + 1;
                    e = fabs(W - Wr) / fabs(Wr);
                    for (i = 0; i < 9; i++) if (fabs(P[i] - Pr[i]) / sc > e) e = fabs(P[i] - Pr[i]) / sc;
                    if (e > worst) worst = e;
                }
        printf("one-pass wrapper of the smooth law against the wrapper written out: worst relative %.2e\n", worst);
        CHECK_MSG(worst < 1e-12, "worst %g", worst);
        /* out of range: the clamp policy in the one pass, NI and exact handed over; one count each */
        for (pol = 0; pol < 2; pol++) {
            lce_material_t m = lce_material_default(LCE_LAW_R2);
            double F[9], W, P[9], Fb[9], c = cbrt(1.01), Wni, x0[3] = {1, 0, 0};
            m.bulk = 30;
            lce_tab_smooth_set_oor(s, pol ? LCE_TAB_OOR_NI : LCE_TAB_OOR_CLAMP, NULL);
            CHECK(lce_tab_smooth_material(&m, s, NULL) == LCE_OK);
            lce_inv_test_deformation(Fb, lce_inv_l1_from_t(0.5, 4.3), 4.3, 0.2, 0.2);
            for (i = 0; i < 9; i++) F[i] = c * Fb[i];
            lce_tab_smooth_reset_out_of_range(s);
            CHECK(lce_law_pk1(&m, F, &W, P, NULL) == LCE_OK && W - W == 0);
            cnt_ok = cnt_ok && lce_tab_smooth_out_of_range(s) == 1;
            Wni = lce_ni_eval(1, 2, 0.05, x0, Fb, NULL, NULL) + 0.5 * m.bulk * (lce_m3_det(F) - 1) * (lce_m3_det(F) - 1);
            if (pol) CHECK_NEAR(W, Wni, 1e-13, 0);
            else CHECK(fabs(W - Wni) > 1e-6);  /* the continuation, not W_NI */
        }
        CHECK_MSG(cnt_ok, "out-of-range count");
        lce_tab_smooth_set_oor(s, LCE_TAB_OOR_CLAMP, NULL);
        lce_tab_smooth_reset_out_of_range(s);
    }
    /* 5d. the FEM with the smooth law: forces are minus the gradient of the FEM energy
       (directional derivative by central differences, h = 1e-6: agreement to 1e-6 relative) */
    {
        lce_fem_t fem;
        lce_fem_mesh_options_t o = lce_fem_mesh_options_default();
        lce_material_t m = lce_material_default(LCE_LAW_R2);
        double E0, Ep, Em, dd = 0, h = 1e-6, *du, *up;
        long nd;
        o.L[0] = 0.3; o.L[1] = 0.3; o.L[2] = 0.1; o.n[0] = 4; o.n[1] = 4; o.n[2] = 3;
        m.bulk = 20;
        lce_tab_smooth_material(&m, s, NULL);
        CHECK(lce_fem_create(&fem, &o) == LCE_OK);
        lce_rng_seed(&rng, 17);
        lce_fem_perturb(&fem, 0.1 * fem.h[2], &rng);
        nd = 3 * fem.nnodes;
        du = (double *)malloc(sizeof(double) * (size_t)nd);
        up = (double *)malloc(sizeof(double) * (size_t)nd);
        for (i = 0; i < nd; i++) du[i] = lce_fem_node_fixed(&fem, i / 3) ? 0 : 2 * lce_rng_uniform(&rng) - 1;
        CHECK(lce_fem_forces(&fem, &m, fem.u, fem.f, &E0) == LCE_OK);
        for (i = 0; i < nd; i++) dd -= fem.f[i] * du[i];
        for (i = 0; i < nd; i++) up[i] = fem.u[i] + h * du[i];
        lce_fem_forces(&fem, &m, up, fem.f, &Ep);
        for (i = 0; i < nd; i++) up[i] = fem.u[i] - h * du[i];
        lce_fem_forces(&fem, &m, up, fem.f, &Em);
        printf("FEM: dE/du . du = %.10e, central difference %.10e\n", dd, (Ep - Em) / (2 * h));
        CHECK_NEAR((Ep - Em) / (2 * h), dd, 1e-6, 1e-9);
        free(du); free(up);
        lce_fem_free(&fem);
    }
    lce_tab_smooth_free(s);
    lce_tab_free(t);
    return TEST_REPORT();
}
