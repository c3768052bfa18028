/* Validation of section 9 against the paper and the literature (prints a report; a few seconds).
     1. Biot's threshold for the spontaneously elongating neo-Hookean half-space vs the bulk modulus.
     2. The Supplement's listed moduli in both readings (F_ij, or transposed as the Supplement's
        equations EL(1)-(3) imply), both normalisations; its numbers -0.00009 at 0.327 pi, -0.239 at
        0.35 pi; sensitivity to the small 0.0100 moduli.
     3. What the transposed reading does to Biot (it breaks it: evidence for the F_ij reading).
     4. The relaxed LCE through the table ($LCE_STAB_TABLE or data/r2_ls2_a0.05.lcet): our moduli
        next to the Supplement's list, the pure-LCE curve, f_c and its angle, f = 0.95, FD step.
     5. The regularisation of the singular pencil (delta -> 0+).
     6. The driver's error handling.
   Exit status 1 if a hard check fails (marked FAIL). */
#define LCE_IMPLEMENTATION
#include "../lce.h"
#include <stdio.h>
#include <stdlib.h>

#define PI LCE__PI
static int fails = 0;
#define HARD(c, ...) do { if (!(c)) { fails++; printf("FAIL: "); printf(__VA_ARGS__); printf("\n"); } } while (0)

typedef struct { double B; int transpose; } nhctx;
static void transpose(double A[81])
{
    double T[81];
    int i, j, k, l;
    for (i = 0; i < 3; i++) for (j = 0; j < 3; j++) for (k = 0; k < 3; k++) for (l = 0; l < 3; l++)
        T[27 * i + 9 * j + 3 * k + l] = A[27 * j + 9 * i + 3 * l + k];
    memcpy(A, T, sizeof T);
}
static lce_result nh_at(void *c, double ls, double A[81])
{
    nhctx *x = (nhctx *)c;
    lce_material_t m = lce_material_default(LCE_LAW_NH_SPONT);
    double F0[9], g;
    lce_result r;
    m.bulk = x->B; m.lambda_s = ls;
    r = lce_stab_base_state(&m, &g, NULL);
    if (r != LCE_OK) return r;
    lce_m3_identity(F0); F0[8] += g;
    r = lce_stab_moduli(A, &m, F0, NULL, NULL);
    if (x->transpose) transpose(A);
    return r;
}
typedef struct { const lce_table_t *t; double h; int transpose; } mixctx;
static lce_result mix_at(void *c, double f, double A[81])
{
    mixctx *x = (mixctx *)c;
    lce_stab_fd_options_t o = lce_stab_fd_options_default();
    lce_result r;
    o.h = x->h;
    r = lce_stab_relaxed_moduli(A, NULL, x->t, 1.0, 100.0, f, &o, NULL, NULL);
    if (x->transpose) transpose(A);
    return r;
}

static void sweep2(const double A[81], int steps, double *t1, double *e1, double *t2, double *e2)
{
    lce_stab_sweep_options_t o = lce_stab_sweep_options_default();
    o.steps = steps;
    lce_stab_sweep(t1, e1, NULL, A, &o, NULL);
    o.norm = LCE_STAB_NORM_PAPER;
    lce_stab_sweep(t2, e2, NULL, A, &o, NULL);
}

