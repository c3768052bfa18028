/* Tests of the static solver (fem_static.h): a near-quadratic problem solved, energy decrease,
   patch-test equilibrium, a rejected inverted trial, the forces-only line search, thread-count
   independence, bitwise resume from a packed state, and the evaluation count. ~5 s at -O2. */
#define _POSIX_C_SOURCE 200809L
#define LCE_IMPLEMENTATION
#define LCE__FST_PAR_N 2000  /* the two-loop's parallel path on the small meshes here */
#include "../lce.h"
#include "harness.h"
#include <stdlib.h>
#include <string.h>
#ifdef _OPENMP
#include <omp.h>
#endif

static lce_fem_mesh_options_t mesh(double Lx, double Ly, double Lz, int nx, int ny, int nz)
{
    lce_fem_mesh_options_t o = lce_fem_mesh_options_default();
    o.L[0] = Lx; o.L[1] = Ly; o.L[2] = Lz; o.n[0] = nx; o.n[1] = ny; o.n[2] = nz;
    return o;
}

static lce_material_t nhs(double ls)
{
    lce_material_t m = lce_material_default(LCE_LAW_NH_SPONT);
    m.mu = 1; m.bulk = 100; m.lambda_s = ls;
    return m;
}

static double maxabs(const double *a, long n)
{
    double m = 0;
    long i;
    for (i = 0; i < n; i++) if (fabs(a[i]) > m) m = fabs(a[i]);
    return m;
}

static void noise(lce_fem_t *fem, double amp_h, uint64_t seed)
{
    lce_rng_t rng;
    lce_rng_seed(&rng, seed);
    lce_fem_perturb(fem, amp_h * fem->h[2], &rng);
}

/* energies seen by the monitor (one per iteration) */
typedef struct { double E[4096]; int n; } trace_t;
static int record(void *ctx, lce_fem_t *fem, const lce_fem_stats_t *st)
{
    trace_t *t = (trace_t *)ctx;
    (void)fem;
    if (t->n < 4096) t->E[t->n++] = st->energy;
    return 0;
}

/* NH about the reference state with noise 1e-4 h: nearly the quadratic 1/2 u.K u, minimum u = 0.
   Each preconditioner must reach 1e-12 and put u back to 0 (|u| <= 1e-10 h: the residual 1e-12
   mu h^2 over the smallest stiffness ~ mu h gives |u| ~ 1e-12 h scale, 100x margin). */
static void test_quadratic(void)
{
    static const int pre[4] = {0, 1, 2, 2};
    int q;
    for (q = 0; q < 4; q++) {
        lce_fem_t fem;
        /* the last: nx = 67, prime: the Bluestein FFT inside the preconditioner */
        lce_fem_mesh_options_t o = q < 3 ? mesh(0.1, 0.1 / 12, 0.1, 12, 1, 13) : mesh(0.1, 0.1 / 67, 0.03, 67, 1, 7);
        lce_material_t m = lce_material_default(LCE_LAW_NH);
        lce_fem_solve_options_t so = lce_fem_solve_options_default();
        lce_fem_static_options_t sp = lce_fem_static_options_default();
        lce_fem_stats_t st;
        long ev = 0;
        lce_result r;
        m.bulk = 10;
        CHECK(lce_fem_create(&fem, &o) == LCE_OK);
        noise(&fem, 1e-4, 7);
        so.ftol = 1e-12; so.max_steps = 20000;
        sp.precond = pre[q];
        r = lce_fem_minimize(&fem, &m, &so, &sp, NULL, &st, &ev);
        CHECK_MSG(r == LCE_OK, "precond %d: %s", pre[q], lce_result_string(r));
        CHECK_MSG(maxabs(fem.u, 3 * fem.nnodes) < 1e-10 * fem.h[2], "precond %d: |u| = %g", pre[q],
                  maxabs(fem.u, 3 * fem.nnodes));
        CHECK(st.fres < 1e-12 && st.converged);
        /* Fourier: the linearised operator is nearly exact here, so few evaluations (measured 18) */
        if (pre[q] == 2) CHECK_MSG(ev < 60, "Fourier preconditioner took %ld evaluations", ev);
        lce_fem_free(&fem);
    }
}

/* the batched FFTs of the Fourier preconditioner: mixed radix (n = 1, 30, 36) and Bluestein (n = 67,
   151: prime > 64), every line of a batch against its direct DFT, 1e-12 relative (round-off of
   O(log n) passes of O(n) sums) */
static void test_fft(void)
{
    enum { V = LCE__FST_V };
    static const long ns[5] = {1, 30, 36, 67, 151};
    int q;
    for (q = 0; q < 5; q++) {
        long n = ns[q], j, k, M = 1;
        double *tw = (double *)malloc(2 * n * sizeof(double)), *xr = (double *)malloc(V * n * sizeof(double));
        double *xi = (double *)malloc(V * n * sizeof(double)), *yr = (double *)malloc(V * n * sizeof(double));
        double *yi = (double *)malloc(V * n * sizeof(double)), *tmp, err = 0, mag = 0;
        double *blue = lce__fst_maxprime(n) > 64 ? lce__fst_blue_make(n) : NULL;
        int sign, v;
        lce_rng_t rng;
        while (M < 2 * n - 1) M *= 2;
        tmp = (double *)malloc(2 * V * (M > n ? M : n) * sizeof(double));
        lce_rng_seed(&rng, 21);
        for (j = 0; j < n; j++) { tw[2 * j] = cos(2 * LCE__PI * j / n); tw[2 * j + 1] = sin(2 * LCE__PI * j / n); }
        for (j = 0; j < V * n; j++) { xr[j] = lce_rng_uniform(&rng) - 0.5; xi[j] = lce_rng_uniform(&rng) - 0.5; }
        CHECK((blue != NULL) == (n == 67 || n == 151));
        for (sign = -1; sign <= 1; sign += 2) {
            lce__fst_fft(blue, n, xr, xi, yr, yi, tw, sign, tmp);
            for (v = 0; v < V; v++)   /* each line of the batch against its own direct DFT */
                for (k = 0; k < n; k++) {
                    double sr = 0, si = 0;
                    for (j = 0; j < n; j++) {
                        double th = sign * 2 * LCE__PI * (double)((j * k) % n) / n, a = xr[j * V + v], b = xi[j * V + v];
                        sr += a * cos(th) - b * sin(th); si += a * sin(th) + b * cos(th);
                    }
                    err = fmax(err, fmax(fabs(sr - yr[k * V + v]), fabs(si - yi[k * V + v])));
                    mag = fmax(mag, fmax(fabs(sr), fabs(si)));
                }
        }
        CHECK_MSG(err <= 1e-12 * mag, "n = %ld: error %g of %g", n, err, mag);
        free(tw); free(xr); free(xi); free(yr); free(yi); free(tmp); LCE_FREE(blue);
    }
}

/* the Fourier preconditioner's application (half spectrum, real lines in pairs) against a direct
   reference: full 2D DFT by sums, every mode (p, q) solved with its own factor, inverse DFT, real
   part; on even and odd nx, ny = 1 (plane strain) and a clamped top; plus the symmetry
   <a, P^-1 b> = <b, P^-1 a> of a symmetric operator */
