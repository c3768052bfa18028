/* Tests of section 9 (linear stability of the half-space). Each tolerance is justified at its
   call site by the quantity it checks. Runs in about a second. */
#define LCE_IMPLEMENTATION
#include "../lce.h"
#include "harness.h"

#define PI LCE__PI

static lce_result nh_spont_moduli(double A[81], double ls, double B, double *gamma)
{
    lce_material_t m = lce_material_default(LCE_LAW_NH_SPONT);
    double F0[9], g;
    lce_result r;
    m.bulk = B; m.lambda_s = ls;
    r = lce_stab_base_state(&m, &g, NULL);
    if (r != LCE_OK) return r;
    lce_m3_identity(F0); F0[8] += g;
    if (gamma) *gamma = g;
    return lce_stab_moduli(A, &m, F0, NULL, NULL);
}

typedef struct { double B; } nhctx;
static lce_result nh_at(void *c, double ls, double A[81])
{
    return nh_spont_moduli(A, ls, ((nhctx *)c)->B, NULL);
}

/* Biot's critical ratio for the incompressible neo-Hookean half-space: z = (lambda_x/lambda_z)^2
   is the real root of z^3 + z^2 + 3 z - 1 = 0 (Biot 1965), ratio = 1/z = 3.3830. */
static double biot_ratio(void)
{
    double z = 0.3;
    int i;
    for (i = 0; i < 50; i++) z -= (z * z * z + z * z + 3 * z - 1) / (3 * z * z + 2 * z + 3);
    return 1.0 / z;
}

static void test_moduli_fd(void)
{
    /* NH with the bulk wrapper at F = I is isotropic linear elasticity: A_ijkl = lambda d_ij d_kl +
       mu (d_ik d_jl + d_il d_jk), lambda = B - 2 mu / 3. FD error at h = 1e-4 is ~h^2 |P'''| ~ 1e-7
       relative to B, so rtol 1e-6 of the largest modulus. */
    lce_material_t m = lce_material_default(LCE_LAW_NH);
    double A[81], F0[9], B = 100, lam = B - 2.0 / 3.0;
    lce_stab_fd_stats_t st;
    int i, j, k, l, bad = 0;
    m.bulk = B;
    lce_m3_identity(F0);
    CHECK(lce_stab_moduli(A, &m, F0, NULL, &st) == LCE_OK);
    for (i = 0; i < 3; i++)
        for (j = 0; j < 3; j++)
            for (k = 0; k < 3; k++)
                for (l = 0; l < 3; l++) {
                    double ex = lam * (i == j) * (k == l) + 1.0 * ((i == k) * (j == l) + (i == l) * (j == k));
                    if (fabs(A[27 * i + 9 * j + 3 * k + l] - ex) > 1e-6 * (B + 1)) bad++;
                }
    CHECK_MSG(bad == 0, "%d isotropic moduli off", bad);
    CHECK(st.err_est < 1e-5 && st.err_est >= 0);      /* the stated error estimate is small */
    CHECK(st.reflected == 1 && st.sym_removed < 1e-6); /* symmetric base state: only FD noise removed */
}

static void test_base_state(void)
{
    /* NH-spont at lambda_s = 2, B = 100: the free top needs a contraction (gamma < 0), and the
       solver drives |P(F0) z| to rounding level of B (1e-10 absolute is 1e-12 relative). */
    lce_material_t m = lce_material_default(LCE_LAW_NH_SPONT);
    lce_stab_base_stats_t st;
    double g;
    m.bulk = 100; m.lambda_s = 2;
    CHECK(lce_stab_base_state(&m, &g, &st) == LCE_OK);
    CHECK(g < 0 && g > -0.01);
    CHECK(st.residual < 1e-10);
    /* linear estimate gamma ~ -mu (ls - ls^-2) / (3 B) = -5.83e-3: within 2% (nonlinear part) */
    CHECK_NEAR(g, -(2.0 - 0.25) / 300.0, 0.02, 0);
    m.bulk = 0;
    CHECK(lce_stab_base_state(&m, &g, &st) == LCE_ERR_ARGS); /* incompressible form: no gamma */
}

