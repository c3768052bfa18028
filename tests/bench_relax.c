/* Benchmarks of the relaxation tables (make bench): what accuracy costs in time.
   Usage: build/bench_relax [--full] [REFERENCE_TABLE]
     --full   also build the full default R2 table (11 x 31 x 11 x 11) on 2 threads and report its
              build time (about 5 minutes on 2 cores)
   1. Grid density and optimiser effort (fast route with few/default/many starts, with and
      without propagation, and the SI pipeline) against: build time, the energy at the grid nodes
      relative to the lowest found by any configuration, and the energy error of the cubic and
      linear interpolants at held-out random deformations re-minimised exactly (lce_tab_exact
      seeded from the reference table and from the table under test; the lower one counts).
   2. Cost of one evaluation: cubic and linear interpolation, exact re-minimisation. */
#define LCE_IMPLEMENTATION
#include "lce.h"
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

#define NHELD 300
static double heldF[NHELD][9], heldW[NHELD];

static void random_iso(double F[9], lce_rng_t *r, double l3max)
{
    double R1[9], R2[9], D[9] = {0}, T[9], L3, L1;
    L3 = 1 + (l3max - 1) * lce_rng_uniform(r);
    L1 = lce_inv_l1_from_t(lce_rng_uniform(r), L3);
    D[0] = L1; D[4] = 1 / (L1 * L3); D[8] = L3;
    lce_m3_rot_random(R1, r);
    lce_m3_rot_random(R2, r);
    lce_m3_mul(T, R1, D);
    lce_m3_mul(F, T, R2);
}

typedef struct cfg { const char *name; int n[4]; int method, starts, starts1, sweeps, sa, pstarts; } cfg;