static void test_fourier_apply(void)
{
    static const int cases[4][4] = {{8, 6, 5, 0}, {7, 5, 6, 0}, {9, 1, 7, 0}, {6, 7, 6, 1}};
    int q;
    for (q = 0; q < 4; q++) {
        lce_fem_mesh_options_t o = mesh(0.08, 0.06, 0.05, cases[q][0], cases[q][1], cases[q][2]);
        lce_fem_t fem;
        lce_fem_static_t st;
        lce_material_t m = nhs(1.6);
        long nx, ny, nz, n3, a, pp, qq, i, j, k, c;
        double *ra, *rb, *za, *zb, *ref, *Fr, *Fi, err = 0, mag = 0, ab = 0, ba = 0, nrm = 0;
        long ev0 = 0;
        int nzf;
        o.clamp_top = cases[q][3];
        lce_fem_create(&fem, &o);
        nx = fem.nx; ny = fem.ny; nz = fem.nz; n3 = 3 * fem.nnodes;
        nzf = (int)(nz - 1 - fem.clamp_top);
        lce_fem_static_create(&st, &fem, NULL);
        lce__fst_precond(&fem, &m, 0, st.dinv);
        CHECK(lce__fst_fourier_setup(&st, &fem, &m, 0, 0, &ev0) == LCE_OK);
        ra = (double *)calloc((size_t)n3, sizeof(double)); rb = (double *)calloc((size_t)n3, sizeof(double));
        za = (double *)calloc((size_t)n3, sizeof(double)); zb = (double *)calloc((size_t)n3, sizeof(double));
        ref = (double *)calloc((size_t)n3, sizeof(double));
        Fr = (double *)calloc((size_t)n3, sizeof(double)); Fi = (double *)calloc((size_t)n3, sizeof(double));
        {
            lce_rng_t rng;
            lce_rng_seed(&rng, 5 + q);
            for (a = 0; a < fem.nnodes; a++) if (!lce_fem_node_fixed(&fem, a))
                for (c = 0; c < 3; c++) { ra[3 * a + c] = lce_rng_uniform(&rng) - 0.5; rb[3 * a + c] = lce_rng_uniform(&rng) - 0.5; }
        }
        lce__fst_fourier_apply(&st, &fem, ra, za);
        lce__fst_fourier_apply(&st, &fem, rb, zb);
        /* reference: F(p, q, k) = sum_ij r(i, j, k) e^{-i 2 pi (p i / nx + q j / ny)} */
        for (k = 0; k < nz; k++) for (qq = 0; qq < ny; qq++) for (pp = 0; pp < nx; pp++) for (c = 0; c < 3; c++) {
            double sr = 0, si = 0;
            for (j = 0; j < ny; j++) for (i = 0; i < nx; i++) {
                double th = -2 * LCE__PI * ((double)((pp * i) % nx) / nx + (double)((qq * j) % ny) / ny);
                double v = ra[3 * (i + nx * (j + ny * k)) + c];
                sr += v * cos(th); si += v * sin(th);
            }
            Fr[3 * (pp + nx * (qq + ny * k)) + c] = sr; Fi[3 * (pp + nx * (qq + ny * k)) + c] = si;
        }
        for (qq = 0; qq < ny; qq++) for (pp = 0; pp < nx; pp++) {
            double *L = (double *)malloc((size_t)6 * nzf * 12 * sizeof(double)), x[6 * 64];
            int f, ok = lce__fst_mode_factor(&st, &fem, pp, qq, L, nzf);
            for (f = 0; f < nzf; f++) for (c = 0; c < 3; c++) {
                long b = 3 * (pp + nx * (qq + ny * (f + 1))) + c;
                x[6 * f + c] = Fr[b]; x[6 * f + 3 + c] = Fi[b];
            }
            if (ok && L[0] > 0) lce__fst_mode_solve(L, x, nzf, 11);
            for (k = 0; k < nz; k++) for (c = 0; c < 3; c++) {
                long b = 3 * (pp + nx * (qq + ny * k)) + c;
                int free_ = k >= 1 && k <= nzf;
                Fr[b] = free_ ? x[6 * (k - 1) + c] : 0; Fi[b] = free_ ? x[6 * (k - 1) + 3 + c] : 0;
            }
            free(L);
        }
        for (k = 0; k < nz; k++) for (j = 0; j < ny; j++) for (i = 0; i < nx; i++) for (c = 0; c < 3; c++) {
            double sr = 0;
            long b = 3 * (i + nx * (j + ny * k)) + c;
            for (qq = 0; qq < ny; qq++) for (pp = 0; pp < nx; pp++) {
                double th = 2 * LCE__PI * ((double)((pp * i) % nx) / nx + (double)((qq * j) % ny) / ny);
                long e = 3 * (pp + nx * (qq + ny * k)) + c;
                sr += Fr[e] * cos(th) - Fi[e] * sin(th);
            }
            ref[b] = sr / (double)(nx * ny) * st.dinv[b];
        }
        for (a = 0; a < n3; a++) {
            err = fmax(err, fabs(za[a] - ref[a])); mag = fmax(mag, fabs(ref[a]));
            ab += ra[a] * zb[a]; ba += rb[a] * za[a]; nrm += ra[a] * za[a];
        }
        CHECK_MSG(mag > 0 && err <= 1e-12 * mag, "case %d (%ldx%ldx%ld%s): P^-1 r off the direct reference by %g of %g", q, nx, ny, nz,
                  fem.clamp_top ? ", clamped top" : "", err, mag);
        CHECK_MSG(fabs(ab - ba) <= 1e-12 * fabs(nrm) && nrm > 0, "case %d: <a, P^-1 b> %.15g, <b, P^-1 a> %.15g, <a, P^-1 a> %g", q, ab, ba, nrm);
        free(ra); free(rb); free(za); free(zb); free(ref); free(Fr); free(Fi);
        lce_fem_static_free(&st);
        lce_fem_free(&fem);
    }
}

/* energy decreases monotonically (energy mode: every accepted step passes Armijo or the slack
   1e-11 |E| of the approximate Wolfe test) and matches damped dynamics' equilibrium */
static void test_energy_decrease(void)
{
    lce_fem_t fem;
    lce_fem_mesh_options_t o = mesh(0.1, 0.1 / 16, 0.1, 16, 1, 17);
    lce_material_t m = nhs(2.0);
    lce_fem_solve_options_t so = lce_fem_solve_options_default();
    lce_fem_stats_t st, sd;
    static trace_t tr;
    int i, mono = 1;
    double *u0;
    lce_fem_create(&fem, &o);
    noise(&fem, 0.03, 3);
    u0 = (double *)malloc(3 * fem.nnodes * sizeof(double));
    memcpy(u0, fem.u, 3 * fem.nnodes * sizeof(double));
    tr.n = 0;
    so.ftol = 1e-9; so.max_steps = 20000; so.monitor = record; so.monitor_ctx = &tr; so.monitor_every = 1;
    CHECK(lce_fem_minimize(&fem, &m, &so, NULL, NULL, &st, NULL) == LCE_OK);
    for (i = 1; i < tr.n; i++) if (tr.E[i] > tr.E[i - 1] + 1e-11 * fabs(tr.E[i - 1])) mono = 0;
    CHECK(tr.n > 3 && mono);
    /* damped dynamics from the same start: the same E (1e-10 relative: both at ftol 1e-9) */
    memcpy(fem.u, u0, 3 * fem.nnodes * sizeof(double));
    lce_fem_solver_reset(&fem);
    so.monitor = NULL; so.method = LCE_FEM_DAMPED; so.max_steps = 200000;
    CHECK(lce_fem_relax(&fem, &m, &so, &sd) == LCE_OK);
    CHECK_NEAR(st.energy, sd.energy, 1e-10, 0);
    free(u0);
    lce_fem_free(&fem);
}

/* patch test: top and bottom clamped, Fbar = a homogeneous stretch and shear: x = Fbar X is the
   equilibrium for any law (all elements have the same F); from noise 0.05 h the solver must
   return to u = 0 (1e-9 h: residual 1e-11 over stiffness ~ mu h) */
static void test_patch(void)
{
    static const lce_law_kind laws[2] = {LCE_LAW_NH, LCE_LAW_NH_SPONT};
    int q;
    for (q = 0; q < 2; q++) {
        lce_fem_t fem;
        lce_material_t m = nhs(1.6);
        lce_fem_solve_options_t so = lce_fem_solve_options_default();
        lce_fem_stats_t st;
        lce_fem_mesh_options_t o = mesh(0.06, 0.05, 0.04, 6, 5, 5);
        o.clamp_top = 1;
        m.law = laws[q];
        lce_fem_create(&fem, &o);
        fem.Fbar[0] = 1.1; fem.Fbar[1] = 0.05; fem.Fbar[4] = 0.95; fem.Fbar[8] = 1.0 / (1.1 * 0.95);
        noise(&fem, 0.05, 5);
        so.ftol = 1e-11; so.max_steps = 5000;
        CHECK(lce_fem_minimize(&fem, &m, &so, NULL, NULL, &st, NULL) == LCE_OK);
        CHECK_MSG(maxabs(fem.u, 3 * fem.nnodes) < 1e-9 * fem.h[2], "law %d: |u| = %g", q, maxabs(fem.u, 3 * fem.nnodes));
        lce_fem_free(&fem);
    }
}