static void test_isotropic(void)
{
    /* Stable isotropic NH half-space (lambda_s = 1): the impedance of the incompressible NH
       half-space has smallest eigenvalue mu (the antiplane wave, Z = mu q, q = 1) at every angle;
       its roots are q = 1 three times with a Jordan block. Nearby lambda_s are nearly defective.
       Tolerance 1e-5 mu: O(lambda_s - 1) shift is below it for lambda_s - 1 <= 1e-6. */
    static const double dls[6] = {0, 1e-9, 1e-6, 1e-5, 1e-4, 1e-3};
    static const double ths[5] = {0, 0.125, 0.25, 0.4, 0.5};
    double A[81], v, B[2] = {100, 1e5};
    int a, b, c, bad = 0, nan = 0, neg = 0, norm;
    for (c = 0; c < 2; c++)
        for (a = 0; a < 6; a++) {
            CHECK(nh_spont_moduli(A, 1 + dls[a], B[c], NULL) == LCE_OK);
            for (b = 0; b < 5; b++)
                for (norm = 0; norm < 2; norm++) {
                    lce_stab_info_t in;
                    lce_result r = lce_stab_eval(&v, A, ths[b] * PI, (lce_stab_norm)norm, &in);
                    if (r != LCE_OK || v != v) { nan++; continue; }
                    if (v < -1e-9) neg++; /* no spurious instability in either normalisation */
                    if (norm == 0 && dls[a] <= 1e-6 && fabs(v - 1.0) > 1e-5) bad++;
                    if (norm == 0 && fabs(v - 1.0) > 2e-3) bad++; /* |Z - mu| = O(lambda_s - 1) */
                }
        }
    CHECK_MSG(nan == 0, "%d NaN/errors", nan);
    CHECK_MSG(neg == 0, "%d spurious negative eigenvalues", neg);
    CHECK_MSG(bad == 0, "%d impedance eigenvalues off mu", bad);
}

static void test_biot(void)
{
    /* Biot: the most unstable angle is 0 and lambda_s^1.5 = lambda_z/lambda_x at onset equals Biot's
       3.3830 in the incompressible limit. B = 1e5 mu: compressibility shifts the ratio by ~mu/B,
       FD error ~1e-7: tolerance 2e-4 relative. B = 100 mu: slightly lower (the paper's B). */
    nhctx c;
    double ls1, th1, ls2, th2, rb = biot_ratio();
    lce_stab_sweep_options_t o = lce_stab_sweep_options_default();
    o.steps = 20;
    c.B = 1e5;
    CHECK(lce_stab_find(&ls1, &th1, nh_at, &c, 1.8, 2.8, 1e-7, &o, NULL) == LCE_OK);
    CHECK_NEAR(pow(ls1, 1.5), rb, 2e-4, 0);
    CHECK_NEAR(ls1, 2.2535, 0, 5e-4);
    CHECK(fabs(th1) < 1e-3); /* the curve is flat (~theta^2) at 0: rounding decides below ~1e-5 rad */
    c.B = 100;
    CHECK(lce_stab_find(&ls2, &th2, nh_at, &c, 1.8, 2.8, 1e-7, &o, NULL) == LCE_OK);
    CHECK(ls2 < ls1 && ls2 > ls1 - 0.03);
    CHECK(fabs(th2) < 1e-3);
    {
        /* the index convention: at theta = pi/2 the antiplane displacement u_x(y, z) of
           W = mu/2 tr(F G F^T), G = Ls^-2 = diag(ls^-2, ls, ls), costs mu ls |grad u_x|^2 / 2, so the
           smallest impedance eigenvalue (the SH one) is mu ls; a transposed A would give mu ls^-2. */
        double A[81], v;
        CHECK(nh_spont_moduli(A, 2.3, 1e5, NULL) == LCE_OK);
        CHECK(lce_stab_eval(&v, A, 0.5 * PI, LCE_STAB_NORM_IMPEDANCE, NULL) == LCE_OK);
        CHECK_NEAR(v, 2.3, 1e-4, 0); /* compressibility: O(mu/B) = 1e-5 */
    }
    printf("Biot: lambda_s = %.6f (ratio %.5f, Biot %.5f) at B = 1e5; %.6f at B = 100\n", ls1,
           pow(ls1, 1.5), rb, ls2);
}