int main(int argc, char **argv)
{
    const char *refpath = "data/r2_ls2_a0.05.lcet";
    lce_table_t *ref = NULL;
    char err[512];
    int full = 0, a, k, c;
    lce_rng_t rng;
    cfg C[] = {
        {"fast  5x11x5x5    starts 2/2  no prop", {5, 11, 5, 5}, LCE_TAB_FAST, 2, 2, 0, 0, 0},
        {"fast  5x11x5x5    starts 2/2  prop", {5, 11, 5, 5}, LCE_TAB_FAST, 2, 2, 30, 0, 0},
        {"fast  5x11x5x5    starts 8/8  prop (default)", {5, 11, 5, 5}, LCE_TAB_FAST, 8, 8, 30, 0, 0},
        {"fast  5x11x5x5    starts 24/16 prop", {5, 11, 5, 5}, LCE_TAB_FAST, 24, 16, 30, 0, 0},
        {"paper 5x11x5x5    SA 20000 + 30 CG, SI only", {5, 11, 5, 5}, LCE_TAB_PAPER, 0, 0, 0, 20000, 30},
        {"paper 5x11x5x5    SA 20000 + 30 CG, +R2 prop", {5, 11, 5, 5}, LCE_TAB_PAPER, 0, 0, 30, 20000, 30},
        {"fast  7x16x7x7    starts 8/8  prop", {7, 16, 7, 7}, LCE_TAB_FAST, 8, 8, 30, 0, 0},
    };
    int nc = (int)(sizeof C / sizeof C[0]);
    lce_table_t *tabs[16];
    double btime[16];
    for (a = 1; a < argc; a++) {
        if (!strcmp(argv[a], "--full")) full = 1;
        else refpath = argv[a];
    }
    if (lce_tab_load(&ref, refpath, err, sizeof err) != LCE_OK) {
        printf("no reference table (%s): held-out points are seeded from the tables under test only\n", err);
        ref = NULL;
    }
    if (full) {
        lce_tab_options_t o = lce_tab_options_default();
        lce_tab_stats_t st;
        lce_table_t *t = NULL;
        double t0 = wall();
        o.threads = 2;
        lce_tab_build(&t, &o, &st);
        printf("FULL default R2 table (11 x 31 x 11 x 11, lambda_s 2, alpha 0.05) on 2 threads: %.1f s"
               " (%ld points, %d sweeps)\n", wall() - t0, st.points, st.sweeps);
        lce_tab_save(t, "build/bench_full.lcet");
        lce_tab_free(t);
    } else if (ref) {
        lce_tab_info_t in;
        lce_tab_get_info(ref, &in);
        printf("reference table %s: recorded build time %.1f s (0 = not recorded; run with --full to measure)\n",
               refpath, in.build_seconds);
    }
    /* held-out deformations (L3 <= 3.9 so that every table covers them) */
    lce_rng_seed(&rng, 31337);
    for (k = 0; k < NHELD; k++) random_iso(heldF[k], &rng, 3.9);
    /* builds */
    for (c = 0; c < nc; c++) {
        lce_tab_options_t o = lce_tab_options_default();
        double t0;
        memcpy(o.n, C[c].n, sizeof o.n);
        o.method = C[c].method;
        o.starts = C[c].starts; o.starts1 = C[c].starts1;
        o.max_sweeps = C[c].sweeps;
        if (C[c].sa) o.sa_evals = C[c].sa;
        if (C[c].pstarts) o.paper_starts = C[c].pstarts;
        o.threads = 2;
        tabs[c] = NULL;
        t0 = wall();
        lce_tab_build(&tabs[c], &o, NULL);
        btime[c] = wall() - t0;
        fprintf(stderr, "built %s in %.1f s\n", C[c].name, btime[c]);
    }
    /* reference energies at the held-out points: exact re-minimisation seeded from every table */
    for (k = 0; k < NHELD; k++) {
        double W, best = HUGE_VAL;
        if (ref) { lce_tab_exact(ref, NULL, heldF[k], NULL, &W, NULL, NULL, NULL); best = W; }
        for (c = 0; c < nc; c++) {
            lce_tab_exact(tabs[c], NULL, heldF[k], NULL, &W, NULL, NULL, NULL);
            if (W < best) best = W;
        }
        heldW[k] = best;
    }
    printf("\naccuracy / time (lambda_s 2, alpha 0.05, 2 threads; energies in units of mu)\n");
    printf("%-44s %8s %12s %12s %12s %12s %12s\n", "configuration", "build s", "node dW mean", "node dW max",
           "cubic mean", "cubic max", "linear mean");
    for (c = 0; c < nc; c++) {
        double nm = 0, nx = 0, cm = 0, cx = 0, lm = 0, lx = 0;
        long i, np, cnt = 0;
        lce_tab_info_t in;
        lce_tab_get_info(tabs[c], &in);
        np = in.points;
        /* node energies against the lowest of all same-grid configurations */
        for (i = 0; i < np; i++) {
            lce_tab_point_t p, q;
            double lo;
            int d;
            lce_tab_get_point(tabs[c], i, &p);
            lo = p.W;
            for (d = 0; d < nc; d++) {
                if (memcmp(C[d].n, C[c].n, sizeof C[c].n)) continue;
                lce_tab_get_point(tabs[d], i, &q);
                if (q.W < lo) lo = q.W;
            }
            nm += (p.W - lo); cnt++;
            if (p.W - lo > nx) nx = p.W - lo;
        }
        nm /= cnt;
        for (k = 0; k < NHELD; k++) {
            double W = 0, e;
            lce_tab_set_interp(tabs[c], 1);
            lce_tab_eval(tabs[c], NULL, heldF[k], &W, NULL, NULL);
            e = fabs(W - heldW[k]) / heldW[k];
            cm += e / NHELD; if (e > cx) cx = e;
            lce_tab_set_interp(tabs[c], 0);
            lce_tab_eval(tabs[c], NULL, heldF[k], &W, NULL, NULL);
            e = fabs(W - heldW[k]) / heldW[k];
            lm += e / NHELD; if (e > lx) lx = e;
        }
        lce_tab_set_interp(tabs[c], 1);
        printf("%-44s %8.1f %12.2e %12.2e %12.2e %12.2e %12.2e\n", C[c].name, btime[c], nm, nx, cm, cx, lm);
    }
    if (ref) {
        double cm = 0, cx = 0, lm = 0, lx = 0;
        for (k = 0; k < NHELD; k++) {
            double W = 0, e;
            lce_tab_set_interp(ref, 1);
            lce_tab_eval(ref, NULL, heldF[k], &W, NULL, NULL);
            e = fabs(W - heldW[k]) / heldW[k]; cm += e / NHELD; if (e > cx) cx = e;
            lce_tab_set_interp(ref, 0);
            lce_tab_eval(ref, NULL, heldF[k], &W, NULL, NULL);
            e = fabs(W - heldW[k]) / heldW[k]; lm += e / NHELD; if (e > lx) lx = e;
        }
        lce_tab_set_interp(ref, 1);
        printf("%-44s %8s %12s %12s %12.2e %12.2e %12.2e   (linear max %.2e)\n", "reference 11x31x11x11 (default)", "-", "-", "-",
               cm, cx, lm, lx);
    }
    /* cost per evaluation */
    {
        lce_table_t *t = ref ? ref : tabs[2];
        int n = 200000, i;
        double t0, s = 0, W, P[9], tc, tl, tx;
        lce_tab_set_interp(t, 1);
        t0 = wall();
        for (i = 0; i < n; i++) { lce_tab_eval(t, NULL, heldF[i % NHELD], &W, P, NULL); s += W; }
        tc = (wall() - t0) / n;
        lce_tab_set_interp(t, 0);
        t0 = wall();
        for (i = 0; i < n; i++) { lce_tab_eval(t, NULL, heldF[i % NHELD], &W, P, NULL); s += W; }
        tl = (wall() - t0) / n;
        lce_tab_set_interp(t, 1);
        t0 = wall();
        for (i = 0; i < 200; i++) { lce_tab_exact(t, NULL, heldF[i % NHELD], NULL, &W, P, NULL, NULL); s += W; }
        tx = (wall() - t0) / 200;
        printf("\ncost per evaluation (energy + stress, one thread): cubic %.2f us, linear %.2f us, exact %.2f ms"
               "  (checksum %.3f)\n", 1e6 * tc, 1e6 * tl, 1e3 * tx, s);
    }
    for (c = 0; c < nc; c++) lce_tab_free(tabs[c]);
    lce_tab_free(ref);
    return 0;
}