/* a trial step that inverts an element is rejected (backtrack), not a failure: without a
   preconditioner the first trial is d = -g, which for mu = 1000 is ~1000x too long, so it hits the
   step cap of 20 h and inverts elements */
static void test_inverted_trial(void)
{
    lce_fem_t fem;
    lce_fem_mesh_options_t o = mesh(0.1, 0.1 / 10, 0.1, 10, 1, 11);
    lce_material_t m = lce_material_default(LCE_LAW_NH);
    lce_fem_solve_options_t so = lce_fem_solve_options_default();
    lce_fem_static_options_t sp = lce_fem_static_options_default();
    lce_fem_static_t S;
    lce_fem_stats_t st;
    lce_result r;
    double E0;
    m.mu = 1000; m.bulk = 1e5;
    lce_fem_create(&fem, &o);
    noise(&fem, 0.3, 11);
    CHECK(lce_fem_forces(&fem, &m, fem.u, fem.f, &E0) == LCE_OK);  /* the start is valid */
    sp.max_step = 20; sp.precond = 0;
    CHECK(lce_fem_static_create(&S, &fem, &sp) == LCE_OK);
    so.ftol = 1e-9; so.max_steps = 20000;
    r = lce_fem_minimize(&fem, &m, &so, &sp, &S, &st, NULL);
    CHECK_MSG(r == LCE_OK, "%s", lce_result_string(r));
    CHECK_MSG(S.rejected > 0, "no trial was rejected (test does not exercise the path)");
    CHECK(st.energy < E0);
    lce_fem_static_free(&S);
    lce_fem_free(&fem);
}

/* forces-only line search (energy = 0, the fallback for a law whose stress is not dE/dF) reaches
   the same equilibrium as the energy line search (E to 1e-10, both at ftol 1e-9) */
static void test_forces_only(void)
{
    lce_fem_t fem;
    lce_fem_mesh_options_t o = mesh(0.1, 0.1 / 16, 0.1, 16, 1, 17);
    lce_material_t m = nhs(2.1);
    lce_fem_solve_options_t so = lce_fem_solve_options_default();
    lce_fem_static_options_t sp = lce_fem_static_options_default();
    lce_fem_stats_t s1, s2;
    double *u0;
    lce_fem_create(&fem, &o);
    noise(&fem, 0.03, 9);
    u0 = (double *)malloc(3 * fem.nnodes * sizeof(double));
    memcpy(u0, fem.u, 3 * fem.nnodes * sizeof(double));
    so.ftol = 1e-9; so.max_steps = 20000;
    CHECK(lce_fem_minimize(&fem, &m, &so, &sp, NULL, &s1, NULL) == LCE_OK);
    memcpy(fem.u, u0, 3 * fem.nnodes * sizeof(double));
    sp.energy = 0;
    CHECK(lce_fem_minimize(&fem, &m, &so, &sp, NULL, &s2, NULL) == LCE_OK);
    CHECK_NEAR(s2.energy, s1.energy, 1e-10, 0);
    free(u0);
    lce_fem_free(&fem);
}

/* 1 and 2 threads give bitwise the same iterates and counts (>= 20000 tets: the parallel path) */
static void test_threads(void)
{
#ifdef _OPENMP
    lce_fem_t fem;
    lce_fem_mesh_options_t o = mesh(0.1, 0.1, 0.03, 24, 24, 7);
    lce_material_t m = nhs(1.8);
    lce_fem_solve_options_t so = lce_fem_solve_options_default();
    lce_fem_stats_t st;
    double *u0, *u1;
    long e1 = 0, e2 = 0;
    int nt = omp_get_max_threads();
    lce_fem_create(&fem, &o);
    CHECK(fem.ntets >= 20000);
    noise(&fem, 0.03, 13);
    u0 = (double *)malloc(3 * fem.nnodes * sizeof(double));
    u1 = (double *)malloc(3 * fem.nnodes * sizeof(double));
    memcpy(u0, fem.u, 3 * fem.nnodes * sizeof(double));
    so.ftol = 1e-30; so.max_steps = 40;  /* ~40 evaluations (the last line search may add a few) */
    omp_set_num_threads(1);
    lce_fem_minimize(&fem, &m, &so, NULL, NULL, &st, &e1);
    memcpy(u1, fem.u, 3 * fem.nnodes * sizeof(double));
    memcpy(fem.u, u0, 3 * fem.nnodes * sizeof(double));
    omp_set_num_threads(2);
    lce_fem_minimize(&fem, &m, &so, NULL, NULL, &st, &e2);
    CHECK(e1 == e2 && e1 >= 40);
    CHECK(memcmp(u1, fem.u, 3 * fem.nnodes * sizeof(double)) == 0);
    {   /* the measured Fourier blocks too (their 61 evaluations, then ~40 iterations) */
        lce_fem_static_options_t sp = lce_fem_static_options_default();
        sp.fourier_measured = 1;
        so.max_steps = 100;
        memcpy(fem.u, u0, 3 * fem.nnodes * sizeof(double));
        omp_set_num_threads(1);
        lce_fem_minimize(&fem, &m, &so, &sp, NULL, &st, &e1);
        memcpy(u1, fem.u, 3 * fem.nnodes * sizeof(double));
        memcpy(fem.u, u0, 3 * fem.nnodes * sizeof(double));
        omp_set_num_threads(2);
        lce_fem_minimize(&fem, &m, &so, &sp, NULL, &st, &e2);
        CHECK_MSG(e1 == e2 && e1 >= 100, "measured blocks: %ld / %ld evaluations on 1 / 2 threads", e1, e2);
        CHECK(memcmp(u1, fem.u, 3 * fem.nnodes * sizeof(double)) == 0);
    }
    {   /* the stability check too: the same eigenvalue and mode, bitwise, for 1 and 2 threads */
        lce_fem_stability_t s1, s2;
        double *m1 = (double *)calloc(3 * fem.nnodes, sizeof(double)), *m2 = (double *)calloc(3 * fem.nnodes, sizeof(double));
        omp_set_num_threads(1);
        CHECK(lce_fem_lowest_mode(&fem, &m, NULL, 1e-2, 40, m1, &s1) == LCE_OK);
        omp_set_num_threads(2);
        CHECK(lce_fem_lowest_mode(&fem, &m, NULL, 1e-2, 40, m2, &s2) == LCE_OK);
        CHECK(s1.lambda == s2.lambda && s1.evals == s2.evals && s1.iters == s2.iters);
        CHECK(memcmp(m1, m2, 3 * fem.nnodes * sizeof(double)) == 0);
        free(m1); free(m2);
    }
    omp_set_num_threads(nt);
    free(u0); free(u1);
    lce_fem_free(&fem);
#endif
}

/* from u0, run A for 25 evaluations (interrupted: LCE_ERR_NOCONV), pack it with its memory into
   *buf (allocated) and create a fresh state B to unpack it into; returns the packed size */
static long interrupt_and_pack(lce_fem_t *fem, const lce_material_t *m, lce_fem_solve_options_t *so,
                               const lce_fem_static_options_t *sp, lce_fem_static_t *A, lce_fem_static_t *B,
                               const double *u0, long *ev1, double **buf)
{
    lce_fem_stats_t st;
    long n;
    memcpy(fem->u, u0, 3 * fem->nnodes * sizeof(double));
    lce_fem_static_reset(A);
    so->max_steps = 25 + (sp->fourier_measured ? 31 : 0);   /* the measured blocks' 31 evaluations first */
    CHECK(lce_fem_minimize(fem, m, so, sp, A, &st, ev1) == LCE_ERR_NOCONV);
    n = lce_fem_static_pack_size(A, 1);
    *buf = (double *)malloc(n * sizeof(double));
    lce_fem_static_pack(A, 1, *buf);
    lce_fem_static_create(B, fem, sp);
    return n;
}