static void test_energy_identity(void)
{
    /* The volume integral of the energy of a decaying field equals the surface form (Clapeyron),
       and both scale with k (so the sign is k-independent). Quadrature error ~1e-10 relative. */
    double A[81], c[6] = {0.3, -0.2, 1.0, 0.5, -0.7, 0.1}, ev1, es1, ev2, es2;
    lce_stab_info_t in;
    double v;
    CHECK(lce_stab_moduli_paper(A, LCE_STAB_PAPER_FC, 1, NULL) == LCE_OK);
    CHECK(lce_stab_eval(&v, A, 0.3 * PI, LCE_STAB_NORM_IMPEDANCE, &in) == LCE_OK);
    CHECK(in.ndecay == 3);
    CHECK(lce_stab_energy_k(&ev1, &es1, A, 0.3 * PI, 1.0, c, 3) == LCE_OK);
    CHECK(lce_stab_energy_k(&ev2, &es2, A, 0.3 * PI, 3.0, c, 3) == LCE_OK);
    CHECK_NEAR(ev1, es1, 1e-8, 1e-12);
    CHECK_NEAR(ev2, 3 * ev1, 1e-8, 1e-12);
    CHECK_NEAR(es2, 3 * es1, 1e-12, 1e-14);
}

static void test_paper_moduli(void)
{
    /* The Supplement's numbers (paper normalisation): f_c list -0.00009 at 0.327 pi; pure-LCE list
       -0.239 at 0.35 pi. Both reproduce only with the transposed reading of the listed moduli
       (A_ijkl = W^{ji,lk}); tolerances are the printed digits (+-1 in the last) plus the effect of the
       4-digit moduli (measured 5e-6 and 1e-4). */
    double A[81], v, vi;
    lce_stab_info_t in;
    CHECK(lce_stab_moduli_paper(A, LCE_STAB_PAPER_FC, 1, NULL) == LCE_OK);
    CHECK(lce_stab_eval(&v, A, 0.327 * PI, LCE_STAB_NORM_PAPER, &in) == LCE_OK);
    CHECK_NEAR(v, -0.00009, 0, 2e-5);
    CHECK(in.ndecay == 3);
    CHECK_NEAR(in.q_re[0] + in.q_re[1] + in.q_re[2], 1.0430 + 1.4181 + 1.5568, 0, 0.01);
    CHECK(lce_stab_eval(&vi, A, 0.327 * PI, LCE_STAB_NORM_IMPEDANCE, NULL) == LCE_OK);
    CHECK(vi < 0); /* same sign in both normalisations */
    CHECK(lce_stab_moduli_paper(A, LCE_STAB_PAPER_LCE, 1, NULL) == LCE_OK);
    CHECK(lce_stab_eval(&v, A, 0.35 * PI, LCE_STAB_NORM_PAPER, &in) == LCE_OK);
    CHECK_NEAR(v, -0.239, 0, 1e-3);
    CHECK(in.ndecay == 2 && in.ninfinite == 2); /* T = A_i3k3 singular: two roots removed */
    CHECK(lce_stab_moduli_paper(A, 7, 0, NULL) == LCE_ERR_ARGS);
}

