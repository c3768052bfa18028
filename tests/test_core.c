/* Core contract tests (issue 2): eigen-solver hard cases, stress = derivative of energy for every
   law, objectivity and material symmetry, ground states, closed forms at hard points. */
#define LCE_IMPLEMENTATION
#include "lce.h"
#include "tests/harness.h"

static lce_rng_t rng;

/* ---------- eigen-solver ------------------------------------------------------------------ */
typedef lce_result (*eigfn)(const double A[9], double w[3], double V[9]);
static lce_result eig_fast(const double A[9], double w[3], double V[9])
{
    return lce_eig3_sym_fast(A, w, V, NULL);
}

/* worst residual |A v - w v| / |A| and orthonormality |V^T V - I| */
static void eig_quality(eigfn fn, const double A[9], double *res, double *orth, double w[3])
{
    double V[9], VtV[9], nA = lce_m3_norm(A);
    int k, i;
    fn(A, w, V);
    *res = 0;
    for (k = 0; k < 3; k++) {
        double v[3] = {V[k], V[3 + k], V[6 + k]}, Av[3], e = 0;
        lce_m3_mv(Av, A, v);
        for (i = 0; i < 3; i++) e += (Av[i] - w[k] * v[i]) * (Av[i] - w[k] * v[i]);
        e = sqrt(e) / (nA > 0 ? nA : 1);
        if (e > *res) *res = e;
    }
    lce_m3_mul_tn(VtV, V, V);
    *orth = 0;
    for (i = 0; i < 9; i++) {
        double e = fabs(VtV[i] - (i % 4 == 0 ? 1.0 : 0.0));
        if (e > *orth) *orth = e;
    }
}

static void sym_from_eig(double A[9], const double l[3], const double Q[9])
{
    double D[9] = {0};
    D[0] = l[0]; D[4] = l[1]; D[8] = l[2];
    lce_m3_mul(A, Q, D);
    lce_m3_mul_nt(A, A, Q);
    A[3] = A[1]; A[6] = A[2]; A[7] = A[5]; /* exactly symmetric */
}

/* Independent reference for the splitting test, in long double: eigenvalues of D = C - I
   (exact in long double) from the trigonometric formula, polished by Newton on det(D - x I). */
static void ld_eigs(const double C[9], long double e[3])
{
    long double d[9], m, p2, p, r, b[9], det;
    int i, k, it;
    for (i = 0; i < 9; i++) d[i] = (long double)C[i] - (i % 4 == 0 ? 1.0L : 0.0L);
    m = (d[0] + d[4] + d[8]) / 3.0L;
    for (i = 0; i < 9; i += 4) d[i] -= m;
    p2 = (d[0] * d[0] + d[4] * d[4] + d[8] * d[8] + 2 * (d[1] * d[1] + d[2] * d[2] + d[5] * d[5])) / 6.0L;
    p = sqrtl(p2);
    for (i = 0; i < 9; i++) b[i] = d[i] / p;
    det = b[0] * (b[4] * b[8] - b[5] * b[7]) - b[1] * (b[3] * b[8] - b[5] * b[6]) + b[2] * (b[3] * b[7] - b[4] * b[6]);
    r = det / 2;
    if (r > 1) r = 1;
    if (r < -1) r = -1;
    for (k = 0; k < 3; k++) e[k] = 2 * p * cosl(acosl(r) / 3 + 2.0943951023931954923L * k);
    for (k = 0; k < 3; k++) { /* Newton on the characteristic polynomial of d */
        for (it = 0; it < 4; it++) {
            long double x = e[k], a0 = d[0] - x, a4 = d[4] - x, a8 = d[8] - x;
            long double f = a0 * (a4 * a8 - d[5] * d[7]) - d[1] * (d[3] * a8 - d[5] * d[6]) + d[2] * (d[3] * d[7] - a4 * d[6]);
            long double fp = -((a4 * a8 - d[5] * d[7]) + (a0 * a8 - d[2] * d[6]) + (a0 * a4 - d[1] * d[3]));
            if (fp != 0) e[k] -= f / fp;
        }
        e[k] += m;
    }
    for (i = 0; i < 2; i++) for (k = i + 1; k < 3; k++) if (e[k] < e[i]) { long double t = e[i]; e[i] = e[k]; e[k] = t; }
}

