/* Benchmark of the relaxed law's evaluation routes (make bench): what accuracy costs in time.
   Usage: build/bench_smooth [TABLE.lcet [SMOOTH.lces]]
   Routes: the table's cubic (Catmull-Rom) and multilinear interpolation over (t, L3, theta, phi),
   the smooth spline over invariants (lce.h section 7.6), exact re-minimisation (lce_tab_exact).
   1. accuracy at 300 held-out F (L3 <= 3.9, random t and frames; bench_relax's set) against the
      exact re-minimised W and P; stress = dW/dF by central differences of lce_law_pk1 energies
      (bulk 100) at 300 random F (stretches 0.6-1.6, random frames, 10% within 1e-3 of I)
   2. cost of energy + PK1 through lce_law_pk1 with the bulk wrapper (B = 100 mu), one thread,
      against the generic NH-spont call in the same run
   3. FEM tet updates (lce_fem_forces: energy + PK1 + force scatter) with the R2 law, 1 and 2
      threads, against NH-spont through lce_law_pk1 */
#define _POSIX_C_SOURCE 200809L
#define LCE_IMPLEMENTATION
#include "lce.h"
#include <time.h>
#ifdef _OPENMP
#include <omp.h>
#endif

/* wall clock; and the calling thread's CPU time (one-thread costs: the machine is shared, CPU
   time does not count the time slices other processes took) */
static double now_s(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}
static double cpu_s(void)
{
    struct timespec t;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}
static void set_threads(int n)
{
#ifdef _OPENMP
    omp_set_num_threads(n);
#else
    (void)n;
#endif
}

#define NHELD 300
static double heldF[NHELD][9], heldW[NHELD], heldP[NHELD][9], fdF[NHELD][9];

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
/* deviatoric part (the wrapper keeps only it): P - (P:F)/3 F^-T */
static void dev(double D[9], const double P[9], const double F[9])
{
    double Fi[9], pf = lce_m3_ddot(P, F) / 3;
    int i;
    lce_m3_inv(Fi, F);
    for (i = 0; i < 9; i++) D[i] = P[i] - pf * Fi[3 * (i % 3) + i / 3];
}

enum { R_CUBIC, R_LINEAR, R_SMOOTH, R_EXACT, NR };
static const char *rname[NR] = {"cubic (t, L3, theta, phi)", "linear (t, L3, theta, phi)",
                                "smooth spline (invariants)", "exact re-minimisation"};

typedef struct route { lce_table_t *t; lce_tab_smooth_t *s; int r; } route;
static lce_result route_eval(const lce_table_t *t, const lce_tab_smooth_t *s, int r, const double F[9],
                             double *W, double P[9])
{
    if (r == R_SMOOTH) return lce_tab_smooth_eval(s, NULL, F, W, P);
    if (r == R_EXACT) return lce_tab_exact(t, NULL, F, NULL, W, P, NULL, NULL);
    lce_tab_set_interp((lce_table_t *)t, r == R_CUBIC);
    return lce_tab_eval(t, NULL, F, W, P, NULL);
}
static void material(lce_material_t *m, lce_table_t *t, lce_tab_smooth_t *s, int r)
{
    *m = lce_material_default(LCE_LAW_R2);
    if (r == R_SMOOTH) lce_tab_smooth_material(m, s, NULL);
    else {
        lce_tab_set_interp(t, r == R_CUBIC);
        lce_tab_material(m, t, r == R_EXACT);
    }
    m->bulk = 100;
}

/* ns per tet, best of 3 batches: wall time, and (cpu != NULL, one thread) CPU time */
static double time_forces(lce_fem_t *fem, const lce_material_t *m, int reps, double *cpu)
{
    double best = 1e300, bc = 1e300, E;
    int b, i;
    lce_fem_forces(fem, m, fem->u, fem->f, &E);
    for (b = 0; b < 3; b++) {
        double t0 = now_s(), c0 = cpu_s(), tt, tc;
        for (i = 0; i < reps; i++) lce_fem_forces(fem, m, fem->u, fem->f, &E);
        tt = (now_s() - t0) / reps / (double)fem->ntets * 1e9;
        tc = (cpu_s() - c0) / reps / (double)fem->ntets * 1e9;
        if (tt < best) best = tt;
        if (tc < bc) bc = tc;
    }
    if (cpu) *cpu = bc;
    return best;
}