static void test_vanishing(void)
{
    /* Vanishing moduli (pure-LCE list): theta = 0 and pi/2 exactly give finite values; at pi/2 the
       form is marginal (0), never negative beyond rounding (1e-10). All oblique angles unstable in the
       transposed reading (the paper's); the standard reading is stable near pi/2.
       Continuity: A_2323 = A_3232 = +-1e-9 (noise of a zero modulus) gives the same impedance as 0
       to 1e-6 (the limit of the boundary layer, O(sqrt(1e-9/100)) away). */
    double A[81], A2[81], v, v2;
    int s, bad = 0, nan = 0, t;
    for (t = 0; t < 2; t++) {
        CHECK(lce_stab_moduli_paper(A, LCE_STAB_PAPER_LCE, t, NULL) == LCE_OK);
        CHECK(lce_stab_eval(&v, A, 0.0, LCE_STAB_NORM_IMPEDANCE, NULL) == LCE_OK && v == v);
        CHECK(lce_stab_eval(&v, A, 0.5 * PI, LCE_STAB_NORM_IMPEDANCE, NULL) == LCE_OK);
        CHECK(v > -1e-10 && v < 1e-10);
        CHECK(lce_stab_eval(&v, A, 0.5 * PI, LCE_STAB_NORM_PAPER, NULL) == LCE_OK && v > 0);
        for (s = 1; s < 40; s++) { /* standard reading: stable close to pi/2 (s >= 37, measured) */
            if (lce_stab_eval(&v, A, s / 80.0 * PI, LCE_STAB_NORM_IMPEDANCE, NULL) != LCE_OK || v != v) { nan++; continue; }
            if (!(v < 0) && (t == 1 || s < 36)) bad++;
        }
        memcpy(A2, A, sizeof A2);
        A2[27 * 1 + 9 * 2 + 3 * 1 + 2] = 1e-9; A2[27 * 2 + 9 * 1 + 3 * 2 + 1] = -1e-9;
        CHECK(lce_stab_eval(&v, A, 0.25 * PI, LCE_STAB_NORM_IMPEDANCE, NULL) == LCE_OK);
        CHECK(lce_stab_eval(&v2, A2, 0.25 * PI, LCE_STAB_NORM_IMPEDANCE, NULL) == LCE_OK);
        CHECK_NEAR(v2, v, 0, 1e-6);
    }
    CHECK_MSG(nan == 0 && bad == 0, "%d NaN, %d stable oblique angles", nan, bad);
}

static void test_singular_pencil(void)
{
    /* With A_2121 = A_3131 = 0 as well (what exact re-minimisation gives for the relaxed LCE), det M(q)
       = 0 for every q. The regularised result must be finite, Hermitian and the limit of
       A_2121 = A_3131 = eps -> 0+: compare with eps = 1e-6. */
    double A[81], Ae[81], v, ve;
    int s, bad = 0;
    CHECK(lce_stab_moduli_paper(A, LCE_STAB_PAPER_LCE, 0, NULL) == LCE_OK);
    A[27 * 1 + 9 * 0 + 3 * 1 + 0] = 0; A[27 * 2 + 9 * 0 + 3 * 2 + 0] = 0;
    memcpy(Ae, A, sizeof Ae);
    Ae[27 * 1 + 9 * 0 + 3 * 1 + 0] = 1e-6; Ae[27 * 2 + 9 * 0 + 3 * 2 + 0] = 1e-6;
    for (s = 0; s <= 20; s++) {
        lce_stab_info_t in;
        double th = s / 40.0 * PI;
        if (lce_stab_eval(&v, A, th, LCE_STAB_NORM_IMPEDANCE, &in) != LCE_OK || v != v) { bad++; continue; }
        if (in.herm_err > 1e-8) bad++;
        if (s >= 2 && s <= 19) {
            if (lce_stab_eval(&ve, Ae, th, LCE_STAB_NORM_IMPEDANCE, NULL) != LCE_OK) { bad++; continue; }
            if (fabs(v - ve) > 5e-4) bad++; /* O(sqrt(eps / max A)) = 1e-4 times O(1) */
        }
    }
    CHECK_MSG(bad == 0, "%d bad angles", bad);
}