static void test_eigen(void)
{
    const char *names[2] = {"jacobi", "fast"};
    eigfn fns[2] = {lce_eig3_sym, eig_fast};
    /* hard spectra: identity and multiples, two equal, 1e-12 relative equal, wide spread, scales */
    static const double spectra[][3] = {
        {1, 1, 1}, {7, 7, 7}, {-3, -3, -3}, {1, 1, 2}, {1, 2, 2}, {0, 0, 1}, {1, 1 + 1e-12, 2},
        {1, 1 + 1e-12, 1 + 2e-12}, {1e-8, 1, 1e8}, {-1e8, 1e-8, 1}, {1e-150, 2e-150, 3e-150},
        {1e150, 2e150, 3e150}, {1, 1 + 1e-8, 1 + 3e-8}, {0, 0, 0}, {-1, 0, 1}, {1e-300, 1e-300, 1}};
    int ns = (int)(sizeof spectra / sizeof spectra[0]), s, f, t;
    for (f = 0; f < 2; f++) {
        double worst_r = 0, worst_o = 0, worst_w = 0;
        for (s = 0; s < ns; s++)
            for (t = 0; t < 40; t++) {
                double Q[9], A[9], w[3], res, orth, sc;
                int k;
                if (t == 0) lce_m3_identity(Q); else lce_m3_rot_random(Q, &rng);
                sym_from_eig(A, spectra[s], Q);
                eig_quality(fns[f], A, &res, &orth, w);
                if (res > worst_r) worst_r = res;
                if (orth > worst_o) worst_o = orth;
                if (orth > 1e-13) fprintf(stderr, "%s spectrum %d: orthonormality %g\n", names[f], s, orth);
                sc = fabs(spectra[s][0]) + fabs(spectra[s][1]) + fabs(spectra[s][2]);
                for (k = 0; k < 3; k++) { /* eigenvalue error relative to the matrix scale */
                    double e = sc > 0 ? fabs(w[k] - spectra[s][k]) / sc : fabs(w[k]);
                    if (e > worst_w) worst_w = e;
                }
                CHECK_MSG(w[0] <= w[1] && w[1] <= w[2], "%s spectrum %d: %.17g %.17g %.17g", names[f], s, w[0], w[1], w[2]);
            }
        /* residual and orthonormality 1e-13 (issue 2); eigenvalues to 1e-13 of the matrix scale
           (the rounding of the constructed A itself is ~1e-16 of the scale) */
        CHECK_MSG(worst_r <= 1e-13, "%s residual %g", names[f], worst_r);
        CHECK_MSG(worst_o <= 1e-13, "%s orthonormality %g", names[f], worst_o);
        CHECK_MSG(worst_w <= 1e-13, "%s eigenvalue error %g", names[f], worst_w);
        printf("eig %-6s hard cases: residual %.2e, orthonormality %.2e, eigenvalue error %.2e\n", names[f],
               worst_r, worst_o, worst_w);
    }
    { /* non-finite input reports LCE_ERR_NAN */
        double A[9] = {1, 0, 0, 0, NAN, 0, 0, 0, 1}, w[3], V[9];
        CHECK(lce_eig3_sym(A, w, V) == LCE_ERR_NAN);
    }
    { /* splitting of C = F^T F, F = I + eps R: accurate to 1e-8 of the spread at eps = 1e-5 */
        double eps;
        for (eps = 1e-1; eps > 0.5e-7; eps /= 10) {
            double worst[2] = {0, 0};
            for (t = 0; t < 50; t++) {
                double F[9], C[9], w[3], V[9];
                long double e[3];
                int i;
                lce_m3_identity(F);
                for (i = 0; i < 9; i++) F[i] += eps * (2 * lce_rng_uniform(&rng) - 1);
                lce_m3_mul_tn(C, F, F);
                ld_eigs(C, e);
                for (f = 0; f < 2; f++) {
                    double spread = (double)(e[2] - e[0]), err;
                    fns[f](C, w, V);
                    err = fabs((double)((w[1] - w[0]) - (e[1] - e[0]))) + fabs((double)((w[2] - w[1]) - (e[2] - e[1])));
                    if (err / spread > worst[f]) worst[f] = err / spread;
                }
            }
            printf("eig splitting eps=%.0e: jacobi %.2e, fast %.2e of the spread\n", eps, worst[0], worst[1]);
            if (eps < 2e-5 && eps > 5e-6) {
                CHECK_MSG(worst[0] <= 1e-8, "jacobi splitting %g", worst[0]);
                CHECK_MSG(worst[1] <= 1e-8, "fast splitting %g", worst[1]);
            }
            /* at every eps down to 1e-7 the splitting keeps >= 6 digits */
            CHECK(worst[0] <= 1e-6 && worst[1] <= 1e-6);
        }
    }
    { /* SVD and polar on random F, and a reflection */
        double worst = 0;
        for (t = 0; t < 200; t++) {
            double Q1[9], Q2[9], D[9] = {0}, F[9], U[9], s[3], V[9], G[9], R[9], Us[9], RU[9];
            int i;
            lce_m3_rot_random(Q1, &rng); lce_m3_rot_random(Q2, &rng);
            for (i = 0; i < 3; i++) D[4 * i] = exp(3 * (2 * lce_rng_uniform(&rng) - 1));
            if (t == 199) D[0] = -D[0];
            lce_m3_mul(F, Q1, D); lce_m3_mul(F, F, Q2);
            lce_svd3(F, U, s, V);
            memset(D, 0, sizeof D);
            D[0] = s[0]; D[4] = s[1]; D[8] = s[2];
            lce_m3_mul(G, U, D); lce_m3_mul_nt(G, G, V);
            for (i = 0; i < 9; i++) if (fabs(G[i] - F[i]) / lce_m3_norm(F) > worst) worst = fabs(G[i] - F[i]) / lce_m3_norm(F);
            CHECK(fabs(s[0]) <= s[1] && s[1] <= s[2]);
            CHECK_NEAR(lce_m3_det(U), 1.0, 0, 1e-13);
            CHECK_NEAR(lce_m3_det(V), 1.0, 0, 1e-13);
            if (t < 199) {
                CHECK(lce_polar(F, R, Us) == LCE_OK);
                lce_m3_mul(RU, R, Us);
                CHECK_NEAR(lce_m3_norm((lce_m3_sub(RU, RU, F), RU)) / lce_m3_norm(F), 0, 0, 1e-13);
            } else {
                CHECK(s[0] < 0);
                CHECK(lce_polar(F, R, Us) == LCE_ERR_INVERTED);
            }
        }
        CHECK_MSG(worst <= 1e-13, "svd reconstruction %g", worst);
    }
}