int main(void)
{
    double A[81], v, pc, tc, t1, e1, t2, e2;
    lce_stab_sweep_options_t so = lce_stab_sweep_options_default();
    nhctx nc;
    int i, w, t, k;

    printf("== 1. Biot: NH-spont W_NH(F Ls^-1(x)) + bulk wrapper, most unstable angle and threshold\n");
    printf("   Biot (1965), incompressible plane strain: (lambda_x/lambda_z)^2 root of z^3+z^2+3z-1, ratio 3.38298\n");
    printf("%10s %12s %12s %10s\n", "B/mu", "lambda_s_c", "ratio", "theta_c/pi");
    {
        static const double Bs[6] = {1e2, 1e3, 1e4, 1e5, 1e6, 1e7};
        so.steps = 30;
        for (i = 0; i < 6; i++) {
            nc.B = Bs[i]; nc.transpose = 0;
            if (lce_stab_find(&pc, &tc, nh_at, &nc, 1.8, 2.8, 1e-8, &so, NULL) != LCE_OK) { printf("%10.0e failed\n", Bs[i]); fails++; continue; }
            printf("%10.0e %12.7f %12.6f %10.4f\n", Bs[i], pc, pow(pc, 1.5), tc / PI);
            if (Bs[i] >= 1e4) HARD(fabs(pow(pc, 1.5) - 3.38298) < 1e-3 && fabs(tc) < 1e-3, "Biot at B = %g", Bs[i]);
        }
    }

    printf("\n== 2. The Supplement's listed moduli (B = 100 mu, lambda_s = 2, alpha = 0.05)\n");
    printf("%-10s %-10s %14s %14s %14s %14s\n", "list", "reading", "imp theta/pi", "imp min", "paper theta/pi", "paper min");
    for (w = 0; w < 2; w++)
        for (t = 0; t < 2; t++) {
            lce_stab_moduli_paper(A, w, t, NULL);
            sweep2(A, 200, &t1, &e1, &t2, &e2);
            printf("%-10s %-10s %14.4f %14.6f %14.4f %14.6f\n", w ? "f_c=0.963" : "pure LCE", t ? "transposed" : "F_ij", t1 / PI, e1, t2 / PI, e2);
        }
    lce_stab_moduli_paper(A, LCE_STAB_PAPER_FC, 1, NULL);
    lce_stab_eval(&v, A, 0.327 * PI, LCE_STAB_NORM_PAPER, NULL);
    printf("f_c list, transposed, paper norm at 0.327 pi: %.6f (Supplement: -0.00009)\n", v);
    HARD(fabs(v + 0.00009) < 2e-5, "f_c list");
    lce_stab_moduli_paper(A, LCE_STAB_PAPER_LCE, 1, NULL);
    lce_stab_eval(&v, A, 0.35 * PI, LCE_STAB_NORM_PAPER, NULL);
    printf("pure list, transposed, paper norm at 0.35 pi: %.6f (Supplement: -0.239)\n", v);
    HARD(fabs(v + 0.239) < 1e-3, "pure LCE list");
    lce_stab_moduli_paper(A, LCE_STAB_PAPER_FC, 0, NULL);
    lce_stab_eval(&v, A, 0.327 * PI, LCE_STAB_NORM_PAPER, NULL);
    printf("f_c list, F_ij reading, paper norm at 0.327 pi: %.6f\n", v);
    lce_stab_moduli_paper(A, LCE_STAB_PAPER_LCE, 0, NULL);
    lce_stab_eval(&v, A, 0.35 * PI, LCE_STAB_NORM_PAPER, NULL);
    printf("pure list, F_ij reading, paper norm at 0.35 pi: %.6f\n", v);
    printf("free-top check of the list (S = A_ijij - A_ijji at F ~ I, F_ij reading): S_33 = A_1313 - A_1331 = %.4f,"
           " S_11 = A_2121 - A_1221 = %.4f (transposed reading: S_33 = %.4f)\n", 0.2121 - 0.2119, 0.0100 - 0.2117, 0.0100 - 0.2119);

    printf("\nsensitivity of the pure-LCE list to its small moduli A_2121 = A_3131 (listed 0.0100):\n");
    printf("%8s %-10s %14s %14s %14s %14s\n", "value", "reading", "imp theta/pi", "imp min", "paper theta/pi", "paper min");
    {
        static const double vals[5] = {0.0, 0.001, 0.005, 0.01, 0.02};
        for (k = 0; k < 5; k++)
            for (t = 0; t < 2; t++) {
                lce_stab_moduli_paper(A, LCE_STAB_PAPER_LCE, 0, NULL);
                A[27 * 1 + 9 * 0 + 3 * 1 + 0] = vals[k]; A[27 * 2 + 9 * 0 + 3 * 2 + 0] = vals[k];
                if (t) transpose(A);
                sweep2(A, 200, &t1, &e1, &t2, &e2);
                printf("%8.3f %-10s %14.4f %14.6f %14.4f %14.6g\n", vals[k], t ? "transposed" : "F_ij", t1 / PI, e1, t2 / PI, e2);
            }
    }

    printf("\n== 3. The transposed reading applied to NH-spont (B = 1e5): Biot's theta = 0 threshold is the same,\n"
           "   the oblique angles are not: at theta = pi/2 the antiplane impedance must be mu G_yy^1/2 G_zz^1/2 = mu lambda_s\n"
           "   (W = mu/2 tr(F G F^T), G = Ls^-2: u_x(y, z) costs mu lambda_s |grad u_x|^2 / 2)\n");
    nc.B = 1e5; nc.transpose = 0;
    nh_at(&nc, 2.3, A);
    lce_stab_eval(&v, A, 0.5 * PI, LCE_STAB_NORM_IMPEDANCE, NULL);
    printf("lambda_s = 2.3, theta = pi/2: F_ij reading %.6f (mu lambda_s = 2.3)", v);
    HARD(fabs(v - 2.3) < 1e-3, "antiplane impedance");
    nc.transpose = 1;
    nh_at(&nc, 2.3, A);
    lce_stab_eval(&v, A, 0.5 * PI, LCE_STAB_NORM_IMPEDANCE, NULL);
    printf("; transposed %.6f (= mu lambda_s^-2 = %.6f: the x-stretch's, wrong)\n", v, 1 / (2.3 * 2.3));
    nc.B = 1e5; nc.transpose = 1;
    so.steps = 30;
    if (lce_stab_find(&pc, &tc, nh_at, &nc, 1.05, 3.5, 1e-8, &so, NULL) == LCE_OK)
        printf("transposed moduli: threshold lambda_s = %.6f (ratio %.4f) at theta/pi = %.4f; F_ij reading: 2.25353 (3.38295)\n",
               pc, pow(pc, 1.5), tc / PI);
    else {
        double g1, g2;
        nh_at(&nc, 1.05, A); lce_stab_sweep(&t1, &g1, NULL, A, &so, NULL);
        nh_at(&nc, 3.5, A); lce_stab_sweep(&t2, &g2, NULL, A, &so, NULL);
        printf("transposed moduli: no sign change in [1.05, 3.5] (min eig %.4f, %.4f)\n", g1, g2);
    }

    printf("\n== 4. Relaxed LCE through the table (exact seeded re-minimisation, B = 100)\n");
    {
        const char *tp = getenv("LCE_STAB_TABLE");
        lce_table_t *tab = NULL;
        char err[256];
        if (!tp) tp = "data/r2_ls2_a0.05.lcet";
        if (lce_tab_load(&tab, tp, err, sizeof err) != LCE_OK) {
            printf("table %s not loaded (%s): skipped\n", tp, err);
        } else {
            lce_stab_fd_stats_t fs;
            lce_stab_base_stats_t bs;
            double g, P[81];
            static const int show[15][2] = {{0, 0}, {0, 4}, {0, 8}, {1, 1}, {1, 3}, {2, 2}, {2, 6}, {3, 3}, {4, 4},
                                            {4, 8}, {5, 5}, {5, 7}, {6, 6}, {7, 7}, {8, 8}};
            mixctx mc;
            lce_stab_moduli_paper(P, LCE_STAB_PAPER_LCE, 0, NULL);
            if (lce_stab_relaxed_moduli(A, &g, tab, 1.0, 100.0, 1.0, NULL, &fs, &bs) != LCE_OK) { printf("FAIL: moduli\n"); fails++; }
            printf("pure LCE base state gamma = %.7f (Supplement -0.0006792), |P z| = %.1e; FD error %.1e, removed by symmetry %.1e\n",
                   g, bs.residual, fs.err_est, fs.sym_removed);
            printf("%8s %12s %12s\n", "A_ijkl", "ours", "Supplement");
            for (k = 0; k < 15; k++) {
                int ij = show[k][0], kl = show[k][1];
                printf("    %d%d%d%d %12.5f %12.5f\n", ij / 3 + 1, ij % 3 + 1, kl / 3 + 1, kl % 3 + 1, A[9 * ij + kl], P[9 * ij + kl]);
            }
            printf("pure LCE, impedance norm:");
            for (k = 0; k <= 10; k++) { lce_stab_eval(&v, A, k * 0.05 * PI, LCE_STAB_NORM_IMPEDANCE, NULL); printf(" %.4f", v); }
            printf("  (theta/pi = 0, 0.05, .., 0.5)\n");
            {
                int bad = 0;
                for (k = 1; k < 100; k++) { lce_stab_eval(&v, A, k * 0.005 * PI, LCE_STAB_NORM_IMPEDANCE, NULL); if (!(v < 0)) bad++; }
                printf("oblique angles (0, pi/2) with min eig >= 0: %d of 99\n", bad);
                HARD(bad == 0, "pure LCE unstable at every oblique angle");
            }
            sweep2(A, 200, &t1, &e1, &t2, &e2);
            printf("pure LCE most unstable: impedance theta/pi = %.4f (%.5f); paper norm theta/pi = %.4f (%.5g, ill-posed: modes parallel)\n",
                   t1 / PI, e1, t2 / PI, e2);
            for (k = 0; k < 3; k++) {
                static const double eps[3] = {0.005, 0.01, 0.02};
                double Ae[81];
                memcpy(Ae, A, sizeof Ae);
                Ae[27 * 1 + 9 * 0 + 3 * 1 + 0] = eps[k]; Ae[27 * 2 + 9 * 0 + 3 * 2 + 0] = eps[k];
                sweep2(Ae, 200, &t1, &e1, &t2, &e2);
                printf("  ours with A_2121 = A_3131 = %.3f: impedance %.4f pi (%.5f), paper %.4f pi (%.5f)", eps[k], t1 / PI, e1, t2 / PI, e2);
                transpose(Ae);
                sweep2(Ae, 200, &t1, &e1, &t2, &e2);
                printf("; transposed: impedance %.4f pi (%.5f), paper %.4f pi (%.5f)\n", t1 / PI, e1, t2 / PI, e2);
            }
            mc.t = tab; mc.transpose = 0;
            so.steps = 50;
            {
                static const double hs[3] = {1e-3, 1e-4, 1e-5};
                for (k = 0; k < 3; k++) {
                    mc.h = hs[k];
                    if (lce_stab_find(&pc, &tc, mix_at, &mc, 0.9, 1.0, 1e-6, &so, NULL) != LCE_OK) { printf("FAIL: f_c\n"); fails++; continue; }
                    printf("mixture f_c = %.6f at theta/pi = %.4f (h = %.0e; Supplement 0.963)\n", pc, tc / PI, hs[k]);
                    if (k == 1) HARD(fabs(pc - 0.963) < 0.01, "f_c within 0.01");
                }
            }
            mc.h = 1e-4; mc.transpose = 1;
            if (lce_stab_find(&t1, &t2, mix_at, &mc, 0.9, 1.0, 1e-6, &so, NULL) == LCE_OK)
                printf("our moduli in the transposed reading (the Supplement's equations): f_c = %.6f at theta/pi = %.4f"
                       " (Supplement: 0.963 at 0.327 pi)\n", t1, t2 / PI);
            mc.transpose = 0;
            mix_at(&mc, pc + 1e-4, A);
            sweep2(A, 200, &t1, &e1, &t2, &e2);
            printf("just above f_c (f = f_c + 1e-4): impedance %.4f pi (%.3g), paper %.4f pi (%.3g)\n", t1 / PI, e1, t2 / PI, e2);
            mix_at(&mc, 0.95, A);
            sweep2(A, 200, &t1, &e1, &t2, &e2);
            printf("f = 0.95: impedance min %.5f at %.4f pi; paper min %.3g at %.4f pi\n", e1, t1 / PI, e2, t2 / PI);
            HARD(e1 > 0, "f = 0.95 stable");
            mix_at(&mc, 1.0, A);
            printf("\n== 5. singular pencil of the pure relaxed LCE: isotropic regularisation delta (relative)\n");
            for (k = 0; k < 5; k++) {
                static const double dl[5] = {1e-4, 1e-6, 1e-8, 1e-10, 0};
                double Ar[81];
                int a, b;
                memcpy(Ar, A, sizeof Ar);
                for (a = 0; a < 3; a++) for (b = 0; b < 3; b++) Ar[27 * a + 9 * b + 3 * a + b] += dl[k] * 100.16;
                printf("delta %6.0e:", dl[k]);
                for (i = 0; i <= 5; i++) { lce_stab_info_t in; lce_stab_eval(&v, Ar, i * 0.1 * PI, LCE_STAB_NORM_IMPEDANCE, &in); printf(" %.6f%s", v, in.regularized > 0 ? "*" : ""); }
                printf("\n");
            }
            printf("(* = regularised inside lce_stab_eval; theta/pi = 0, 0.1, .., 0.5)\n");
            lce_tab_free(tab);
        }
    }

    printf("\n== 6. driver errors (exit status must be nonzero, message on stderr)\n");
    {
        static const char *cmds[6] = {"./bin/lce-stab --law bogus", "./bin/lce-stab --law r2",
                                      "./bin/lce-stab --law r2 --table /nonexistent.lcet", "./bin/lce-stab --theta-steps x",
                                      "./bin/lce-stab --frobnicate 1", "./bin/lce-stab --law nh-spont --find f"};
        for (k = 0; k < 6; k++) {
            char buf[512];
            int rc;
            snprintf(buf, sizeof buf, "%s > /dev/null 2>&1", cmds[k]);
            rc = system(buf);
            printf("%-55s exit %d\n", cmds[k], rc);
            HARD(rc != 0, "%s", cmds[k]);
        }
    }
    printf("\n%s (%d hard failures)\n", fails ? "FAILED" : "ok", fails);
    return fails ? 1 : 0;
}