/* interrupted after 25 evaluations, packed (with memory), unpacked into a fresh state, resumed:
   bitwise the uninterrupted run, same total count; the evaluation count is fem->steps' increase */
static void test_resume_and_count(int measured)
{
    lce_fem_t fem;
    lce_fem_mesh_options_t o = mesh(0.1, 0.1 / 16, 0.1, 16, 1, 17);
    lce_material_t m = nhs(2.0);
    lce_fem_solve_options_t so = lce_fem_solve_options_default();
    lce_fem_static_options_t sp = lce_fem_static_options_default();
    lce_fem_static_t A, B;
    lce_fem_stats_t st;
    double *u0, *u1, *buf;
    long ev = 0, ev1 = 0, ev2 = 0, steps0, n;
    sp.fourier_measured = measured;
    lce_fem_create(&fem, &o);
    noise(&fem, 0.03, 17);
    u0 = (double *)malloc(3 * fem.nnodes * sizeof(double));
    u1 = (double *)malloc(3 * fem.nnodes * sizeof(double));
    memcpy(u0, fem.u, 3 * fem.nnodes * sizeof(double));
    so.ftol = 1e-10; so.max_steps = 100000;
    lce_fem_static_create(&A, &fem, &sp);
    steps0 = fem.steps;
    CHECK(lce_fem_minimize(&fem, &m, &so, &sp, &A, &st, &ev) == LCE_OK);
    CHECK(ev == fem.steps - steps0 && ev == A.evals && ev >= A.iter + 1);
    memcpy(u1, fem.u, 3 * fem.nnodes * sizeof(double));
    /* interrupted run */
    n = interrupt_and_pack(&fem, &m, &so, &sp, &A, &B, u0, &ev1, &buf);
    CHECK(lce_fem_static_unpack(&B, buf, n) == LCE_OK);
    CHECK(lce_fem_static_unpack(&B, buf, n - 1) == LCE_ERR_FORMAT);
    so.max_steps = 100000;
    CHECK(lce_fem_minimize(&fem, &m, &so, &sp, &B, &st, &ev2) == LCE_OK);
    CHECK(ev1 + ev2 == ev && B.evals == ev);
    CHECK(memcmp(u1, fem.u, 3 * fem.nnodes * sizeof(double)) == 0);
    free(buf); free(u0); free(u1);
    lce_fem_static_free(&A); lce_fem_static_free(&B);
    lce_fem_free(&fem);
}

/* The measured Fourier blocks (fourier_measured = 1; lce.h 8.3b). On the Kuhn split (every
   cell the same) they invert the slab's stiffness at the flat state: P^-1 (K v) = v for random v,
   K v by central force differences at x = F0 X (F0 the base state, P(F0) z = 0), on 12 x 10 x 9
   (offsets +-2 distinct) and 12 x 3 x 9 (ny < 5: the couplings that wrap add); 16 force
   evaluations. On the mirrored split (61 evaluations) P^-1 is symmetric positive definite. A noisy
   flat stage on the Kuhn split then converges in at most 1/5 of the model blocks' evaluations
   (the count includes the 16) to the same energy (1e-12 relative). */
static void test_fourier_measured(void)
{
    int pass;
    for (pass = 0; pass < 3; pass++) {
        int nyy = pass == 1 ? 3 : 10;
        lce_fem_t fem;
        lce_fem_mesh_options_t o = mesh(0.1, 0.1 * nyy / 12, 0.1, 12, nyy, 9);
        lce_material_t m = nhs(1.8);
        lce_fem_static_t S;
        lce_rng_t rng;
        long n3, i, a, ev = 0;
        double *v, *r, *z, *up, *fp, *fm, E, gam, e, err = 0, ref = 0;
        int q;
        if (pass < 2) o.split = LCE_FEM_SPLIT_KUHN;
        lce_fem_create(&fem, &o);
        n3 = 3 * fem.nnodes;
        CHECK(lce_fem_static_create(&S, &fem, NULL) == LCE_OK);
        lce__fst_precond(&fem, &m, 0, S.dinv);
        CHECK(lce__fst_fourier_setup(&S, &fem, &m, 1, 0, &ev) == LCE_OK && S.stencil && S.sbw == 17);
        CHECK_MSG(ev == (pass < 2 ? 16 : 61), "measured blocks: %ld evaluations", ev);
        v = (double *)calloc(n3, sizeof(double)); r = (double *)calloc(n3, sizeof(double));
        z = (double *)calloc(n3, sizeof(double)); up = (double *)malloc(n3 * sizeof(double));
        fp = (double *)malloc(n3 * sizeof(double)); fm = (double *)malloc(n3 * sizeof(double));
        lce_rng_seed(&rng, 3 + pass);
        for (a = 0; a < fem.nnodes; a++) if (!lce_fem_node_fixed(&fem, a)) for (q = 0; q < 3; q++) v[3 * a + q] = lce_rng_uniform(&rng) - 0.5;
        if (pass < 2) {
            CHECK(lce_stab_base_state(&m, &gam, NULL) == LCE_OK);
            e = 1e-5 * fem.h[2];
            for (q = 0; q < 2; q++) {
                for (a = 0; a < fem.nnodes; a++) for (i = 0; i < 3; i++)
                    up[3 * a + i] = (i == 2 ? gam * fem.h[2] * (double)(a / ((long)fem.nx * fem.ny)) : 0.0) + (q ? -e : e) * v[3 * a + i];
                lce_fem_forces(&fem, &m, up, q ? fm : fp, &E);
            }
            for (i = 0; i < n3; i++) r[i] = -(fp[i] - fm[i]) / (2 * e);
            lce__fst_fourier_apply(&S, &fem, r, z);
            for (i = 0; i < n3; i++) { err = fmax(err, fabs(z[i] - v[i])); ref = fmax(ref, fabs(v[i])); }
            CHECK_MSG(err <= 1e-5 * ref, "measured blocks (Kuhn, 12 x %d x 9): P^-1 K v - v %.3e of %.3e", nyy, err, ref);
        } else {
            double *w = (double *)calloc(n3, sizeof(double)), *z2 = (double *)calloc(n3, sizeof(double)), ab, ba;
            for (a = 0; a < fem.nnodes; a++) if (!lce_fem_node_fixed(&fem, a)) for (q = 0; q < 3; q++) w[3 * a + q] = lce_rng_uniform(&rng) - 0.5;
            lce__fst_fourier_apply(&S, &fem, v, z);
            lce__fst_fourier_apply(&S, &fem, w, z2);
            ab = lce__fst_dot(w, z, n3); ba = lce__fst_dot(v, z2, n3);
            CHECK_MSG(fabs(ab - ba) <= 1e-12 * fabs(ab) && lce__fst_dot(v, z, n3) > 0 && lce__fst_dot(w, z2, n3) > 0,
                      "measured blocks (mirrored): a.P^-1 b %.15g, b.P^-1 a %.15g", ab, ba);
            free(w); free(z2);
        }
        free(v); free(r); free(z); free(up); free(fp); free(fm);
        lce_fem_static_free(&S);
        if (pass == 0) {   /* a noisy flat stage, model against measured */
            long evm[2];
            double Em[2];
            int meas;
            for (meas = 0; meas < 2; meas++) {
                lce_fem_solve_options_t so = lce_fem_solve_options_default();
                lce_fem_static_options_t sp = lce_fem_static_options_default();
                lce_fem_stats_t st;
                memset(fem.u, 0, n3 * sizeof(double));
                noise(&fem, 0.03, 9);
                so.ftol = 1e-9; so.max_steps = 20000;
                sp.fourier_measured = meas;
                CHECK(lce_fem_static_create(&S, &fem, &sp) == LCE_OK);
                CHECK(lce_fem_minimize(&fem, &m, &so, &sp, &S, &st, &evm[meas]) == LCE_OK);
                Em[meas] = st.energy;
                lce_fem_static_free(&S);
            }
            CHECK_MSG(5 * evm[1] <= evm[0] && fabs(Em[1] - Em[0]) <= 1e-12 * fabs(Em[0]),
                      "flat stage (Kuhn): measured %ld evaluations, model %ld; E %.15g / %.15g", evm[1], evm[0], Em[1], Em[0]);
        }
        lce_fem_free(&fem);
    }
}