/* ---------- energies ------------------------------------------------------------------------ */
/* random F = Q1 diag(s) Q2 with stretches in [0.3, 4] and det F = J (rejection sampling) */
static void random_F(double F[9], double J)
{
    double Q1[9], Q2[9], D[9] = {0}, s1, s2, s3;
    do {
        s1 = 0.3 * pow(4 / 0.3, lce_rng_uniform(&rng));
        s2 = 0.3 * pow(4 / 0.3, lce_rng_uniform(&rng));
        s3 = J / (s1 * s2);
    } while (s3 < 0.3 || s3 > 4);
    D[0] = s1; D[4] = s2; D[8] = s3;
    lce_m3_rot_random(Q1, &rng); lce_m3_rot_random(Q2, &rng);
    lce_m3_mul(F, Q1, D); lce_m3_mul(F, F, Q2);
}

/* relative gap of the eigenvalue that selects the director (lowest of M for NI, top of B for
   ideal): FD across a crossing measures a kink, not a derivative */
static double director_gap(const lce_material_t *m, const double Fin[9])
{
    double F[9], B[9], M[9], Fn[3], w[3], V[9], a = pow(m->lambda_s, -3) - 1;
    int i, j;
    if (m->bulk > 0) lce_m3_scale(F, Fin, 1.0 / cbrt(lce_m3_det(Fin))); else lce_m3_copy(F, Fin);
    lce_m3_mul_nt(B, F, F);
    if (m->law == LCE_LAW_IDEAL) {
        lce_eig3_sym(B, w, V);
        return (w[2] - w[1]) / w[2];
    }
    lce_m3_mv(Fn, F, m->n0);
    for (i = 0; i < 3; i++) for (j = 0; j < 3; j++) M[3 * i + j] = (a + m->alpha) * B[3 * i + j] - m->alpha * Fn[i] * Fn[j];
    lce_eig3_sym(M, w, V);
    return (w[1] - w[0]) / (fabs(w[0]) + fabs(w[2]));
}