int main(int argc, char **argv)
{
    const char *tpath = argc > 1 ? argv[1] : "data/r2_ls2_a0.05.lcet";
    const char *spath = argc > 2 ? argv[2] : "data/r2_ls2_a0.05.lces";
    lce_table_t *t = NULL;
    lce_tab_smooth_t *s = NULL;
    char err[512];
    lce_rng_t rng;
    int k, r, i;
    double cost[NR + 1], eWm[NR], eWx[NR], ePm[NR], ePx[NR], fdm[NR], fd95[NR], fdx[NR], chk = 0;
    double wherePx[NR][4];
    FILE *la;
    if (lce_tab_load(&t, tpath, err, sizeof err) != LCE_OK) { printf("%s\n", err); return 1; }
    if (lce_tab_smooth_load(&s, spath, t, err, sizeof err) != LCE_OK) {
        printf("%s (build it: bin/lce-smooth %s -o %s)\n", err, tpath, spath);
        return 1;
    }
    set_threads(1);
    la = fopen("/proc/loadavg", "r");
    if (la) {
        char buf[128];
        if (fgets(buf, sizeof buf, la)) printf("load average at start: %s", buf);
        fclose(la);
    }
    lce_rng_seed(&rng, 31337);
    for (k = 0; k < NHELD; k++) random_iso(heldF[k], &rng, 3.9);
    for (k = 0; k < NHELD; k++) lce_tab_exact(t, NULL, heldF[k], NULL, &heldW[k], heldP[k], NULL, NULL);
    lce_rng_seed(&rng, 4242);
    for (k = 0; k < NHELD; k++) random_F(fdF[k], &rng);

    /* 1. accuracy */
    for (r = 0; r < NR; r++) {
        double e[NHELD];
        lce_material_t m;
        eWm[r] = eWx[r] = ePm[r] = ePx[r] = 0;
        for (k = 0; k < NHELD; k++) {
            double W = 0, P[9], D[9], Dx[9], d = 0, nx = 0, ew;
            if (r == R_EXACT) { W = heldW[k]; memcpy(P, heldP[k], sizeof P); }
            else route_eval(t, s, r, heldF[k], &W, P);
            ew = fabs(W - heldW[k]) / heldW[k];
            eWm[r] += ew / NHELD;
            if (ew > eWx[r]) eWx[r] = ew;
            dev(D, P, heldF[k]);
            dev(Dx, heldP[k], heldF[k]);
            for (i = 0; i < 9; i++) { d += (D[i] - Dx[i]) * (D[i] - Dx[i]); nx += heldP[k][i] * heldP[k][i]; }
            d = sqrt(d / nx);
            ePm[r] += d / NHELD;
            if (d > ePx[r]) {
                double L[3];
                ePx[r] = d;
                lce_inv_decompose(heldF[k], NULL, wherePx[r], L, NULL, NULL);
            }
        }
        /* stress vs central differences of the law's energy (bulk 100 wrapper) */
        material(&m, t, s, r);
        for (k = 0; k < NHELD; k++) {
            double W, P[9], em = 0, h = 1e-6;
            if (r == R_EXACT) { e[k] = 0; continue; } /* (a seeded FD of the exact route: see lce-stab) */
            lce_law_pk1(&m, fdF[k], &W, P, NULL);
            for (i = 0; i < 9; i++) {
                double Fp[9], Fm[9], Wp, Wm;
                memcpy(Fp, fdF[k], sizeof Fp); memcpy(Fm, fdF[k], sizeof Fm);
                Fp[i] += h; Fm[i] -= h;
                lce_law_energy(&m, Fp, &Wp);
                lce_law_energy(&m, Fm, &Wm);
                if (fabs((Wp - Wm) / (2 * h) - P[i]) > em) em = fabs((Wp - Wm) / (2 * h) - P[i]);
            }
            e[k] = em / lce_m3_norm(P);
        }
        qsort(e, NHELD, sizeof e[0], cmp_d);
        fdm[r] = e[NHELD / 2]; fd95[r] = e[(95 * NHELD) / 100]; fdx[r] = e[NHELD - 1];
    }

    /* 2. cost: energy + PK1 through lce_law_pk1 with the wrapper, one thread */
    {
        lce_material_t m;
        int n, q, rep;
        for (r = 0; r <= NR; r++) {
            double best = 1e300;
            if (r == NR) { m = lce_material_default(LCE_LAW_NH_SPONT); m.bulk = 100; }
            else material(&m, t, s, r);
            n = r == R_EXACT ? 60 : r == NR || r == R_SMOOTH ? 600000 : 100000;
            for (rep = 0; rep < (r == R_EXACT ? 1 : 3); rep++) {
                double t0 = cpu_s(), W, P[9];
                for (q = 0; q < n; q++) {
                    lce_law_pk1(&m, heldF[q % NHELD], &W, P, NULL);
                    chk += W + P[4];
                }
                t0 = (cpu_s() - t0) / n;
                if (t0 < best) best = t0;
            }
            cost[r] = best;
        }
    }

    printf("\nR2 law (lambda_s 2, alpha 0.05), routes: accuracy against exact re-minimisation at %d held-out F,\n"
           "stress = dW/dF by central differences (h = 1e-6) of lce_law_pk1 energies (bulk 100) at %d random F,\n"
           "cost of energy + PK1 through lce_law_pk1 with the wrapper (one thread, CPU time, best of 3)\n", NHELD, NHELD);
    printf("%-28s %10s %8s %10s %10s %10s %10s %10s %10s %10s\n", "route", "ns/eval", "x NH", "W mean", "W max",
           "P mean", "P max", "FD median", "FD 95th", "FD max");
    for (r = 0; r < NR; r++) {
        if (r == R_EXACT)
            printf("%-28s %10.0f %8.0f %10s %10s %10s %10s %10s %10s %10s\n", rname[r], 1e9 * cost[r],
                   cost[r] / cost[NR], "(ref)", "(ref)", "(ref)", "(ref)", "-", "-", "-");
        else
            printf("%-28s %10.0f %8.2f %10.2e %10.2e %10.2e %10.2e %10.2e %10.2e %10.2e\n", rname[r], 1e9 * cost[r],
                   cost[r] / cost[NR], eWm[r], eWx[r], ePm[r], ePx[r], fdm[r], fd95[r], fdx[r]);
    }
    printf("%-28s %10.0f %8.2f\n", "nh-spont (generic pk1)", 1e9 * cost[NR], 1.0);
    printf("  W: |W - W_exact| / W_exact; P: |dev(P - P_exact)| / |P_exact| (Frobenius); FD: max_ij |FD - P_ij| / |P|\n");
    for (r = 0; r < R_EXACT; r++)
        printf("  largest P error of %-26s at t %.3f L3 %.3f theta %.3f phi %.3f\n", rname[r], wherePx[r][0],
               wherePx[r][1], wherePx[r][2], wherePx[r][3]);
    printf("  smooth / cubic cost %.3f; smooth / nh-spont %.2f (targets: <= 300 ns, <= 3x nh-spont)\n",
           cost[R_SMOOTH] / cost[R_CUBIC], cost[R_SMOOTH] / cost[NR]);

    /* 3. FEM */
    {
        lce_fem_t fem;
        lce_fem_mesh_options_t o = lce_fem_mesh_options_default();
        int c, th;
        printf("\nFEM tet updates (energy + PK1 + force scatter, bulk 100, nodal J), mesh 24x24x8 nodes, ns per tet\n");
        printf("   %-36s %12s %12s %12s %10s %14s\n", "law / route", "1 th (CPU)", "1 th (wall)", "2 th (wall)", "speedup",
               "Mtet/s (2 th)");
        o.L[0] = 0.5; o.L[1] = 0.5; o.L[2] = 0.1; o.n[0] = 24; o.n[1] = 24; o.n[2] = 8;
        for (c = 0; c < 3; c++) {
            lce_material_t m;
            double tt[2], tc;
            const char *nm = c == 0 ? "nh-spont via lce_law_pk1" : c == 1 ? "R2 cubic (lce_tab_material)" : "R2 smooth (lce_tab_smooth_material)";
            if (c == 0) { m = lce_material_default(LCE_LAW_NH_SPONT); m.bulk = 100; }
            else material(&m, t, s, c == 1 ? R_CUBIC : R_SMOOTH);
            lce_fem_create(&fem, &o);
            lce_rng_seed(&rng, 1);
            lce_fem_perturb(&fem, 0.05 * fem.h[2], &rng);
            lce__fem_generic_only = c == 0;
            for (th = 1; th <= 2; th++) { set_threads(th); tt[th - 1] = time_forces(&fem, &m, c == 1 ? 1 : 5, th == 1 ? &tc : NULL); }
            lce__fem_generic_only = 0;
            printf("   %-36s %9.1f ns %9.1f ns %9.1f ns %9.2fx %14.2f\n", nm, tc, tt[0], tt[1], tt[0] / tt[1], 1e3 / tt[1]);
            lce_fem_free(&fem);
        }
        printf("   target: R2 <= 400 ns per tet on one thread (wall times include other processes' time slices)\n");
    }
    la = fopen("/proc/loadavg", "r");
    if (la) {
        char buf[128];
        if (fgets(buf, sizeof buf, la)) printf("load average at end: %s", buf);
        fclose(la);
    }
    printf("(checksum %.6g)\n", chk);
    lce_tab_smooth_free(s);
    lce_tab_free(t);
    return 0;
}