/* fourier_keep = 1 (lce.h 8.3b). On 12 x 10 x 9 Kuhn, each solve from its own noisy start: a
   second stage with the same material keeps the blocks (16 evaluations fewer than measuring them
   again, the same state bitwise); another material measures them again (as keep = 0, bitwise);
   fourier_material = the first material keeps them while solving another (the same equilibrium,
   1e-12). Resumes count as the uninterrupted run and give its state bitwise: a stage interrupted,
   packed and unpacked into a fresh state, and a fresh state unpacked from the end of the first
   stage that then solves the second (its blocks measured again, not counted). */
static double keep_E;   /* the energy keep_solve ended at */
static long keep_solve(lce_fem_t *fem, const lce_material_t *m, const lce_material_t *fm, int keep, lce_fem_static_t *S,
                       uint64_t seed, long max_steps, lce_result want)
{
    lce_fem_solve_options_t so = lce_fem_solve_options_default();
    lce_fem_static_options_t sp = lce_fem_static_options_default();
    lce_fem_stats_t st;
    long ev = -1;
    if (seed) { memset(fem->u, 0, 3 * fem->nnodes * sizeof(double)); noise(fem, 0.03, seed); }
    so.ftol = 1e-9; so.max_steps = max_steps;
    sp.fourier_measured = 1; sp.fourier_keep = keep; sp.fourier_material = fm;
    if (seed) lce_fem_static_reset(S);
    CHECK_MSG(lce_fem_minimize(fem, m, &so, &sp, S, &st, &ev) == want, "fourier_keep: a solve returned otherwise");
    keep_E = st.energy;
    return ev;
}

/* a resume: A packed with its memory and unpacked into C, created fresh */
static void pack_into_fresh(const lce_fem_t *fem, const lce_fem_static_t *A, lce_fem_static_t *C)
{
    long n = lce_fem_static_pack_size(A, 1);
    double *buf = (double *)malloc(n * sizeof(double));
    lce_fem_static_pack(A, 1, buf);
    lce_fem_static_create(C, fem, NULL);
    CHECK(lce_fem_static_unpack(C, buf, n) == LCE_OK);
    free(buf);
}

static void test_fourier_keep(void)
{
    lce_fem_t fem;
    lce_fem_mesh_options_t o = mesh(0.1, 0.1 * 10 / 12, 0.1, 12, 10, 9);
    lce_material_t m1 = nhs(1.8), m2 = nhs(1.84);
    lce_fem_static_t A, B, C;
    long n3, e1, e2, e2f, e3, e3f, e4, e4f, ea, eb;
    double *u2, *u3, E4, E4f;
    o.split = LCE_FEM_SPLIT_KUHN;
    lce_fem_create(&fem, &o);
    n3 = 3 * fem.nnodes;
    u2 = (double *)malloc(n3 * sizeof(double)); u3 = (double *)malloc(n3 * sizeof(double));
    lce_fem_static_create(&A, &fem, NULL); lce_fem_static_create(&B, &fem, NULL);
    e1 = keep_solve(&fem, &m1, NULL, 1, &A, 5, 20000, LCE_OK);
    e2 = keep_solve(&fem, &m1, NULL, 1, &A, 6, 20000, LCE_OK);            /* kept */
    memcpy(u2, fem.u, n3 * sizeof(double));
    e2f = keep_solve(&fem, &m1, NULL, 0, &B, 6, 20000, LCE_OK);           /* measured afresh */
    CHECK_MSG(e1 > 16 && e2 == e2f - 16 && memcmp(u2, fem.u, n3 * sizeof(double)) == 0,
              "fourier_keep: kept %ld evaluations, measured again %ld (first %ld)", e2, e2f, e1);
    e3 = keep_solve(&fem, &m2, NULL, 1, &A, 7, 20000, LCE_OK);            /* another material */
    memcpy(u3, fem.u, n3 * sizeof(double));
    e3f = keep_solve(&fem, &m2, NULL, 0, &B, 7, 20000, LCE_OK);
    CHECK_MSG(e3 == e3f && memcmp(u3, fem.u, n3 * sizeof(double)) == 0, "fourier_keep: new material %ld, afresh %ld", e3, e3f);
    e4 = keep_solve(&fem, &m2, &m1, 1, &A, 8, 20000, LCE_OK);             /* m1's blocks measured again, kept */
    e4 = keep_solve(&fem, &m2, &m1, 1, &A, 8, 20000, LCE_OK);
    E4 = keep_E;
    e4f = keep_solve(&fem, &m2, NULL, 0, &B, 8, 20000, LCE_OK);
    E4f = keep_E;
    CHECK_MSG(e4 < e4f && fabs(E4 - E4f) <= 1e-12 * fabs(E4f), "fourier_material: %ld evaluations (own blocks %ld), E %.15g / %.15g",
              e4, e4f, E4, E4f);
    /* resume inside a stage: stage 1 (m1), then stage 2 interrupted after 5 evaluations */
    e1 = keep_solve(&fem, &m1, NULL, 1, &A, 5, 20000, LCE_OK);
    ea = keep_solve(&fem, &m1, NULL, 1, &A, 6, 5, LCE_ERR_NOCONV);
    pack_into_fresh(&fem, &A, &C);
    eb = keep_solve(&fem, &m1, NULL, 1, &C, 0, 20000, LCE_OK);
    CHECK_MSG(ea + eb == e2 && memcmp(u2, fem.u, n3 * sizeof(double)) == 0, "fourier_keep, resumed in a stage: %ld + %ld, want %ld", ea, eb, e2);
    lce_fem_static_free(&C);
    /* resume between stages: the state packed at the end of stage 1, unpacked, stage 2 */
    e1 = keep_solve(&fem, &m1, NULL, 1, &A, 5, 20000, LCE_OK);
    pack_into_fresh(&fem, &A, &C);
    eb = keep_solve(&fem, &m1, NULL, 1, &C, 6, 20000, LCE_OK);
    CHECK_MSG(eb == e2 && memcmp(u2, fem.u, n3 * sizeof(double)) == 0, "fourier_keep, resumed between stages: %ld, want %ld", eb, e2);
    lce_fem_static_free(&C);
    lce_fem_static_free(&A); lce_fem_static_free(&B);
    free(u2); free(u3);
    lce_fem_free(&fem);
}

/* etol: the energy test stops a stage whose residual target is out of reach (ftol 1e-16), with
   converged = 2, at an energy within etol-ish of the converged one; off (0), the same run hits
   max_steps; an interrupted etol run packed and resumed is bitwise the unbroken one */