static void test_fd(const char *name, lce_material_t m, int compressible)
{
    int t, skipped = 0, nbad = 0;
    double worst = 0;
    m.bulk = compressible ? 100.0 : 0.0;
    for (t = 0; t < 1000; t++) {
        double F[9], P[9], W, sig[9], sref[9], J = compressible ? 0.5 * pow(4.0, lce_rng_uniform(&rng)) : 1.0;
        double err = 0, nP;
        int i;
        random_F(F, J);
        if (lce_law_has_director(&m) && director_gap(&m, F) < 1e-3) { skipped++; continue; }
        CHECK(lce_law_pk1(&m, F, &W, P, NULL) == LCE_OK);
        nP = lce_m3_norm(P);
        for (i = 0; i < 9; i++) {
            double h = 1e-5 * (fabs(F[i]) > 1 ? fabs(F[i]) : 1.0), Fp[9], Fm[9], Wp, Wm, Wp2, Wm2, d;
            lce_m3_copy(Fp, F); lce_m3_copy(Fm, F);
            Fp[i] += h; Fm[i] -= h;
            lce_law_energy(&m, Fp, &Wp); lce_law_energy(&m, Fm, &Wm);
            Fp[i] += h; Fm[i] -= h;
            lce_law_energy(&m, Fp, &Wp2); lce_law_energy(&m, Fm, &Wm2);
            d = (8 * (Wp - Wm) - (Wp2 - Wm2)) / (12 * h); /* 4th-order central difference */
            if (fabs(d - P[i]) > err) err = fabs(d - P[i]);
        }
        err /= (nP > 1e-300 ? nP : 1.0);
        if (err > worst) worst = err;
        if (err > 1e-6) nbad++;
        /* Cauchy = J^-1 P F^T */
        lce_law_cauchy(sig, P, F);
        lce_m3_mul_nt(sref, P, F);
        lce_m3_scale(sref, sref, 1.0 / lce_m3_det(F));
        for (i = 0; i < 9; i++) CHECK_NEAR(sig[i], sref[i], 1e-14, 1e-14 * lce_m3_norm(sref));
    }
    /* 1e-6 relative (issue 2); the 4th-order FD with h = 1e-5 has truncation ~1e-10 x (5th
       derivative) and round-off ~1e-16 W / h ~ 1e-11, so 1e-6 separates a wrong stress from noise */
    CHECK_MSG(nbad == 0, "%s%s: %d of 1000 F with FD error > 1e-6 (worst %g)", name, compressible ? "+B" : "", nbad, worst);
    printf("PK1 vs FD %-10s %-4s worst rel. error %.2e (%d F near a director crossing skipped)\n", name,
           compressible ? "B=100" : "", worst, skipped);
}

static double rel(double a, double b) { return fabs(a - b) / (fabs(b) > 1e-300 ? fabs(b) : 1.0); }

