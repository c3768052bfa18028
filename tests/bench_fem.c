/* Benchmarks of section 8 (finite elements):
   1. tetrahedron updates (energy + stress + force scatter) per second, NH and W_NI, 1 and 2 threads
   2. what limits the NH kernel (J^-1/3 by pow, cbrt, or the series + Halley steps)
   3. FIRE against damped dynamics: steps and time to the same equilibrium energy
   4. mesh convergence: energy per volume of the creased NH slab at lambda_s = 2.42 against nz */
#define _POSIX_C_SOURCE 200809L
#define LCE_IMPLEMENTATION
#include "../lce.h"
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#ifdef _OPENMP
#include <omp.h>
#endif

static double now_s(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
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

static lce_fem_mesh_options_t mesh(double Lx, double Ly, double Lz, int nx, int ny, int nz)
{
    lce_fem_mesh_options_t o = lce_fem_mesh_options_default();
    o.L[0] = Lx; o.L[1] = Ly; o.L[2] = Lz; o.n[0] = nx; o.n[1] = ny; o.n[2] = nz;
    return o;
}

/* ns per tet update, best of 3 batches */
static double time_forces(lce_fem_t *fem, const lce_material_t *m, int reps)
{
    double best = 1e300, E;
    int b, i;
    lce_fem_forces(fem, m, fem->u, fem->f, &E);
    for (b = 0; b < 3; b++) {
        double t0 = now_s(), t;
        for (i = 0; i < reps; i++) lce_fem_forces(fem, m, fem->u, fem->f, &E);
        t = (now_s() - t0) / reps / (double)fem->ntets * 1e9;
        if (t < best) best = t;
    }
    return best;
}

static void bench_tets(void)
{
    lce_fem_t fem;
    lce_fem_mesh_options_t o = mesh(0.5, 0.5, 0.1, 60, 60, 16);
    lce_rng_t rng;
    struct { const char *name; lce_material_t m; int generic, vol, reps, scalar; } cs[10];
    int c, nc = 0, th;
    memset(cs, 0, sizeof cs);
    cs[nc].name = "nh-spont (inlined kernel), nodal J"; cs[nc].m = lce_material_default(LCE_LAW_NH_SPONT); cs[nc].generic = 0; cs[nc].vol = 0; cs[nc].reps = 10; nc++;
    cs[nc].name = "nh-spont (inlined kernel), element J"; cs[nc].m = lce_material_default(LCE_LAW_NH_SPONT); cs[nc].generic = 0; cs[nc].vol = 1; cs[nc].reps = 10; nc++;
#ifdef LCE__FEM_V2
    cs[nc].name = "nh-spont (scalar kernel), nodal J"; cs[nc].m = lce_material_default(LCE_LAW_NH_SPONT); cs[nc].generic = 0; cs[nc].vol = 0; cs[nc].reps = 10; cs[nc].scalar = 1; nc++;
#endif
    cs[nc].name = "nh-spont via lce_law_pk1, nodal J"; cs[nc].m = lce_material_default(LCE_LAW_NH_SPONT); cs[nc].generic = 1; cs[nc].vol = 0; cs[nc].reps = 5; nc++;
    cs[nc].name = "ni (inlined kernel), nodal J"; cs[nc].m = lce_material_default(LCE_LAW_NI); cs[nc].generic = 0; cs[nc].vol = 0; cs[nc].reps = 3; nc++;
    cs[nc].name = "ni (inlined kernel), element J"; cs[nc].m = lce_material_default(LCE_LAW_NI); cs[nc].generic = 0; cs[nc].vol = 1; cs[nc].reps = 3; nc++;
    cs[nc].name = "ni via lce_law_pk1, nodal J"; cs[nc].m = lce_material_default(LCE_LAW_NI); cs[nc].generic = 1; cs[nc].vol = 0; cs[nc].reps = 3; nc++;
    printf("1. tet updates (energy + PK1 + force scatter), mesh 60x60x16 nodes = %d tets (wall time, best of 3)\n", 6 * 60 * 60 * 15);
    printf("   %-40s %12s %12s %10s %14s\n", "law / path", "1 thread", "2 threads", "speedup", "Mtet/s (2 th)");
    for (c = 0; c < nc; c++) {
        double t[2];
        o.volumetric = cs[c].vol;
        lce_fem_create(&fem, &o);
        lce_rng_seed(&rng, 1);
        lce_fem_perturb(&fem, 0.05 * fem.h[2], &rng);
        cs[c].m.bulk = 100; cs[c].m.lambda_s = 1.8;
        lce__fem_generic_only = cs[c].generic;
#ifdef LCE__FEM_V2
        lce__fem_scalar_only = cs[c].scalar;
#endif
        for (th = 1; th <= 2; th++) { set_threads(th); t[th - 1] = time_forces(&fem, &cs[c].m, cs[c].reps); }
        lce__fem_generic_only = 0;
#ifdef LCE__FEM_V2
        lce__fem_scalar_only = 0;
#endif
        printf("   %-40s %9.1f ns %9.1f ns %9.2fx %14.1f\n", cs[c].name, t[0], t[1], t[0] / t[1], 1e3 / t[1]);
        lce_fem_free(&fem);
    }
    set_threads(2);
    printf("   targets (1 thread): NH <= 20 ns, W_NI <= 100 ns per tet\n");
}

static void bench_cbrt(void)
{
    enum { N = 4096 };
    static double J[N];
    double acc = 0, t0, tp, tc, ts;
    int i, r;
    lce_rng_t rng;
    lce_rng_seed(&rng, 2);
    for (i = 0; i < N; i++) J[i] = 1.0 + 0.02 * (lce_rng_uniform(&rng) - 0.5);
    t0 = now_s(); for (r = 0; r < 500; r++) for (i = 0; i < N; i++) acc += pow(J[i], -2.0 / 3.0);
    tp = (now_s() - t0) / (500.0 * N) * 1e9;
    t0 = now_s(); for (r = 0; r < 500; r++) for (i = 0; i < N; i++) { double c = 1.0 / cbrt(J[i]); acc += c * c; }
    tc = (now_s() - t0) / (500.0 * N) * 1e9;
    t0 = now_s(); for (r = 0; r < 500; r++) for (i = 0; i < N; i++) { double c = lce__fem_invcbrt(J[i]); acc += c * c; }
    ts = (now_s() - t0) / (500.0 * N) * 1e9;
    printf("\n2. J^-2/3 (throughput, independent J): pow %.1f ns, 1/cbrt %.1f ns, series + Halley %.1f ns (checksum %.3f)\n",
           tp, tc, ts, acc / (1500.0 * N));
}

/* relax from the reference state at lambda_s with the given method; report steps, time, energy */
static void relax_run(const char *what, lce_fem_mesh_options_t o, lce_material_t m, lce_fem_method meth,
                      double ftol, int creased, double *E, long *steps, double *sec)
{
    lce_fem_t fem;
    lce_fem_solve_options_t so = lce_fem_solve_options_default();
    lce_fem_stats_t st;
    lce_rng_t rng;
    double t0;
    lce_result r;
    lce_fem_create(&fem, &o);
    lce_rng_seed(&rng, 4);
    so.ftol = ftol; so.max_steps = 400000;
    if (creased) {
        /* start both methods from the same creased state (FIRE at 2.42), then load to 2.5 */
        lce_material_t m0 = m;
        m0.lambda_s = 2.42;
        lce_fem_perturb(&fem, 0.03 * fem.h[2], &rng);
        so.max_steps = 40000;
        lce_fem_relax(&fem, &m0, &so, &st);
        lce_fem_solver_reset(&fem);
        so.max_steps = 400000;
    } else lce_fem_perturb(&fem, 0.03 * fem.h[2], &rng);
    so.method = meth;
    t0 = now_s();
    r = lce_fem_relax(&fem, &m, &so, &st);
    *sec = now_s() - t0;
    *E = st.energy / (o.L[0] * o.L[1] * o.L[2]);
    *steps = st.steps;
    printf("   %-34s %-7s %8ld steps %8.2f s  E/V %.12f  %s\n", what, meth == LCE_FEM_FIRE ? "fire" : "damped",
           st.steps, *sec, *E, r == LCE_OK ? "converged" : lce_result_string(r));
    lce_fem_free(&fem);
}

static void bench_solvers(void)
{
    double Ef, Ed, tf, td;
    long sf, sd;
    lce_material_t m = lce_material_default(LCE_LAW_NH_SPONT);
    lce_fem_mesh_options_t o = mesh(0.1, 0.1 / 30, 0.1, 30, 1, 31);
    m.bulk = 100; m.lambda_s = 2.0; m.n0[0] = 1; m.n0[1] = 0; m.n0[2] = 0;
    printf("\n3. FIRE vs damped dynamics (auto damping 2 omega_1) to ftol, plane-strain slab 30x1x31\n");
    relax_run("flat, reference -> lambda_s 2.0", o, m, LCE_FEM_FIRE, 1e-8, 0, &Ef, &sf, &tf);
    relax_run("flat, reference -> lambda_s 2.0", o, m, LCE_FEM_DAMPED, 1e-8, 0, &Ed, &sd, &td);
    printf("   -> FIRE %.1fx fewer steps, %.1fx less time, |dE/V| = %.2e\n", (double)sd / sf, td / tf, fabs(Ef - Ed));
    m.lambda_s = 2.5;
    relax_run("creased 2.42 -> 2.5", o, m, LCE_FEM_FIRE, 1e-7, 1, &Ef, &sf, &tf);
    relax_run("creased 2.42 -> 2.5", o, m, LCE_FEM_DAMPED, 1e-7, 1, &Ed, &sd, &td);
    printf("   -> FIRE %.1fx fewer steps, %.1fx less time, |dE/V| = %.2e\n", (double)sd / sf, td / tf, fabs(Ef - Ed));
}

static void bench_convergence(void)
{
    static const int nzs[] = {11, 16, 21, 26, 31, 41, 51, 61};
    int q;
    printf("\n4. mesh convergence: plane-strain NH slab (Lx = t, nx = nz - 1), lambda_s 2.0 -> 2.42 (FIRE, then damped once creased; ftol 1e-8)\n");
    printf("   %4s %10s %18s %10s %8s %8s\n", "nz", "tets", "E/V at 2.42", "amp/t", "steps", "time");
    for (q = 0; q < (int)(sizeof nzs / sizeof nzs[0]); q++) {
        int nz = nzs[q];
        lce_fem_t fem;
        lce_fem_mesh_options_t o = mesh(0.1, 0.1 / (nz - 1), 0.1, nz - 1, 1, nz);
        lce_material_t m = lce_material_default(LCE_LAW_NH_SPONT);
        lce_fem_solve_options_t so = lce_fem_solve_options_default();
        lce_fem_stats_t st;
        lce_rng_t rng;
        double t0 = now_s(), h[64], mn = 1e300, mx = -1e300;
        long steps;
        int i;
        lce_result r;
        m.bulk = 100; m.lambda_s = 2.0; m.n0[0] = 1; m.n0[1] = 0; m.n0[2] = 0;
        lce_fem_create(&fem, &o);
        so.ftol = 1e-8; so.max_steps = 60000; so.method = LCE_FEM_FIRE;
        lce_rng_split(&rng, 1, 0);
        lce_fem_perturb(&fem, 0.03 * fem.h[2], &rng);
        lce_fem_relax(&fem, &m, &so, &st);
        steps = st.steps;
        m.lambda_s = 2.42;
        lce_fem_solver_reset(&fem);
        lce_rng_split(&rng, 1, 1);
        lce_fem_perturb(&fem, 0.03 * fem.h[2], &rng);
        /* as lce-fem's solver = auto: FIRE grows the crease, damped dynamics converges it */
        so.method = LCE_FEM_FIRE; so.max_steps = 8000;
        r = lce_fem_relax(&fem, &m, &so, &st);
        steps += st.steps;
        if (r != LCE_OK) {
            so.method = LCE_FEM_DAMPED; so.max_steps = 100000;
            lce_fem_solver_reset(&fem);
            r = lce_fem_relax(&fem, &m, &so, &st);
            steps += st.steps;
        }
        lce_fem_height(&fem, h);
        for (i = 0; i < fem.nx; i++) { if (h[i] < mn) mn = h[i]; if (h[i] > mx) mx = h[i]; }
        printf("   %4d %10ld %18.10f %10.4f %8ld %7.1fs %s\n", nz, fem.ntets, st.energy / (o.L[0] * o.L[1] * o.L[2]),
               (mx - mn) / o.L[2], steps, now_s() - t0, lce_result_string(r));
        lce_fem_free(&fem);
    }
    printf("   (flat state E/V at 2.42: 2.5026208357; creases lower it)\n");
}

/* largest stable c of the undamped symplectic Euler step dt = c h sqrt(rho/(B + 4 mu/3)) */
static int blowup(void *ctx, lce_fem_t *fem, const lce_fem_stats_t *st)
{
    double *E0 = (double *)ctx;
    (void)fem;
    return st->energy + st->kinetic > 10.0 * *E0 || !(st->energy == st->energy);
}
static void bench_dt(void)
{
    lce_fem_mesh_options_t o = mesh(0.2, 0.1, 0.1, 12, 6, 7);
    lce_material_t m = lce_material_default(LCE_LAW_NH_SPONT);
    double c, last = 0;
    m.bulk = 100; m.lambda_s = 1.5; m.n0[0] = 1; m.n0[1] = 0; m.n0[2] = 0;
    printf("\n5. stability of undamped symplectic Euler (3000 steps from a perturbed state, NH-spont, B = 100 mu):\n   ");
    for (c = 0.5; c < 2.01; c += 0.1) {
        lce_fem_t fem;
        lce_fem_solve_options_t so = lce_fem_solve_options_default();
        lce_fem_stats_t st;
        lce_rng_t rng;
        double E0;
        lce_result r;
        lce_fem_create(&fem, &o);
        lce_rng_seed(&rng, 3);
        lce_fem_perturb(&fem, 0.05 * fem.h[2], &rng);
        lce_fem_forces(&fem, &m, fem.u, NULL, &E0);
        so.method = LCE_FEM_DAMPED; so.damping = 0; so.dt_factor = c; so.max_steps = 3000;
        so.ftol = 1e-300; so.ketol = 1e-300; so.monitor = blowup; so.monitor_ctx = &E0; so.monitor_every = 10;
        r = lce_fem_relax(&fem, &m, &so, &st);
        printf("c=%.1f %s  ", c, r == LCE_ERR_NOCONV ? "stable" : "UNSTABLE");
        if (r == LCE_ERR_NOCONV) last = c;
        lce_fem_free(&fem);
        if (r != LCE_ERR_NOCONV) break;
    }
    printf("\n   largest stable c = %.1f (default 0.5; FIRE up to 0.5 x fire_dtmax 1.6 = 0.8)\n", last);
}

int main(int argc, char **argv)
{
    int only = argc > 1 ? atoi(argv[1]) : 0;
    if (!only || only == 1) bench_tets();
    if (!only || only == 2) bench_cbrt();
    set_threads(1); /* small meshes: 1 thread (the solver would not fork below 20000 tets anyway) */
    if (!only || only == 3) bench_solvers();
    if (!only || only == 4) bench_convergence();
    if (!only || only == 5) bench_dt();
    return 0;
}