static void test_etol(void)
{
    lce_fem_t fem;
    lce_fem_mesh_options_t o = mesh(0.1, 0.1 / 16, 0.1, 16, 1, 17);
    lce_material_t m = nhs(2.0);
    lce_fem_solve_options_t so = lce_fem_solve_options_default();
    lce_fem_static_options_t sp = lce_fem_static_options_default();
    lce_fem_static_t A, B;
    lce_fem_stats_t st;
    double *u0, *u1, *buf, Eref;
    long ev = 0, ev1 = 0, ev2 = 0, n;
    lce_fem_create(&fem, &o);
    noise(&fem, 0.03, 21);
    u0 = (double *)malloc(3 * fem.nnodes * sizeof(double));
    u1 = (double *)malloc(3 * fem.nnodes * sizeof(double));
    memcpy(u0, fem.u, 3 * fem.nnodes * sizeof(double));
    so.ftol = 1e-11; so.max_steps = 100000;
    CHECK(lce_fem_minimize(&fem, &m, &so, NULL, NULL, &st, NULL) == LCE_OK && st.converged == 1);
    Eref = st.energy;
    memcpy(fem.u, u0, 3 * fem.nnodes * sizeof(double));
    so.ftol = 1e-16; so.max_steps = 3000; so.etol = 1e-9; so.ewindow = 20;
    lce_fem_static_create(&A, &fem, &sp);
    CHECK(lce_fem_minimize(&fem, &m, &so, &sp, &A, &st, &ev) == LCE_OK);
    CHECK_MSG(st.converged == 2 && ev < 3000, "etol stop: converged %d after %ld evaluations", st.converged, ev);
    CHECK_MSG(fabs(st.energy - Eref) <= 1e-8 * fabs(Eref), "etol stop at E %.15g, converged E %.15g", st.energy, Eref);
    memcpy(u1, fem.u, 3 * fem.nnodes * sizeof(double));
    /* interrupted at 25 evaluations (inside an etol window), packed, resumed */
    n = interrupt_and_pack(&fem, &m, &so, &sp, &A, &B, u0, &ev1, &buf);
    CHECK(lce_fem_static_unpack(&B, buf, n) == LCE_OK && B.ev_mark == A.ev_mark && B.e_mark == A.e_mark);
    so.max_steps = 3000;
    CHECK(lce_fem_minimize(&fem, &m, &so, &sp, &B, &st, &ev2) == LCE_OK && st.converged == 2);
    CHECK(ev1 + ev2 == ev && memcmp(u1, fem.u, 3 * fem.nnodes * sizeof(double)) == 0);
    /* off: the unreachable ftol runs to max_steps */
    memcpy(fem.u, u0, 3 * fem.nnodes * sizeof(double));
    so.etol = 0; so.max_steps = 400;
    CHECK(lce_fem_minimize(&fem, &m, &so, NULL, NULL, &st, NULL) == LCE_ERR_NOCONV && st.converged == 0);
    free(buf); free(u0); free(u1);
    lce_fem_static_free(&A); lce_fem_static_free(&B);
    lce_fem_free(&fem);
}

/* tangent preconditioner (precond = 5): the coloured, banded K (ny > 1: S^T K S / ny, S copying an
   (x, z) field to every y) equals the force differences along random directions (so no column
   landed in the wrong place and the diagonal is whole); the minimisation reaches the Fourier
   route's energy with the build counted; interrupted after the build, packed and resumed it is
   bitwise the uninterrupted run with the same total count */
static void test_tangent(void)
{
    int pass;
    for (pass = 0; pass < 4; pass++) {
        /* nx = 16 (16 mod 5 = 1: the periodic wrap's extra colour), 20, and a 3D 12 x 3 x 9 (its
           minimisation and resume also with the tangent on all y-modes) */
        lce_fem_t fem;
        lce_fem_mesh_options_t o = pass < 2 ? mesh(0.1, 0.1 / 16, 0.1, pass ? 20 : 16, 1, 17) : mesh(0.1, 0.025, 0.1, 12, 3, 9);
        lce_material_t m = nhs(2.0);
        lce_fem_static_options_t sp = lce_fem_static_options_default();
        lce_fem_static_t S, B;
        lce_fem_stats_t st;
        lce_fem_solve_options_t so = lce_fem_solve_options_default();
        long n3, n2, i, ev = 0, ev1 = 0, ev2 = 0, N, bw, r, j, ncol, nb;
        double *v, *fp, *fm, *up, *Kv, *w, *u1, *buf, E, e, err = 0, ref = 0, E2;
        int nx = o.n[0], ny = o.n[1], jj, q;
        lce_rng_t rng;
        lce_fem_create(&fem, &o);
        noise(&fem, 0.03, 5);
        n3 = 3 * fem.nnodes; n2 = (long)nx * o.n[2];
        sp.precond = 5;
        if (pass == 3) sp.tangent_modes = 0;
        CHECK(lce_fem_static_create(&S, &fem, &sp) == LCE_OK);
        if (ny > 1) CHECK(lce__fst_fourier_setup(&S, &fem, &m, 0, 0, &ev) == LCE_OK);
        CHECK(lce__fst_tangent_setup(&S, &fem, &m, &ev) == LCE_OK && S.ntan > 0);
        ncol = (5 + nx % 5) * 5 * 3 + 1;
        CHECK_MSG(ev <= ncol && ev > ncol - 3 * (5 + nx % 5), "tangent build: %ld evaluations (at most %ld)", ev, ncol);
        N = S.ntan; bw = S.tanbw;
        v = (double *)calloc(3 * n2, sizeof(double)); fp = (double *)malloc(n3 * sizeof(double));
        fm = (double *)malloc(n3 * sizeof(double)); up = (double *)malloc(n3 * sizeof(double));
        Kv = (double *)calloc(N, sizeof(double)); w = (double *)calloc(N, sizeof(double));
        u1 = (double *)malloc(n3 * sizeof(double));
        lce_rng_seed(&rng, 9);
        for (i = 0; i < 3 * n2; i++) if (S.tanpos[i] >= 0) v[i] = lce_rng_uniform(&rng) - 0.5;
        e = 1e-6 * fem.h[2];
        for (q = 0; q < 2; q++) {   /* u +- e S v */
            for (i = 0; i < n3; i++) up[i] = fem.u[i];
            for (i = 0; i < n2; i++) for (jj = 0; jj < ny; jj++) for (r = 0; r < 3; r++)
                up[3 * lce_fem_node(&fem, (int)(i % nx), jj, (int)(i / nx)) + r] += (q ? -e : e) * v[3 * i + r];
            lce_fem_forces(&fem, &m, up, q ? fm : fp, &E);
        }
        /* (L L^T - shift) v from the band factor */
        for (i = 0; i < 3 * n2; i++) if (S.tanpos[i] >= 0) w[S.tanpos[i]] = v[i];
        {
            double *y = (double *)calloc(N, sizeof(double));
            for (r = 0; r < N; r++) for (j = r; j < N && j <= r + bw; j++) y[r] += S.tanL[j * (bw + 1) + (j - r)] * w[j];
            for (r = 0; r < N; r++) for (j = (r - bw > 0 ? r - bw : 0); j <= r; j++) Kv[r] += S.tanL[r * (bw + 1) + (r - j)] * y[j];
            for (r = 0; r < N; r++) Kv[r] = ny * (Kv[r] - S.tanshift * w[r]);   /* the block is S^T K S / ny */
            free(y);
        }
        for (i = 0; i < n2; i++) for (r = 0; r < 3; r++) if (S.tanpos[3 * i + r] >= 0) {
            double fd = 0;   /* S^T of the force difference */
            for (jj = 0; jj < ny; jj++) {
                long a = 3 * lce_fem_node(&fem, (int)(i % nx), jj, (int)(i / nx)) + r;
                fd += -(fp[a] - fm[a]) / (2 * e);
            }
            err = fmax(err, fabs(Kv[S.tanpos[3 * i + r]] - fd)); ref = fmax(ref, fabs(fd));
        }
        if (pass < 3) CHECK_MSG(err <= 1e-5 * ref, "tangent K v against force differences (%d x %d): %.3e of %.3e", nx, ny, err, ref);
        /* the minimisation: the Fourier route's energy, the build counted */
        so.ftol = 1e-10; so.max_steps = 20000;
        memcpy(up, fem.u, n3 * sizeof(double));
        lce_fem_static_free(&S);
        CHECK(lce_fem_static_create(&S, &fem, &sp) == LCE_OK);
        CHECK(lce_fem_minimize(&fem, &m, &so, &sp, &S, &st, &ev) == LCE_OK && st.converged);
        CHECK(ev == S.evals && ev > ncol - 3 * (5 + nx % 5));
        E = st.energy;
        memcpy(u1, fem.u, n3 * sizeof(double));
        memcpy(fem.u, up, n3 * sizeof(double));
        CHECK(lce_fem_minimize(&fem, &m, &so, NULL, NULL, &st, NULL) == LCE_OK);
        E2 = st.energy;
        CHECK_MSG(fabs(E - E2) <= 1e-12 * fabs(E2), "tangent route E %.15g, Fourier route %.15g", E, E2);
        /* interrupted 30 evaluations after the build, packed, resumed: bitwise, same count */
        memcpy(fem.u, up, n3 * sizeof(double));
        lce_fem_static_reset(&S);
        so.max_steps = ncol + 30;
        CHECK(lce_fem_minimize(&fem, &m, &so, &sp, &S, &st, &ev1) == LCE_ERR_NOCONV);
        nb = lce_fem_static_pack_size(&S, 1);
        buf = (double *)malloc(nb * sizeof(double));
        lce_fem_static_pack(&S, 1, buf);
        lce_fem_static_create(&B, &fem, &sp);
        CHECK(lce_fem_static_unpack(&B, buf, nb) == LCE_OK && B.tan_resume == 1);
        so.max_steps = 20000;
        CHECK(lce_fem_minimize(&fem, &m, &so, &sp, &B, &st, &ev2) == LCE_OK);
        CHECK_MSG(ev1 + ev2 == ev && memcmp(u1, fem.u, n3 * sizeof(double)) == 0,
                  "tangent resume: %ld + %ld evaluations (unbroken %ld), state %s", ev1, ev2, ev,
                  memcmp(u1, fem.u, n3 * sizeof(double)) ? "differs" : "equal");
        /* a converged start: the one evaluation that tests it, no tangent built (76-91 more) */
        lce_fem_static_reset(&B);
        CHECK(lce_fem_minimize(&fem, &m, &so, &sp, &B, &st, &ev2) == LCE_OK);
        CHECK_MSG(ev2 == 1 && st.converged && B.ntan == 0, "a converged start: %ld evaluations, tangent %s", ev2, B.ntan ? "built" : "not built");
        lce_fem_static_free(&S); lce_fem_static_free(&B);
        free(v); free(fp); free(fm); free(up); free(Kv); free(w); free(u1); free(buf);
        lce_fem_free(&fem);
    }
}