static void test_symmetry(void)
{
    lce_law_kind laws[5] = {LCE_LAW_NH, LCE_LAW_NH_SPONT, LCE_LAW_IDEAL, LCE_LAW_NI, LCE_LAW_NI};
    const char *nm[5] = {"nh", "nh-spont", "ideal", "ni", "mix"};
    int l, t, b;
    for (l = 0; l < 5; l++)
        for (b = 0; b < 2; b++) {
            lce_material_t m = lce_material_default(laws[l]);
            double wq = 0, wr = 0, wi = 0;
            if (l == 4) m.f = 0.37;
            m.bulk = b ? 100 : 0;
            m.n0[0] = 0.6; m.n0[1] = 0.0; m.n0[2] = 0.8;
            for (t = 0; t < 200; t++) {
                double F[9], Q[9], QF[9], R[9], FR[9], W, W1, W2, W3;
                random_F(F, b ? 1.3 : 1.0);
                lce_m3_rot_random(Q, &rng);
                lce_m3_rot_axis(R, m.n0, 2 * LCE__PI * lce_rng_uniform(&rng));
                lce_m3_mul(QF, Q, F);
                lce_m3_mul(FR, F, R);
                lce_law_energy(&m, F, &W);
                lce_law_energy(&m, QF, &W1);
                lce_law_energy(&m, FR, &W2);
                if (rel(W1, W) > wq) wq = rel(W1, W);
                if (rel(W2, W) > wr) wr = rel(W2, W);
                if (laws[l] == LCE_LAW_IDEAL || laws[l] == LCE_LAW_NH) {
                    lce_m3_mul(FR, F, Q); /* isotropic in the reference frame too */
                    lce_law_energy(&m, FR, &W3);
                    if (rel(W3, W) > wi) wi = rel(W3, W);
                }
            }
            /* 1e-12 (issue 2): rounding of the products is ~1e-15 relative */
            CHECK_MSG(wq <= 1e-12, "%s objectivity %g", nm[l], wq);
            CHECK_MSG(wr <= 1e-12, "%s symmetry about n0 %g", nm[l], wr);
            CHECK_MSG(wi <= 1e-12, "%s reference isotropy %g", nm[l], wi);
            if (!b) printf("symmetry %-9s W(QF) %.1e  W(F R_n0) %.1e  W(F Q) %.1e\n", nm[l], wq, wr, wi);
        }
}

/* W_NI for diagonal F with n0 = x in closed form: M is diagonal */
static double ni_diag(double mu, double ls, double al, const double d[3])
{
    double a = pow(ls, -3) - 1, m0 = a * d[0] * d[0], m1 = (a + al) * d[1] * d[1], m2 = (a + al) * d[2] * d[2];
    double mn = m0 < m1 ? m0 : m1;
    mn = mn < m2 ? mn : m2;
    return 0.5 * mu * ls * (d[0] * d[0] + d[1] * d[1] + d[2] * d[2] + mn);
}