static void test_normalisation_invariance(void)
{
    /* Sylvester: the two normalisations are congruent, so the signs agree at every angle (away
       from |eig| < 1e-7, where rounding decides), and the thresholds coincide. */
    double A[81], v1, v2;
    int s, w, bad = 0;
    for (w = 0; w < 2; w++) {
        CHECK(lce_stab_moduli_paper(A, w, 1, NULL) == LCE_OK);
        for (s = 1; s < 40; s++) {
            lce_stab_info_t in;
            double th = s / 80.0 * PI;
            lce_stab_eval(&v1, A, th, LCE_STAB_NORM_IMPEDANCE, NULL);
            lce_stab_eval(&v2, A, th, LCE_STAB_NORM_PAPER, &in);
            if (in.degenerate || fabs(v1) < 1e-7 || fabs(v2) < 1e-7) continue;
            if ((v1 < 0) != (v2 < 0)) bad++;
        }
    }
    CHECK_MSG(bad == 0, "%d sign disagreements", bad);
}

static void test_rotation(void)
{
    /* Objectivity of the whole chain: n0 rotated by phi in the plane of the surface must give the
       n0 = x result at theta - phi (no reflection symmetry is imposed then: the FD moduli keep all
       81 entries). FD noise ~1e-8 of B: 1e-6 absolute on eigenvalues of order 1. */
    lce_material_t m = lce_material_default(LCE_LAW_NH_SPONT), mx;
    double A[81], Ax[81], F0[9], g, v, vx, phi = 0.3;
    int s, bad = 0;
    m.bulk = 1e3; m.lambda_s = 2.3;
    mx = m;
    m.n0[0] = cos(phi); m.n0[1] = sin(phi);
    CHECK(lce_stab_base_state(&m, &g, NULL) == LCE_OK);
    lce_m3_identity(F0); F0[8] += g;
    CHECK(lce_stab_moduli(A, &m, F0, NULL, NULL) == LCE_OK);
    CHECK(lce_stab_base_state(&mx, &g, NULL) == LCE_OK);
    lce_m3_identity(F0); F0[8] += g;
    CHECK(lce_stab_moduli(Ax, &mx, F0, NULL, NULL) == LCE_OK);
    for (s = 0; s <= 8; s++) {
        double th = phi + s * 0.1;
        CHECK(lce_stab_eval(&v, A, th, LCE_STAB_NORM_IMPEDANCE, NULL) == LCE_OK);
        CHECK(lce_stab_eval(&vx, Ax, th - phi, LCE_STAB_NORM_IMPEDANCE, NULL) == LCE_OK);
        if (fabs(v - vx) > 1e-6) bad++;
    }
    CHECK_MSG(bad == 0, "%d angles differ after rotating n0", bad);
}

static void test_sweep_api(void)
{
    double A[81], th, e, curve[11];
    lce_stab_sweep_options_t o = lce_stab_sweep_options_default();
    o.steps = 10;
    CHECK(lce_stab_moduli_paper(A, LCE_STAB_PAPER_FC, 1, NULL) == LCE_OK);
    CHECK(lce_stab_sweep(&th, &e, curve, A, &o, NULL) == LCE_OK);
    CHECK(e <= curve[0] && e <= curve[10]);
    CHECK(th > 0.3 * PI && th < 0.35 * PI); /* the Supplement's f_c list: 0.327 pi, marginal */
    o.steps = 0;
    CHECK(lce_stab_sweep(&th, &e, curve, A, &o, NULL) == LCE_ERR_ARGS);
    {
        double Z[9], Zi[9];
        CHECK(lce_stab_impedance(Z, Zi, A, 0.3 * PI) == LCE_OK);
        CHECK_NEAR(Z[1], Z[3], 1e-9, 1e-12);       /* Hermitian: Re symmetric */
        CHECK_NEAR(Zi[1], -Zi[3], 1e-9, 1e-12);    /* Im antisymmetric */
    }
    {
        double An[81];
        memcpy(An, A, sizeof An);
        An[5] = nan("");
        CHECK(lce_stab_eval(&e, An, 0.1, LCE_STAB_NORM_IMPEDANCE, NULL) == LCE_ERR_NAN);
    }
}

int main(void)
{
    test_moduli_fd();
    test_base_state();
    test_isotropic();
    test_biot();
    test_energy_identity();
    test_paper_moduli();
    test_vanishing();
    test_singular_pencil();
    test_normalisation_invariance();
    test_rotation();
    test_sweep_api();
    return TEST_REPORT();
}