/* the tangent on the y-Fourier modes (tangent_modes 0 = all, 2). On a Kuhn-split mesh (the same
   tets in every cell: invariant under a shift by one plane) in a state uniform along y, the
   block-circulant H0 inverts K + s I: H0 ((K + s) v) = v for random 3D v, K v by central force
   differences; ny = 10 (planes 0 and 5 perturbed together), 6 (one plane) and 3 (< 5: couplings
   that wrap add). The default mirrored split repeats only every two planes (its tangent's modes
   are the mean of the two): there, and with 2 modes and the Fourier part on the rest, H0 is
   symmetric positive definite, a.H0 b = b.H0 a, a.H0 a > 0 */
static void test_tangent_modes(void)
{
    int pass;
    for (pass = 0; pass < 5; pass++) {
        int nyy = pass == 0 || pass >= 3 ? 10 : pass == 1 ? 6 : 3;
        lce_fem_t fem;
        lce_fem_mesh_options_t o = mesh(0.1, 0.1 * nyy / 12, 0.1, 12, nyy, 9);
        lce_material_t m = nhs(2.0);
        lce_fem_static_options_t sp = lce_fem_static_options_default();
        lce_fem_static_t S;
        long n3, i, a, ev = 0;
        double *v, *fp, *fm, *up, *r, *z, *z2, E, e, err = 0, ref = 0;
        int nx = o.n[0], jj, k, q;
        lce_rng_t rng;
        if (pass < 3) o.split = LCE_FEM_SPLIT_KUHN;
        lce_fem_create(&fem, &o);
        noise(&fem, 0.003, 7);
        for (i = 0; i < nx; i++) for (k = 0; k < o.n[2]; k++) for (jj = 1; jj < nyy; jj++)   /* uniform along y */
            for (q = 0; q < 3; q++) fem.u[3 * lce_fem_node(&fem, (int)i, jj, k) + q] = fem.u[3 * lce_fem_node(&fem, (int)i, 0, k) + q];
        n3 = 3 * fem.nnodes;
        sp.precond = 5; sp.tangent_modes = pass == 4 ? 2 : 0;
        CHECK(lce_fem_static_create(&S, &fem, &sp) == LCE_OK);
        lce__fst_precond(&fem, &m, 0, S.dinv);   /* as lce_fem_minimize: the Fourier part masks clamped dofs by it */
        CHECK(lce__fst_fourier_setup(&S, &fem, &m, 0, 0, &ev) == LCE_OK);
        ev = 0;
        CHECK(lce__fst_tangent_setup(&S, &fem, &m, &ev) == LCE_OK && S.ntan > 0);
        CHECK_MSG(S.ntanq == (pass == 4 ? 2 : nyy / 2 + 1), "tangent modes: %d (ny %d)", S.ntanq, nyy);
        CHECK_MSG(ev == (5 + nx % 5) * 5 * 3 + 1, "tangent build with %d modes: %ld evaluations", S.ntanq, ev);
        v = (double *)calloc(n3, sizeof(double)); fp = (double *)malloc(n3 * sizeof(double));
        fm = (double *)malloc(n3 * sizeof(double)); up = (double *)malloc(n3 * sizeof(double));
        r = (double *)calloc(n3, sizeof(double)); z = (double *)calloc(n3, sizeof(double));
        z2 = (double *)calloc(n3, sizeof(double));
        lce_rng_seed(&rng, 11);
        for (a = 0; a < fem.nnodes; a++) if (!lce_fem_node_fixed(&fem, a)) for (q = 0; q < 3; q++) v[3 * a + q] = lce_rng_uniform(&rng) - 0.5;
        if (pass < 3) {
            e = 1e-6 * fem.h[2];
            for (q = 0; q < 2; q++) {
                for (i = 0; i < n3; i++) up[i] = fem.u[i] + (q ? -e : e) * v[i];
                lce_fem_forces(&fem, &m, up, q ? fm : fp, &E);
            }
            for (i = 0; i < n3; i++) r[i] = -(fp[i] - fm[i]) / (2 * e) + S.tanshift * v[i];
            lce__fst_tangent_apply(&S, &fem, r, z);
            for (i = 0; i < n3; i++) { err = fmax(err, fabs(z[i] - v[i])); ref = fmax(ref, fabs(v[i])); }
            CHECK_MSG(err <= 1e-5 * ref, "tangent modes (ny %d, %d modes): H0 (K + s) v - v %.3e of %.3e (shift %.2e)",
                      nyy, S.ntanq, err, ref, S.tanshift);
        } else {
            double ab, ba;
            for (a = 0; a < fem.nnodes; a++) if (!lce_fem_node_fixed(&fem, a)) for (q = 0; q < 3; q++) r[3 * a + q] = lce_rng_uniform(&rng) - 0.5;
            lce__fst_tangent_apply(&S, &fem, v, z);
            lce__fst_tangent_apply(&S, &fem, r, z2);
            ab = lce__fst_dot(r, z, n3); ba = lce__fst_dot(v, z2, n3);
            CHECK_MSG(fabs(ab - ba) <= 1e-12 * fabs(ab) && lce__fst_dot(v, z, n3) > 0 && lce__fst_dot(r, z2, n3) > 0,
                      "tangent %d modes (mirrored split): a.H0 b %.15g, b.H0 a %.15g", S.ntanq, ab, ba);
        }
        lce_fem_static_free(&S);
        free(v); free(fp); free(fm); free(up); free(r); free(z); free(z2);
        lce_fem_free(&fem);
    }
}

/* lce_fem_lowest_mode against the dense Hessian: a small noisy NH-spont slab (36 free nodes),
   K by central differences column by column, the lowest eigenvalue of M^-1/2 K M^-1/2 by
   Jacobi; LOBPCG with each preconditioner gives it to 1e-6, from a random start and from a
   neighbour's mode; the mode is M-orthogonal to nothing but is a Rayleigh minimiser: its
   quotient is that eigenvalue; fem->u is unchanged. */