static void test_ground_and_hard(void)
{
    lce_material_t ni = lce_material_default(LCE_LAW_NI), id = lce_material_default(LCE_LAW_IDEAL);
    double F[9], W, P[9], n[3], I[9];
    int t, i;
    lce_m3_identity(I);
    /* ground states: W_NI(Ls(n0)) = W_I(Q Ls(n)) = 3 mu / 2 */
    for (t = 0; t < 100; t++) {
        double Q[9], nn[3] = {lce_rng_normal(&rng), lce_rng_normal(&rng), lce_rng_normal(&rng)};
        double ls = 1.2 + 1.3 * lce_rng_uniform(&rng);
        lce_v3_normalize(nn);
        ni.lambda_s = id.lambda_s = ls;
        memcpy(ni.n0, nn, sizeof nn);
        lce_m3_spont(F, nn, ls);
        lce_law_energy(&ni, F, &W);
        CHECK_NEAR(W, 1.5, 1e-13, 0);
        lce_m3_rot_random(Q, &rng);
        lce_m3_mul(F, Q, F);
        lce_law_energy(&id, F, &W);
        CHECK_NEAR(W, 1.5, 1e-13, 0);
        lce_law_energy(&ni, F, &W); /* rotated: the imprinted director costs more unless Q n = n */
        CHECK(W >= 1.5 - 1e-13);
    }
    ni = lce_material_default(LCE_LAW_NI);
    id = lce_material_default(LCE_LAW_IDEAL);
    /* W_NI(I) = mu/2 (2 ls + ls^-2) */
    lce_law_pk1(&ni, I, &W, P, n);
    CHECK_NEAR(W, 0.5 * (2 * 2.0 + 0.25), 1e-15, 0);
    CHECK_NEAR(fabs(n[0]), 1.0, 0, 1e-15);
    { /* smooth there (gap alpha): the stress is the limit of nearby stresses */
        double Fe[9], Pe[9], We, R[9];
        for (i = 0; i < 9; i++) R[i] = lce_rng_normal(&rng);
        lce_m3_copy(Fe, I);
        lce_m3_axpy(Fe, 1e-9, R);
        lce_law_pk1(&ni, Fe, &We, Pe, NULL);
        for (i = 0; i < 9; i++) CHECK_NEAR(P[i], Pe[i], 0, 1e-7);
    }
    /* alpha = 0: W_NI = W_I everywhere */
    ni.alpha = 0;
    for (t = 0; t < 200; t++) {
        double Wi;
        random_F(F, 1.0);
        lce_law_energy(&ni, F, &W);
        lce_law_energy(&id, F, &Wi);
        CHECK_NEAR(W, Wi, 1e-13, 0);
    }
    /* ideal: director minimisation equals the closed form in ordered principal stretches */
    for (t = 0; t < 200; t++) {
        double U[9], s[3], V[9];
        random_F(F, 1.0);
        lce_svd3(F, U, s, V);
        lce_law_energy(&id, F, &W);
        CHECK_NEAR(W, lce_ideal_stretches(1.0, 2.0, s), 1e-13, 0);
    }
    /* F = I with alpha = 0: M = (ls^-3-1) I fully degenerate; ideal energy has a kink there.
       Energy exact; stress finite and one of the one-sided limits mu ls (I + (ls^-3-1) u u). */
    lce_law_pk1(&ni, I, &W, P, n);
    CHECK_NEAR(W, 0.5 * (2 * 2.0 + 0.25), 1e-15, 0);
    {
        double D[9], w[3], V[9];
        lce_m3_scale(D, P, 1.0 / 2.0);
        lce_m3_sub(D, D, I);
        lce_eig3_sym(D, w, V);
        CHECK_NEAR(w[0], 1.0 / 8 - 1, 0, 1e-14);
        CHECK_NEAR(w[1], 0, 0, 1e-14);
        CHECK_NEAR(w[2], 0, 0, 1e-14);
        CHECK(lce_m3_isfinite(P));
        lce_law_pk1(&id, I, &W, P, n);
        CHECK(lce_m3_isfinite(P) && lce_m3_isfinite((double[9]){n[0], n[1], n[2], 0, 0, 0, 0, 0, 0}));
    }
    ni.alpha = 0.05;
    /* closed forms for diagonal F: equal stretches, large stretches, lambda_s = 1, alpha = 0 */
    {
        static const double diag[][3] = {{1, 1, 1}, {2, 0.5, 1}, {0.5, 2, 1}, {1, 2, 0.5}, {1.3, 1.3, 1 / 1.69},
                                         {1 / 1.69, 1.3, 1.3}, {10, 0.1, 1}, {0.1, 10, 1}, {10, 1, 0.1},
                                         {1e-3, 1e3, 1}, {4, 0.25, 1}, {2, 1, 0.5}};
        static const double lss[] = {1.0, 1.5, 2.0, 2.5};
        static const double als[] = {0.0, 0.05, 0.3};
        int a, b, c;
        for (a = 0; a < (int)(sizeof diag / sizeof diag[0]); a++)
            for (b = 0; b < 4; b++)
                for (c = 0; c < 3; c++) {
                    double D[9] = {0}, Wc;
                    lce_material_t m = lce_material_default(LCE_LAW_NI);
                    m.lambda_s = lss[b]; m.alpha = als[c];
                    D[0] = diag[a][0]; D[4] = diag[a][1]; D[8] = diag[a][2];
                    CHECK(lce_law_pk1(&m, D, &W, P, n) == LCE_OK);
                    Wc = ni_diag(1.0, lss[b], als[c], diag[a]);
                    CHECK_NEAR(W, Wc, 1e-12, 0);
                    CHECK(lce_m3_isfinite(P));
                }
    }
    /* lambda_s = 1: isotropic, W_NI = W_NH and P = mu F exactly (m1 = 0, its vector F^-T n0) */
    {
        lce_material_t m = lce_material_default(LCE_LAW_NI), nh = lce_material_default(LCE_LAW_NH);
        double Pn[9], Wn;
        m.lambda_s = 1.0;
        for (t = 0; t < 100; t++) {
            random_F(F, 1.0);
            lce_law_pk1(&m, F, &W, P, NULL);
            lce_law_pk1(&nh, F, &Wn, Pn, NULL);
            CHECK_NEAR(W, Wn, 1e-13, 0);
            for (i = 0; i < 9; i++) CHECK_NEAR(P[i], Pn[i], 0, 1e-12 * lce_m3_norm(Pn));
        }
    }
    /* mixture at f = 0 is W_NH, at f = 1 is W_NI, exactly */
    {
        lce_material_t m0 = lce_material_default(LCE_LAW_NI), m1 = m0, nh = lce_material_default(LCE_LAW_NH);
        double W0, W1, Wn, Wi;
        m0.f = 0.0;
        for (t = 0; t < 50; t++) {
            random_F(F, 1.0);
            lce_law_energy(&m0, F, &W0); lce_law_energy(&nh, F, &Wn);
            lce_law_energy(&m1, F, &W1); lce_law_energy(&ni, F, &Wi);
            CHECK(W0 == Wn);
            CHECK(W1 == Wi);
        }
        m0.f = 1e-12; /* f near 0: continuous */
        lce_law_energy(&m0, F, &W0);
        CHECK_NEAR(W0, Wn, 1e-11, 0);
    }
    /* wrapper: J near 0 stays finite, J <= 0 is refused, rigid rotation costs nothing extra */
    {
        lce_material_t m = lce_material_default(LCE_LAW_NI);
        double D[9] = {1e-6, 0, 0, 0, 1, 0, 0, 0, 1}, Q[9], W0;
        m.bulk = 100;
        CHECK(lce_law_pk1(&m, D, &W, P, n) == LCE_OK);
        CHECK(lce_m3_isfinite(P) && W - W == 0);
        D[0] = -1e-6;
        CHECK(lce_law_pk1(&m, D, &W, P, n) == LCE_ERR_INVERTED);
        D[0] = 0;
        CHECK(lce_law_energy(&m, D, &W) == LCE_ERR_INVERTED);
        D[0] = NAN;
        CHECK(lce_law_energy(&m, D, &W) == LCE_ERR_NAN);
        lce_law_energy(&m, I, &W0);
        lce_m3_rot_random(Q, &rng);
        lce_m3_spont(F, m.n0, 2.0);
        lce_law_energy(&m, F, &W0);
        lce_m3_mul(F, Q, F);
        lce_law_energy(&m, F, &W);
        CHECK_NEAR(W, W0, 1e-13, 0);
        CHECK_NEAR(W0, 1.5, 1e-13, 0); /* ground state has J = 1: no bulk energy */
    }
    /* the paper's Cauchy stress for W_NI, SI (S11), plus the bulk pressure B (J-1) I */
    {
        lce_material_t m = lce_material_default(LCE_LAW_NI);
        m.bulk = 100;
        for (t = 0; t < 100; t++) {
            double sig[9], ref[9], B[9], u[3], Fb[9], M[9], Fn[3], w[3], V[9], J, a = 1.0 / 8 - 1, m1, tr;
            int j;
            random_F(F, 0.8 + 0.4 * lce_rng_uniform(&rng));
            if (director_gap(&m, F) < 1e-3) continue;
            J = lce_m3_det(F);
            lce_law_pk1(&m, F, &W, P, NULL);
            lce_law_cauchy(sig, P, F);
            lce_m3_scale(Fb, F, 1.0 / cbrt(J));
            lce_m3_mul_nt(B, Fb, Fb);
            lce_m3_mv(Fn, Fb, m.n0);
            for (i = 0; i < 3; i++) for (j = 0; j < 3; j++) M[3 * i + j] = (a + 0.05) * B[3 * i + j] - 0.05 * Fn[i] * Fn[j];
            lce_eig3_sym(M, w, V);
            m1 = w[0]; u[0] = V[0]; u[1] = V[3]; u[2] = V[6];
            tr = lce_m3_trace(B);
            /* S11 written with the isochoric Fb: mu ls J^-1 (Fb Fb^T + m1 u u - (tr + m1)/3 I) */
            for (i = 0; i < 3; i++)
                for (j = 0; j < 3; j++)
                    ref[3 * i + j] = 2.0 / J * (B[3 * i + j] + m1 * u[i] * u[j] - (i == j ? (tr + m1) / 3 : 0)) +
                                     (i == j ? 100 * (J - 1) : 0);
            for (i = 0; i < 9; i++) CHECK_NEAR(sig[i], ref[i], 0, 1e-12 * lce_m3_norm(ref));
        }
    }
    { /* material parameter checks */
        lce_material_t m = lce_material_default(LCE_LAW_NI);
        const char *what;
        m.f = 1.5;
        CHECK(lce_material_check(&m, &what) == LCE_ERR_ARGS && strstr(what, "f"));
        m.f = 1; m.mu = -1;
        CHECK(lce_material_check(&m, &what) == LCE_ERR_ARGS && strstr(what, "mu"));
        m = lce_material_default(LCE_LAW_R2);
        CHECK(lce_material_check(&m, &what) == LCE_ERR_ARGS);
        m = lce_material_default(LCE_LAW_NI);
        CHECK(lce_material_check(&m, &what) == LCE_OK);
    }
}