static void test_lowest_mode_dense(void)
{
    lce_fem_t fem;
    lce_fem_mesh_options_t o = mesh(0.2, 0.15, 0.1, 4, 3, 4);
    lce_material_t m = nhs(1.6);
    lce_fem_stability_t s;
    long n3, nf = 0, i, j, a, *dof, ev0;
    double *K, *w, *V, *u0, *fp, *fm, *mode, E, e = 1e-6, lmin, unit;
    int pc;
    CHECK(lce_fem_create(&fem, &o) == LCE_OK);
    noise(&fem, 0.3, 11);
    n3 = 3 * fem.nnodes;
    dof = (long *)malloc(n3 * sizeof(long));
    for (a = 0; a < fem.nnodes; a++) if (!lce_fem_node_fixed(&fem, a)) for (i = 0; i < 3; i++) dof[nf++] = 3 * a + i;
    K = (double *)malloc(nf * nf * sizeof(double)); w = (double *)malloc(nf * sizeof(double));
    V = (double *)malloc(nf * nf * sizeof(double)); u0 = (double *)malloc(n3 * sizeof(double));
    fp = (double *)malloc(n3 * sizeof(double)); fm = (double *)malloc(n3 * sizeof(double));
    mode = (double *)calloc(n3, sizeof(double));
    memcpy(u0, fem.u, n3 * sizeof(double));
    for (j = 0; j < nf; j++) {
        memcpy(fem.u, u0, n3 * sizeof(double)); fem.u[dof[j]] += e;
        CHECK(lce_fem_forces(&fem, &m, fem.u, fp, &E) == LCE_OK);
        memcpy(fem.u, u0, n3 * sizeof(double)); fem.u[dof[j]] -= e;
        CHECK(lce_fem_forces(&fem, &m, fem.u, fm, &E) == LCE_OK);
        for (i = 0; i < nf; i++)
            K[i * nf + j] = -(fp[dof[i]] - fm[dof[i]]) / (2 * e) / sqrt(fem.mass[dof[i] / 3] * fem.mass[dof[j] / 3]);
    }
    memcpy(fem.u, u0, n3 * sizeof(double));
    for (i = 0; i < nf; i++) for (j = 0; j < i; j++) K[i * nf + j] = K[j * nf + i] = 0.5 * (K[i * nf + j] + K[j * nf + i]);
    lce__jacobi_n((int)nf, K, w, V);
    lmin = w[0];
    for (i = 1; i < nf; i++) if (w[i] < lmin) lmin = w[i];
    unit = m.mu / (fem.L[2] * fem.L[2]);
    for (pc = 0; pc <= 2; pc++) {
        lce_fem_static_options_t sp = lce_fem_static_options_default();
        sp.precond = pc;
        CHECK(lce_fem_lowest_mode(&fem, &m, &sp, 1e-8, 2000, NULL, &s) == LCE_OK);
        if (getenv("LCE_DEBUG")) printf("precond %d: lambda %.12g dense %.12g bound %.2e iters %d evals %ld\n", pc, s.lambda, lmin / unit, s.bound, s.iters, s.evals);
        CHECK(s.converged == 1);
        CHECK_NEAR(s.lambda, lmin / unit, 1e-6, 0);
        CHECK(s.lambda - s.bound <= lmin / unit + 1e-9 && lmin / unit <= s.lambda + 1e-9);
    }
    for (i = 0; i < n3; i++) CHECK(fem.u[i] == u0[i]);
    /* the mode returned; restarting from it converges at once to the same lambda */
    CHECK(lce_fem_lowest_mode(&fem, &m, NULL, 1e-8, 2000, mode, &s) == LCE_OK);
    CHECK_NEAR(lce__fst_maxnode(mode, n3), 1.0, 1e-14, 0);
    for (a = 0; a < fem.nnodes; a++) if (lce_fem_node_fixed(&fem, a)) CHECK(mode[3 * a] == 0 && mode[3 * a + 2] == 0);
    ev0 = s.evals;
    CHECK(lce_fem_lowest_mode(&fem, &m, NULL, 1e-8, 2000, mode, &s) == LCE_OK);
    CHECK(s.converged == 1 && s.evals < ev0);
    CHECK_NEAR(s.lambda, lmin / unit, 1e-6, 0);
    free(dof); free(K); free(w); free(V); free(u0); free(fp); free(fm); free(mode);
    lce_fem_free(&fem);
}

/* The flat NH-spont slab in plane strain (n0 = x, 24 x 1 x 25 nodes, h = t/24): its lowest
   eigenvalue at the homogeneous state falls through zero between lambda_s = 2.0 and 2.6, around
   Biot's 2.2428 (section 9, bulk 100 mu), so a static solve from the flat state at 2.6 without
   noise stops at a saddle that lowest_mode exposes (lambda < 0), and one at 2.0 at a minimum. */
static void test_lowest_mode_flat(void)
{
    double ls[2] = {2.0, 2.6}, lam[2];
    int q;
    for (q = 0; q < 2; q++) {
        lce_fem_t fem;
        lce_fem_mesh_options_t o = mesh(0.1, 0.1 / 24, 0.1, 24, 1, 25);
        lce_material_t m = nhs(ls[q]);
        lce_fem_solve_options_t so = lce_fem_solve_options_default();
        lce_fem_stats_t st;
        lce_fem_stability_t s;
        m.n0[0] = 1; m.n0[1] = 0; m.n0[2] = 0;
        CHECK(lce_fem_create(&fem, &o) == LCE_OK);
        so.ftol = 1e-9; so.max_steps = 20000;
        CHECK(lce_fem_minimize(&fem, &m, &so, NULL, NULL, &st, NULL) == LCE_OK);
        CHECK(lce_fem_lowest_mode(&fem, &m, NULL, 1e-3, 1000, NULL, &s) == LCE_OK);
        CHECK(s.converged == 1);
        lam[q] = s.lambda;
        if (getenv("LCE_DEBUG")) printf("flat ls %.2f: lambda %.6g bound %.2e iters %d evals %ld (solve %ld)\n", ls[q], s.lambda, s.bound, s.iters, s.evals, st.steps);
        lce_fem_free(&fem);
    }
    CHECK(lam[0] > 0 && lam[1] < 0);
}

/* the time-left estimate: linear convergence extrapolated to ftol; a stalled residual (a crease
   nucleating) is "unknown" (-1), never "none left" (0, which made the progress line show only the
   other stages' time); a residual below ftol leaves 0 */
static void test_eta(void)
{
    lce_fem_static_t st;
    int i;
    memset(&st, 0, sizeof st);
    lce_fem_static_reset(&st);
    for (i = 0; i < 40; i++) { st.iter = i; st.evals = i + 1; lce__fst_eta(&st, pow(10.0, -0.1 * i), 1e-8); }
    /* best residual 10^-3.9 after 40 evaluations at a decade per 10: 41 more to 1e-8 */
    CHECK_MSG(fabs(st.eta_evals - 41) < 1e-6, "decreasing: eta %g evaluations (41)", st.eta_evals);
    memset(&st, 0, sizeof st);
    lce_fem_static_reset(&st);
    for (i = 0; i < 40; i++) { st.iter = i; st.evals = i + 1; lce__fst_eta(&st, 1.0 + 0.01 * i, 1e-8); }
    CHECK_MSG(st.eta_evals == -1, "stalled: eta %g evaluations (unknown, -1)", st.eta_evals);
    memset(&st, 0, sizeof st);
    lce_fem_static_reset(&st);
    for (i = 0; i < 40; i++) { st.iter = i; st.evals = i + 1; lce__fst_eta(&st, pow(10.0, -0.3 * i), 1e-8); }
    CHECK_MSG(st.eta_evals == 0, "below ftol: eta %g evaluations (0)", st.eta_evals);
}

int main(void)
{
    test_fft();
    test_fourier_apply();
    test_quadratic();
    test_energy_decrease();
    test_patch();
    test_inverted_trial();
    test_forces_only();
    test_threads();
    test_eta();
    test_resume_and_count(0);
    test_resume_and_count(1);
    test_fourier_measured();
    test_fourier_keep();
    test_etol();
    test_tangent();
    test_tangent_modes();
    test_lowest_mode_dense();
    test_lowest_mode_flat();
    return TEST_REPORT();
}