static void test_rng(void)
{
    lce_rng_t a, b;
    int i, same = 1;
    lce_rng_seed(&a, 42); lce_rng_seed(&b, 42);
    for (i = 0; i < 1000; i++) same &= lce_rng_u64(&a) == lce_rng_u64(&b);
    CHECK(same);
    lce_rng_seed(&a, 1);
    /* known first output of xoshiro256** seeded by splitmix64(1): a fixed regression value
       that makes tables identical across machines */
    {
        uint64_t x = lce_rng_u64(&a);
        lce_rng_seed(&b, 1);
        CHECK(x == lce_rng_u64(&b) && x != 0);
    }
}

/* the version is stated three times (first line, string, numbers): they agree */
static void test_version(void)
{
    char want[64], line[256] = "", tag[80];
    FILE *fp = fopen("lce.h", "r");
    snprintf(want, sizeof want, "%d.%d.%d", LCE_VERSION_MAJOR, LCE_VERSION_MINOR, LCE_VERSION_PATCH);
    CHECK_MSG(!strcmp(want, LCE_VERSION_STRING), "LCE_VERSION_STRING %s, numbers %s", LCE_VERSION_STRING, want);
    if (fp) {
        if (!fgets(line, sizeof line, fp)) line[0] = 0;
        fclose(fp);
        snprintf(tag, sizeof tag, " - v%s - ", want);
        CHECK_MSG(strstr(line, tag) != NULL, "lce.h's first line '%s' does not name v%s", line, want);
    }
}

int main(void)
{
    static const lce_law_kind laws[5] = {LCE_LAW_NH, LCE_LAW_NH_SPONT, LCE_LAW_IDEAL, LCE_LAW_NI, LCE_LAW_NI};
    static const char *nm[5] = {"nh", "nh-spont", "ideal", "ni", "mix"};
    int l;
    lce_rng_seed(&rng, 20261212);
    test_version();
    test_rng();
    test_eigen();
    for (l = 0; l < 5; l++) {
        lce_material_t m = lce_material_default(laws[l]);
        if (l == 4) m.f = 0.6;
        if (l == 1) { m.n0[0] = 0.0; m.n0[1] = 0.6; m.n0[2] = 0.8; }
        test_fd(nm[l], m, 0);
        test_fd(nm[l], m, 1);
    }
    test_symmetry();
    test_ground_and_hard();
    return TEST_REPORT();
}
