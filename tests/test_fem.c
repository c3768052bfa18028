/* Tests of section 8 (finite elements): mesh, forces, patch tests, symmetry, integrator,
   checkpoints, the driver's resume, a small neo-Hookean crease and the self-contact of its fold.
   Runs in ~30 s at -O2. */
#define _POSIX_C_SOURCE 200809L
#define LCE_IMPLEMENTATION
#include "../lce.h"
#include "harness.h"
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <unistd.h>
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
    m.n0[0] = 1; m.n0[1] = 0; m.n0[2] = 0;
    return m;
}

static double maxabs(const double *a, long n)
{
    double m = 0;
    long i;
    for (i = 0; i < n; i++) if (fabs(a[i]) > m) m = fabs(a[i]);
    return m;
}

/* ---- mesh: counts, volumes, conformity across periodic seams -------------------------- */
static int cmp3(const void *a, const void *b)
{
    const long *x = (const long *)a, *y = (const long *)b;
    int q;
    for (q = 0; q < 3; q++) if (x[q] != y[q]) return x[q] < y[q] ? -1 : 1;
    return 0;
}
static void test_mesh(int nx, int ny, int nz, int split)
{
    lce_fem_t fem;
    lce_fem_mesh_options_t o = mesh(0.3, 0.2, 0.1, nx, ny, nz);
    long t, nf, i, bad = 0, boundary = 0, nonmatch = 0;
    long *faces;
    double msum = 0;
    o.split = split;
    CHECK(lce_fem_create(&fem, &o) == LCE_OK);
    CHECK(fem.ntets == 6L * nx * ny * (nz - 1));
    for (i = 0; i < fem.nnodes; i++) msum += fem.mass[i];
    CHECK_NEAR(msum, 0.3 * 0.2 * 0.1, 1e-12, 0); /* lumped volumes sum to the slab volume */
    faces = (long *)malloc(4 * 3 * fem.ntets * sizeof(long));
    for (t = 0; t < fem.ntets; t++) {
        int nd[4], f, q, r;
        lce_fem_tet_nodes(&fem, t, nd);
        for (f = 0; f < 4; f++) {
            long v[3], tmp;
            int m = 0;
            for (q = 0; q < 4; q++) if (q != f) v[m++] = nd[q];
            for (q = 0; q < 3; q++) for (r = q + 1; r < 3; r++) if (v[r] < v[q]) { tmp = v[q]; v[q] = v[r]; v[r] = tmp; }
            memcpy(faces + 3 * (4 * t + f), v, sizeof v);
        }
    }
    nf = 4 * fem.ntets;
    qsort(faces, (size_t)nf, 3 * sizeof(long), cmp3);
    /* every face is shared by exactly two tets, except faces on the bottom or top layer */
    for (i = 0; i < nf;) {
        long j = i + 1;
        while (j < nf && cmp3(faces + 3 * i, faces + 3 * j) == 0) j++;
        if (j - i == 2) { /* interior */ }
        else if (j - i == 1) {
            long nxy = (long)nx * ny, k0 = faces[3 * i] / nxy, k1 = faces[3 * i + 1] / nxy, k2 = faces[3 * i + 2] / nxy;
            if ((k0 == 0 && k1 == 0 && k2 == 0) || (k0 == nz - 1 && k1 == nz - 1 && k2 == nz - 1)) boundary++;
            else nonmatch++;
        } else bad++;
        i = j;
    }
    if (ny == 1 || nx == 1) bad = 0; /* a one-node period: a cuboid's two y (x) faces are the same
                                         nodes, so faces are shared more than twice by design */
    CHECK_MSG(nonmatch == 0 && bad == 0, "mesh %dx%dx%d split %d: %ld unmatched faces, %ld over-shared", nx, ny, nz, split, nonmatch, bad);
    /* with nx, ny >= 2: 2 triangles per cuboid face on the top and bottom */
    if (nx >= 2 && ny >= 2) CHECK(boundary == 4L * nx * ny);
    free(faces);
    lce_fem_free(&fem);
}

/* element fraction of the nodal bulk term (vol_element) for the kernel tests below */
static double g_beta = 0;

/* ---- forces = -dE/du by central differences; inlined NH kernel = lce_law_pk1 path ------- */
static void test_fd(lce_material_t m, int volumetric, const char *name)
{
    lce_fem_t fem;
    lce_fem_mesh_options_t o = mesh(0.5, 0.4, 0.3, 5, 4, 4);
    lce_rng_t rng;
    double E, err = 0, fs = 0;
    long a;
    int q;
    o.volumetric = volumetric;
    if (volumetric == LCE_FEM_VOL_NODAL) o.vol_element = g_beta;
    lce_fem_create(&fem, &o);
    lce_rng_seed(&rng, 7);
    lce_fem_perturb(&fem, 0.01, &rng);
    CHECK(lce_fem_forces(&fem, &m, fem.u, fem.f, &E) == LCE_OK);
    for (a = (long)fem.nx * fem.ny; a < fem.nnodes; a++)
        for (q = 0; q < 3; q++) {
            double h = 1e-6, Ep, Em, s = fem.u[3 * a + q], fd;
            fem.u[3 * a + q] = s + h; lce_fem_forces(&fem, &m, fem.u, NULL, &Ep);
            fem.u[3 * a + q] = s - h; lce_fem_forces(&fem, &m, fem.u, NULL, &Em);
            fem.u[3 * a + q] = s;
            fd = -(Ep - Em) / (2 * h);
            if (fabs(fd - fem.f[3 * a + q]) > err) err = fabs(fd - fem.f[3 * a + q]);
            if (fabs(fd) > fs) fs = fabs(fd);
        }
    /* central differences: O(h^2) truncation plus eps E / h round-off, ~1e-9 of the force scale */
    CHECK_MSG(err < 1e-7 * fs, "%s: max |f + dE/du| = %g, force scale %g", name, err, fs);
    lce_fem_free(&fem);
}

/* vol_element: beta = 1 in nodal mode is the element form (energy and forces, every kernel);
   0 < beta < 1 lies between them on a non-uniform state and changes nothing on a uniform F;
   out of [0, 1] is refused */
static void test_vol_element(void)
{
    int law, b;
    for (law = 0; law < 3; law++) {
        lce_material_t m = nhs(1.7);
        double E[3], Eu[2], *f[3];
        long a;
        int k;
        if (law == 1) { m = lce_material_default(LCE_LAW_NI); m.bulk = 100; m.lambda_s = 1.8; m.alpha = 0.05; m.f = 0.7; }
        for (b = 0; b < 3; b++) {
            lce_fem_mesh_options_t o = mesh(0.5, 0.4, 0.3, 6, 5, 4);
            lce_fem_t fem;
            lce_rng_t rng;
            o.volumetric = b == 2 ? LCE_FEM_VOL_ELEMENT : LCE_FEM_VOL_NODAL;
            o.vol_element = b == 0 ? 1.0 : b == 1 ? 0.3 : 0.0;
            lce__fem_generic_only = law == 2;
            lce_fem_create(&fem, &o);
            if (b < 2) {   /* uniform F: nodal J = element J, the fraction cannot matter */
                double E0;
                fem.Fbar[0] = 1.1; fem.Fbar[4] = 0.95; fem.Fbar[1] = 0.05;
                lce_fem_forces(&fem, &m, fem.u, NULL, &Eu[b]);
                o.vol_element = 0; lce_fem_free(&fem); lce_fem_create(&fem, &o);
                fem.Fbar[0] = 1.1; fem.Fbar[4] = 0.95; fem.Fbar[1] = 0.05;
                lce_fem_forces(&fem, &m, fem.u, NULL, &E0);
                CHECK_NEAR(Eu[b], E0, 1e-13, 0);
                o.vol_element = b == 0 ? 1.0 : 0.3; lce_fem_free(&fem); lce_fem_create(&fem, &o);
            }
            lce_rng_seed(&rng, 11);
            lce_fem_perturb(&fem, 0.02, &rng);
            f[b] = (double *)malloc(3 * fem.nnodes * sizeof(double));
            CHECK(lce_fem_forces(&fem, &m, fem.u, f[b], &E[b]) == LCE_OK);
            if (b == 2) {
                double d = 0;
                for (a = 0; a < 3 * fem.nnodes; a++) if (fabs(f[0][a] - f[2][a]) > d) d = fabs(f[0][a] - f[2][a]);
                CHECK_NEAR(E[0], E[2], 1e-12, 0);
                CHECK_MSG(d < 1e-11 * maxabs(f[2], 3 * fem.nnodes), "law %d: nodal beta = 1 vs element forces: %g", law, d);
            }
            lce_fem_free(&fem);
        }
        lce__fem_generic_only = 0;
        {   /* beta = 0.3 between beta = 0 (below: nodal relaxes) and 1; recompute beta = 0 */
            lce_fem_mesh_options_t o = mesh(0.5, 0.4, 0.3, 6, 5, 4);
            lce_fem_t fem; lce_rng_t rng; double E0;
            lce__fem_generic_only = law == 2;
            lce_fem_create(&fem, &o);
            lce_rng_seed(&rng, 11);
            lce_fem_perturb(&fem, 0.02, &rng);
            lce_fem_forces(&fem, &m, fem.u, NULL, &E0);
            lce__fem_generic_only = 0;
            /* E is linear in beta: E(0.3) = 0.7 E(0) + 0.3 E(1) */
            CHECK_NEAR(E[1], 0.7 * E0 + 0.3 * E[0], 1e-12, 0);
            CHECK_MSG(E0 < E[0], "law %d: nodal energy %g not below the element one %g", law, E0, E[0]);
            lce_fem_free(&fem);
        }
        for (k = 0; k < 3; k++) free(f[k]);
    }
    {
        lce_fem_mesh_options_t o = mesh(0.5, 0.4, 0.3, 4, 4, 3);
        lce_fem_t fem;
        o.vol_element = 1.5; CHECK(lce_fem_create(&fem, &o) == LCE_ERR_ARGS);
        o.vol_element = -0.1; CHECK(lce_fem_create(&fem, &o) == LCE_ERR_ARGS);
        o.vol_element = NAN; CHECK(lce_fem_create(&fem, &o) == LCE_ERR_ARGS);
    }
}

/* the seeding waves: (1, 1) + (-1, 1) is the cross-hatch 2 A cos(2 pi x/Lx) cos(2 pi y/Ly) on top,
   fading linearly to zero at the clamped bottom; only u_z moves */
static void test_perturb_wave(void)
{
    lce_fem_mesh_options_t o = mesh(0.6, 0.9, 0.2, 12, 18, 5);
    lce_fem_t fem;
    const double A = 0.01, tp = 2 * 3.14159265358979323846;
    double err = 0, uxy = 0;
    long a;
    lce_fem_create(&fem, &o);
    lce_fem_perturb_wave(&fem, A, 1, 1);
    lce_fem_perturb_wave(&fem, A, -1, 1);
    for (a = 0; a < fem.nnodes; a++) {
        double X[3], want;
        lce_fem_node_ref(&fem, a, X);
        want = lce_fem_node_fixed(&fem, a) ? 0.0 : 2 * A * (1 + X[2] / o.L[2]) * cos(tp * X[0] / o.L[0]) * cos(tp * X[1] / o.L[1]);
        if (fabs(fem.u[3 * a + 2] - want) > err) err = fabs(fem.u[3 * a + 2] - want);
        uxy += fabs(fem.u[3 * a]) + fabs(fem.u[3 * a + 1]);
    }
    CHECK_MSG(err < 1e-15 && uxy == 0, "cross-hatch seed: max |u_z - 2A cos cos s(z)| = %g, sum |u_x| + |u_y| = %g", err, uxy);
    CHECK(fem.u[3 * lce_fem_node(&fem, 0, 0, 0) + 2] == 0);                         /* clamped bottom */
    CHECK(fabs(fem.u[3 * lce_fem_node(&fem, 0, 0, fem.nz - 1) + 2] - 2 * A) < 1e-15); /* crest */
    lce_fem_free(&fem);
}

/* surface curvature of a prescribed top surface z = A cos(k x) (cos(k y)): A k^2 at the crest,
   to the central differences' (k h)^2 / 12 */
static void test_curvature(void)
{
    int d;
    for (d = 0; d < 2; d++) {
        lce_fem_mesh_options_t o = mesh(1.0, 1.0, 0.2, 64, d ? 64 : 1, 3);
        lce_fem_t fem;
        const double A = 0.01, k = 2 * 3.14159265358979323846, want = A * k * k;
        int i, j, ij[2];
        double got;
        lce_fem_create(&fem, &o);
        for (j = 0; j < fem.ny; j++)
            for (i = 0; i < fem.nx; i++) {
                long a = lce_fem_node(&fem, i, j, fem.nz - 1);
                fem.u[3 * a + 2] = A * cos(k * i * fem.h[0]) * (d ? cos(k * j * fem.h[1]) : 1.0);
            }
        got = lce_fem_surface_curvature(&fem, ij);
        CHECK_MSG(fabs(got - want) < 2e-3 * want, "%s: max curvature %g, want %g", d ? "3D" : "profile", got, want);
        CHECK_MSG((ij[0] == 0 || ij[0] == 32) && (!d || ij[1] == 0 || ij[1] == 32), "max curvature at (%d, %d), want a crest", ij[0], ij[1]);
        memset(fem.u, 0, 3 * fem.nnodes * sizeof(double));
        CHECK(lce_fem_surface_curvature(&fem, NULL) < 1e-12);
        lce_fem_free(&fem);
    }
}

/* principal curvature of r(X, Y) = (X + B sin kX, Y, A cos kX cos kY + C cos(kX + kY)) (the
   profile: A cos kX), from its analytic derivatives: the reference of the pattern-scale curvature */
static double curv_ref(double A, double B, double C, double k, double X, double Y, int d)
{
    double cx = cos(k * X), sx = sin(k * X), cy = d ? cos(k * Y) : 1, sy = d ? sin(k * Y) : 0;
    double co = d ? C * cos(k * (X + Y)) : 0, so = d ? C * sin(k * (X + Y)) : 0;
    double rX[3] = {1 + B * k * cx, 0, -A * k * sx * cy - k * so}, rY[3] = {0, 1, -A * k * cx * sy - k * so};
    double rXX[3] = {-B * k * k * sx, 0, -A * k * k * cx * cy - k * k * co}, rXY[3] = {0, 0, A * k * k * sx * sy - k * k * co};
    double rYY[3] = {0, 0, d ? -A * k * k * cx * cy - k * k * co : 0}, n[3], nn, E, F, G, L, M, N, D, H, K;
    lce_v3_cross(n, rX, rY);
    nn = lce_v3_norm(n);
    n[0] /= nn; n[1] /= nn; n[2] /= nn;
    E = lce_v3_dot(rX, rX); F = lce_v3_dot(rX, rY); G = lce_v3_dot(rY, rY);
    L = lce_v3_dot(rXX, n); M = lce_v3_dot(rXY, n); N = lce_v3_dot(rYY, n);
    D = E * G - F * F; H = (E * N - 2 * F * M + G * L) / (2 * D); K = (L * N - M * M) / D;
    return fabs(H) + sqrt(H * H - K > 0 ? H * H - K : 0);
}

/* pattern-scale curvature: a smooth surface (an in-plane wave, a cross-hatch and an oblique
   stripe, so every derivative term counts) plus a one-node zig-zag. The zig-zag dominates the
   nodal curvature; the low-passed one equals that of the smooth surface with each wave scaled by
   its window weight (the series is exact for these modes) on the doubled grid, and ignores the
   zig-zag */
static void test_curvature_smooth(void)
{
    int d;
    for (d = 0; d < 2; d++) {
        lce_fem_mesh_options_t o = mesh(1.0, 1.0, 0.2, 64, d ? 64 : 1, 3);
        lce_fem_t fem;
        const double A = 0.01, B = 0.005, C = 0.004, eps = 3e-4, k = 2 * 3.14159265358979323846;
        int i, j, g, h;
        double got, raw, want = 0, at[2];
        lce_fem_create(&fem, &o);
        for (j = 0; j < fem.ny; j++)
            for (i = 0; i < fem.nx; i++) {
                long a = lce_fem_node(&fem, i, j, fem.nz - 1);
                double X = i * fem.h[0], Y = j * fem.h[1];
                fem.u[3 * a] = B * sin(k * X);
                fem.u[3 * a + 2] = A * cos(k * X) * (d ? cos(k * Y) : 1.0) + (d ? C * cos(k * (X + Y)) : 0) + eps * (((i + j) & 1) ? -1 : 1);
            }
        for (h = 0; h < (d ? 128 : 1); h++)
            for (g = 0; g < 128; g++) {
                /* the window's weights cos^2(pi/2 |k| lmin / 2 pi), lmin = 0.3: |k| = k for the
                   in-plane wave and the profile, k sqrt 2 for the cross-hatch and the stripe */
                const double w1 = cos(0.5 * 3.14159265358979323846 * 0.3 * k / (2 * 3.14159265358979323846));
                const double w2 = cos(0.5 * 3.14159265358979323846 * 0.3 * k * sqrt(2.0) / (2 * 3.14159265358979323846));
                double c = curv_ref(A * (d ? w2 * w2 : w1 * w1), B * w1 * w1, C * w2 * w2, k, g / 128.0, h / 128.0, d);
                if (c > want) want = c;
            }
        raw = lce_fem_surface_curvature(&fem, NULL);
        got = lce_fem_surface_curvature_smooth(&fem, 0.3, at);
        CHECK_MSG(fabs(got - want) < 1e-10 * want, "%s: pattern-scale curvature %.15g, want %.15g", d ? "3D" : "profile", got, want);
        CHECK_MSG(raw > 5 * want, "%s: the zig-zag should dominate the nodal curvature: %g against %g", d ? "3D" : "profile", raw, want);
        CHECK(at[0] >= 0 && at[0] < 1 && at[1] >= 0 && at[1] < 1);
        /* a cut-off above the pattern's wavelength keeps only the mean: flat */
        CHECK(lce_fem_surface_curvature_smooth(&fem, 1.5, NULL) < 1e-12);
        CHECK(lce_fem_surface_curvature_smooth(&fem, 0, NULL) == -1);
        lce_fem_free(&fem);
    }
}

static void test_fast_vs_generic(void)
{
    lce_fem_t fem;
    lce_fem_mesh_options_t o = mesh(0.5, 0.4, 0.3, 6, 5, 5);
    lce_rng_t rng;
    double E1, E2, *f1;
    int v, law;
    for (v = 0; v < 2; v++)
        for (law = 0; law < 5; law++) {
            lce_material_t m = nhs(1.7);
            if (law == 1) { m.n0[0] = 0.6; m.n0[1] = 0.8; }  /* general G */
            if (law == 2) m = lce_material_default(LCE_LAW_NH), m.bulk = 100;
            if (law >= 3) { m = lce_material_default(LCE_LAW_NI); m.bulk = 100; m.lambda_s = 1.8; m.alpha = 0.05; }
            if (law == 4) { m.f = 0.6; m.n0[0] = 0.6; m.n0[1] = 0.8; m.alpha = 0.2; }
            o.volumetric = v;
            o.vol_element = v == LCE_FEM_VOL_NODAL ? g_beta : 0;
            lce_fem_create(&fem, &o);
            lce_rng_seed(&rng, 3);
            lce_fem_perturb(&fem, 0.02, &rng);
            f1 = (double *)malloc(3 * fem.nnodes * sizeof(double));
            lce__fem_generic_only = 0;
            lce_fem_forces(&fem, &m, fem.u, f1, &E1);
            lce__fem_generic_only = 1;
            lce_fem_forces(&fem, &m, fem.u, fem.f, &E2);
            lce__fem_generic_only = 0;
            /* same formulas, different operation order: round-off of order eps times the
               stress scale times the number of terms */
            CHECK_NEAR(E1, E2, 1e-13, 0);
            {
                long a;
                double d = 0;
                for (a = 0; a < 3 * fem.nnodes; a++) if (fabs(f1[a] - fem.f[a]) > d) d = fabs(f1[a] - fem.f[a]);
                CHECK_MSG(d < 1e-12 * maxabs(f1, 3 * fem.nnodes), "kernel vs lce_law_pk1: %g", d);
            }
            free(f1);
            lce_fem_free(&fem);
        }
}

/* the two-cuboid vector kernel (GNU C) does the scalar kernel's operations lane by lane:
   same energy and forces (odd nx: the last cuboid of a row goes through the scalar kernel) */
static void test_vector_vs_scalar(void)
{
#ifdef LCE__FEM_V2
    lce_fem_t fem;
    lce_rng_t rng;
    double E1, E2, *f1;
    int v, law, nx;
    for (nx = 6; nx <= 7; nx++)
        for (v = 0; v < 2; v++)
            for (law = 0; law < 3; law++) {
                lce_fem_mesh_options_t o = mesh(0.5, 0.4, 0.3, nx, 5, 4);
                lce_material_t m = nhs(1.7);
                long a;
                double d = 0;
                if (law == 1) { m.n0[0] = 0.6; m.n0[1] = 0.8; }
                if (law == 2) m = lce_material_default(LCE_LAW_NH), m.bulk = 100;
                o.volumetric = v;
                o.vol_element = v == LCE_FEM_VOL_NODAL ? g_beta : 0;
                lce_fem_create(&fem, &o);
                fem.Fbar[1] = 0.1; fem.Fbar[0] = 1.05;
                lce_rng_seed(&rng, 5);
                lce_fem_perturb(&fem, 0.03, &rng);
                f1 = (double *)malloc(3 * fem.nnodes * sizeof(double));
                lce__fem_scalar_only = 1;
                lce_fem_forces(&fem, &m, fem.u, f1, &E1);
                lce__fem_scalar_only = 0;
                lce_fem_forces(&fem, &m, fem.u, fem.f, &E2);
                CHECK_NEAR(E1, E2, 1e-15, 0);
                for (a = 0; a < 3 * fem.nnodes; a++) if (fabs(f1[a] - fem.f[a]) > d) d = fabs(f1[a] - fem.f[a]);
                CHECK_MSG(d <= 1e-15 * maxabs(f1, 3 * fem.nnodes), "vector vs scalar kernel: %g", d);
                free(f1);
                lce_fem_free(&fem);
            }
#endif
}

/* a plugged-in law (the R1/R2/USER path: material.relaxed) gives the same forces as the built-in
   law it wraps: here lce_lam_ni_fn around W_NI */
static void test_plugin_law(void)
{
    lce_fem_t fem;
    lce_fem_mesh_options_t o = mesh(0.5, 0.4, 0.3, 6, 5, 5);
    lce_material_t ni = lce_material_default(LCE_LAW_NI), us;
    lce_lam_ni_t ctx;
    lce_rng_t rng;
    double E1, E2, *f1, d = 0;
    long a;
    ni.bulk = 100; ni.lambda_s = 1.8; ni.alpha = 0.05; ni.f = 0.7;
    ctx = lce_lam_ni_make(ni.mu, ni.lambda_s, ni.alpha, ni.n0);
    us = ni; us.law = LCE_LAW_USER; us.relaxed = lce_lam_ni_fn; us.relaxed_ctx = &ctx;
    lce_fem_create(&fem, &o);
    lce_rng_seed(&rng, 13);
    lce_fem_perturb(&fem, 0.02, &rng);
    f1 = (double *)malloc(3 * fem.nnodes * sizeof(double));
    CHECK(lce_fem_forces(&fem, &ni, fem.u, f1, &E1) == LCE_OK);
    CHECK(lce_fem_forces(&fem, &us, fem.u, fem.f, &E2) == LCE_OK);
    for (a = 0; a < 3 * fem.nnodes; a++) if (fabs(f1[a] - fem.f[a]) > d) d = fabs(f1[a] - fem.f[a]);
    CHECK_NEAR(E1, E2, 1e-13, 0);
    CHECK_MSG(d < 1e-11 * maxabs(f1, 3 * fem.nnodes), "plug-in law forces differ by %g", d);
    free(f1);
    lce_fem_free(&fem);
}

static void test_invcbrt(void)
{
    double J, worst = 0;
    for (J = 0.5; J < 1.6; J += 1e-4) {
        double a = lce__fem_invcbrt(J), b = 1.0 / cbrt(J);
        if (fabs(a - b) / b > worst) worst = fabs(a - b) / b;
    }
    CHECK_MSG(worst < 5e-16, "J^-1/3 relative error %g", worst); /* 2.25 ulp of 1 */
}

/* cos(acos(r)/3) of the W_NI eigen-solve (fit + Halley step; acos/cos only for r < -0.976)
   against libm, on a fine grid of [-1, 1] and at the ends */
static void test_cos_acos3(void)
{
    double worst = 0;
    long q;
    for (q = 0; q <= 400000; q++) {
        double r = -1.0 + q / 200000.0, a, b;
        if (r > 1) r = 1;
        a = lce__fem_cos_acos3(r); b = cos(acos(r) / 3.0);
        if (fabs(a - b) > worst) worst = fabs(a - b);
    }
    CHECK_MSG(worst < 4.5e-16, "cos(acos(r)/3) error %g", worst); /* 2 ulp of 1 */
    CHECK_NEAR(lce__fem_cos_acos3(1.0), 1.0, 3e-16, 0);
    CHECK_NEAR(lce__fem_cos_acos3(-1.0), 0.5, 5e-16, 0);
}

/* ---- patch tests ---------------------------------------------------------------------- */
static void test_patch(int volumetric)
{
    lce_fem_t fem;
    lce_fem_mesh_options_t o = mesh(0.4, 0.3, 0.2, 6, 5, 5);
    lce_material_t m = nhs(1.6);
    double F[9] = {1.05, 0.03, -0.02, 0.01, 0.97, 0.04, 0.02, -0.03, 1.08}, P[9], W, *share;
    double scale, err_int = 0, err_top = 0;
    long a, nxy, t;
    int q;
    o.volumetric = volumetric;
    lce_fem_create(&fem, &o);
    memcpy(fem.Fbar, F, sizeof F);
    CHECK(lce_fem_forces(&fem, &m, fem.u, fem.f, NULL) == LCE_OK);
    lce_law_pk1(&m, F, &W, P, NULL);
    scale = lce_m3_norm(P) * fem.h[0] * fem.h[1];
    nxy = (long)fem.nx * fem.ny;
    /* top nodes: area share = sum of 1/3 of the top triangles at the node */
    share = (double *)calloc(fem.nnodes, sizeof(double));
    for (t = 0; t < fem.ntets; t++) {
        int nd[4], f, c, ntop = 0, tri[3];
        lce_fem_tet_nodes(&fem, t, nd);
        for (c = 0; c < 4; c++)
            if (nd[c] / nxy == fem.nz - 1) { if (ntop < 3) tri[ntop] = nd[c]; ntop++; }
        if (ntop == 3) for (f = 0; f < 3; f++) share[tri[f]] += fem.h[0] * fem.h[1] / 2 / 3;
    }
    for (a = nxy; a < fem.nnodes; a++) {
        int top = a / nxy == fem.nz - 1;
        for (q = 0; q < 3; q++) {
            double expect = top ? -P[3 * q + 2] * share[a] : 0.0, e = fabs(fem.f[3 * a + q] - expect);
            if (top) { if (e > err_top) err_top = e; }
            else if (e > err_int) err_int = e;
        }
    }
    CHECK_MSG(err_int < 1e-10 * scale, "patch: interior net force %g (scale %g)", err_int, scale);
    CHECK_MSG(err_top < 1e-10 * scale, "patch: top force - nodal share of P n = %g (scale %g)", err_top, scale);
    printf("patch (%s J): interior |f| / (|P| hx hy) = %.1e, top |f - share P n| / (|P| hx hy) = %.1e\n",
           volumetric ? "element" : "nodal", err_int / scale, err_top / scale);
    /* rigid rotation: no force anywhere (NH, stress-free reference) */
    {
        double ax[3] = {0.3, -0.5, 0.8};
        lce_material_t nh = lce_material_default(LCE_LAW_NH);
        nh.bulk = 100;
        lce_m3_rot_axis(fem.Fbar, ax, 0.7);
        CHECK(lce_fem_forces(&fem, &nh, fem.u, fem.f, NULL) == LCE_OK);
        CHECK_MSG(maxabs(fem.f, 3 * fem.nnodes) < 1e-12 * fem.h[0] * fem.h[1], "rotation force %g", maxabs(fem.f, 3 * fem.nnodes));
        printf("rigid rotation: max |f| / (mu hx hy) = %.1e\n", maxabs(fem.f, 3 * fem.nnodes) / (fem.h[0] * fem.h[1]));
        m.lambda_s = 1;
        CHECK(lce_fem_forces(&fem, &m, fem.u, fem.f, NULL) == LCE_OK);
        CHECK(maxabs(fem.f, 3 * fem.nnodes) < 1e-12 * fem.h[0] * fem.h[1]);
    }
    free(share);
    lce_fem_free(&fem);
}

/* ---- +theta / -theta symmetry of the mesh ---------------------------------------------- */
static double mode_energy(lce_fem_t *fem, const lce_material_t *m, int mx, int my, double E0)
{
    long a;
    double E;
    memset(fem->u, 0, 3 * fem->nnodes * sizeof(double));
    for (a = 0; a < fem->nnodes; a++) {
        double X[3], ph, z;
        lce_fem_node_ref(fem, a, X);
        z = (X[2] + fem->L[2]) / fem->L[2];
        ph = 2 * LCE__PI * (mx * X[0] / fem->L[0] + my * X[1] / fem->L[1]);
        fem->u[3 * a + 2] = 0.01 * fem->L[2] * z * z * cos(ph);
        fem->u[3 * a] = 0.005 * fem->L[2] * z * sin(ph);
    }
    lce_fem_forces(fem, m, fem->u, NULL, &E);
    return E - E0;
}
static void test_symmetry(void)
{
    lce_fem_t fem;
    lce_fem_mesh_options_t o = mesh(0.4, 0.4, 0.1, 16, 16, 6);
    lce_material_t m = nhs(1.8);
    double E0, ep, em, rel_m = 1, rel_k = 0;
    int sp;
    for (sp = 0; sp < 2; sp++) {
        o.split = sp;
        lce_fem_create(&fem, &o);
        lce_fem_forces(&fem, &m, fem.u, NULL, &E0);
        ep = mode_energy(&fem, &m, 3, 2, E0);
        em = mode_energy(&fem, &m, 3, -2, E0);
        if (sp == 0) rel_m = fabs(ep - em) / fabs(ep);
        else rel_k = fabs(ep - em) / fabs(ep);
        lce_fem_free(&fem);
    }
    /* mirrored split: E(+theta) = E(-theta) to round-off; the plain Kuhn split is biased */
    CHECK_MSG(rel_m < 1e-9, "mirrored split: relative E(+theta) - E(-theta) = %g", rel_m);
    CHECK_MSG(rel_k > 1e-4, "kuhn split should be biased: %g", rel_k);
    printf("symmetry: |E(+theta)-E(-theta)|/E: mirrored %.2e, kuhn %.2e\n", rel_m, rel_k);
}

/* ---- failure: an inverted element is named ----------------------------------------------- */
static void test_inverted(void)
{
    lce_fem_t fem;
    lce_fem_mesh_options_t o = mesh(0.4, 0.3, 0.2, 6, 5, 5);
    lce_material_t m = nhs(1.2);
    long node;
    int nd[4], c, found = 0;
    lce_fem_create(&fem, &o);
    node = lce_fem_node(&fem, 2, 2, 2);
    fem.u[3 * node + 2] = -3 * fem.h[2]; /* push a node through the layer below */
    CHECK(lce_fem_forces(&fem, &m, fem.u, fem.f, NULL) == LCE_ERR_INVERTED);
    CHECK(fem.fail.tet >= 0 && fem.fail.J <= 0);
    lce_fem_tet_nodes(&fem, fem.fail.tet, nd);
    for (c = 0; c < 4; c++) found |= nd[c] == node;
    CHECK(found);
    fem.u[3 * node + 2] = NAN;
    CHECK(lce_fem_forces(&fem, &m, fem.u, fem.f, NULL) == LCE_ERR_NAN);
    lce_fem_free(&fem);
}

/* ---- threads: bitwise identical forces ----------------------------------------------------- */
static void test_threads(void)
{
#ifdef _OPENMP
    lce_fem_t fem;
    lce_fem_mesh_options_t o = mesh(0.5, 0.5, 0.1, 31, 27, 7); /* odd counts: the extra colour */
    lce_material_t m = nhs(1.7), ni = lce_material_default(LCE_LAW_NI);
    lce_rng_t rng;
    double E1, E2, *f1;
    int nt0 = omp_get_max_threads(), law;
    ni.bulk = 100; ni.lambda_s = 1.5;
    lce_fem_create(&fem, &o);
    lce_rng_seed(&rng, 5);
    lce_fem_perturb(&fem, 0.1 * fem.h[2], &rng);
    f1 = (double *)malloc(3 * fem.nnodes * sizeof(double));
    for (law = 0; law < 2; law++) {
        const lce_material_t *mm = law ? &ni : &m;
        omp_set_num_threads(1);
        lce_fem_forces(&fem, mm, fem.u, f1, &E1);
        omp_set_num_threads(2);
        lce_fem_forces(&fem, mm, fem.u, fem.f, &E2);
        CHECK(E1 == E2);
        CHECK(memcmp(f1, fem.f, 3 * fem.nnodes * sizeof(double)) == 0);
        omp_set_num_threads(3);
        lce_fem_forces(&fem, mm, fem.u, fem.f, &E2);
        CHECK(E1 == E2 && memcmp(f1, fem.f, 3 * fem.nnodes * sizeof(double)) == 0);
    }
    omp_set_num_threads(nt0);
    free(f1);
    lce_fem_free(&fem);
#endif
}

/* ---- undamped dynamics: energy bounded, no drift ------------------------------------------ */
typedef struct etrack { double first, last, lo, hi; long n; lce_material_t m; } etrack;
static int track(void *ctx, lce_fem_t *fem, const lce_fem_stats_t *st)
{
    etrack *T = (etrack *)ctx;
    double e = st->energy + st->kinetic;
    (void)fem;
    if (T->n == 0) T->first = T->lo = T->hi = e;
    if (e < T->lo) T->lo = e;
    if (e > T->hi) T->hi = e;
    T->last = e;
    T->n++;
    return 0;
}
static void test_energy(void)
{
    lce_fem_t fem;
    lce_fem_mesh_options_t o = mesh(0.2, 0.1, 0.1, 8, 4, 6);
    lce_material_t m = nhs(1.3);
    lce_fem_solve_options_t so = lce_fem_solve_options_default();
    lce_fem_stats_t st;
    lce_rng_t rng;
    etrack T;
    double E0, dE1, dE2;
    lce_fem_create(&fem, &o);
    lce_rng_seed(&rng, 11);
    lce_fem_perturb(&fem, 0.05 * fem.h[2], &rng);
    lce_fem_forces(&fem, &m, fem.u, NULL, &E0);
    memset(&T, 0, sizeof T);
    so.method = LCE_FEM_DAMPED; so.damping = 0; so.max_steps = 4000; so.dt_factor = 0.5;
    so.monitor = track; so.monitor_ctx = &T; so.monitor_every = 1; so.ftol = 1e-300; so.ketol = 1e-300;
    CHECK(lce_fem_relax(&fem, &m, &so, &st) == LCE_ERR_NOCONV);
    dE1 = T.hi - T.lo;
    /* symplectic Euler: the energy oscillates by O(dt) around a conserved shadow energy and does
       not drift: the spread over 4000 steps stays a small fraction of the energy moved about */
    CHECK_MSG(dE1 < 0.05 * (T.first - (E0 - (T.first - E0))) + 1e-300 || dE1 < 0.02 * fabs(T.first),
              "energy spread %g", dE1);
    /* run 4000 more: the spread must not grow (no secular drift) */
    T.lo = T.hi = T.last;
    lce_fem_relax(&fem, &m, &so, &st);
    dE2 = T.hi - T.lo;
    CHECK_MSG(dE2 < 1.5 * dE1 && fabs(T.last - T.first) < dE1 * 1.5, "energy spread %g then %g, drift %g", dE1, dE2, T.last - T.first);
    printf("undamped: total energy spread %.3e (first 4000 steps), %.3e (next 4000), net change %.3e of %.3e\n",
           dE1, dE2, T.last - T.first, T.first);
    lce_fem_free(&fem);
}

/* ---- checkpoint: interrupted + resumed == uninterrupted (bitwise) -------------------------- */
static int stop_at(void *ctx, lce_fem_t *fem, const lce_fem_stats_t *st)
{
    (void)st;
    return fem->steps >= *(long *)ctx;
}
static void test_resume(void)
{
    lce_fem_t a, b;
    lce_fem_mesh_options_t o = mesh(0.2, 0.05, 0.1, 12, 3, 7);
    lce_material_t m = nhs(1.6);
    lce_fem_solve_options_t so = lce_fem_solve_options_default();
    lce_fem_stats_t s1, s2;
    lce_rng_t rng;
    long when = 137;
    double ex[3] = {1, 2, 3}, ex2[3];
    int nex = 0, meth;
    char dir[] = "/tmp/lce_test_fem_XXXXXX", path[128];
    if (!mkdtemp(dir)) { CHECK(0); return; }
    snprintf(path, sizeof path, "%s/r.ckpt", dir);
    for (meth = 0; meth < 2; meth++) {
        so = lce_fem_solve_options_default();
        so.method = meth ? LCE_FEM_DAMPED : LCE_FEM_FIRE;
        so.ftol = 1e-7;
        lce_fem_create(&a, &o); lce_fem_create(&b, &o);
        lce_rng_seed(&rng, 9); lce_fem_perturb(&a, 0.01 * a.h[2], &rng);
        memcpy(b.u, a.u, 3 * a.nnodes * sizeof(double));
        CHECK(lce_fem_relax(&a, &m, &so, &s1) == LCE_OK);
        so.monitor = stop_at; so.monitor_ctx = &when; so.monitor_every = 1;
        CHECK(lce_fem_relax(&b, &m, &so, &s2) == LCE_ERR_INTERRUPTED);
        CHECK(lce_fem_save(&b, path, ex, 3) == LCE_OK);
        lce_fem_free(&b);
        lce_fem_create(&b, &o);
        CHECK(lce_fem_load(&b, path, ex2, 3, &nex) == LCE_OK && nex == 3 && ex2[2] == 3);
        CHECK(b.steps == when);
        so.monitor = NULL;
        CHECK(lce_fem_relax(&b, &m, &so, &s2) == LCE_OK);
        CHECK(s1.steps == s2.steps && s1.energy == s2.energy);
        CHECK(memcmp(a.u, b.u, 3 * a.nnodes * sizeof(double)) == 0);
        lce_fem_free(&a); lce_fem_free(&b);
    }
    /* a truncated or foreign checkpoint is refused */
    {
        FILE *fp = fopen(path, "r+b");
        lce_fem_mesh_options_t o2 = mesh(0.2, 0.05, 0.1, 12, 3, 8);
        if (fp) { fseek(fp, 100, SEEK_SET); fputc(0x5a, fp); fclose(fp); }
        lce_fem_create(&a, &o);
        CHECK(lce_fem_load(&a, path, NULL, 0, NULL) == LCE_ERR_FORMAT);
        lce_fem_save(&a, path, NULL, 0);
        lce_fem_create(&b, &o2);
        CHECK(lce_fem_load(&b, path, NULL, 0, NULL) == LCE_ERR_FORMAT);
        CHECK(lce_fem_load(&b, "/nonexistent/x.ckpt", NULL, 0, NULL) == LCE_ERR_IO);
        lce_fem_free(&a); lce_fem_free(&b);
    }
    remove(path);
    rmdir(dir);
}

/* ---- the small crease: a thin-in-y (plane-strain) slab, h = t/30 ------------------------------
   loading lambda_s 2.0 (flat) -> 2.42 (creased), unloading to 2.15 (creases survive below the
   loading onset: hysteresis) */
static double amp_t(lce_fem_t *fem)
{
    double h[64], mn = 1e300, mx = -1e300;
    int i;
    lce_fem_height(fem, h);
    for (i = 0; i < fem->nx * fem->ny; i++) { if (h[i] < mn) mn = h[i]; if (h[i] > mx) mx = h[i]; }
    return (mx - mn) / fem->L[2];
}
#ifndef CREASE_STEPS
#define CREASE_STEPS 6000
#endif
static void test_crease(void)
{
    lce_fem_t fem;
    lce_fem_mesh_options_t o = mesh(0.1, 0.1 / 30, 0.1, 30, 1, 31);
    lce_material_t m = nhs(2.0);
    lce_fem_solve_options_t so = lce_fem_solve_options_default();
    lce_fem_stats_t st;
    lce_rng_t rng;
    double a20, a242, a215, aflat215;
    lce_fem_create(&fem, &o);
    so.ftol = 1e-9; so.max_steps = 30000;
    so.method = LCE_FEM_FIRE; /* grows the crease out of the noise fastest (damped: ~5x slower) */
    lce_rng_split(&rng, 1, 0);
    lce_fem_perturb(&fem, 0.03 * fem.h[2], &rng);
    lce_fem_relax(&fem, &m, &so, &st);
    a20 = amp_t(&fem);
    CHECK_MSG(a20 < 0.01, "flat at lambda_s = 2.0: amp/t = %g", a20);
    m.lambda_s = 2.15;
    lce_fem_solver_reset(&fem);
    lce_rng_split(&rng, 1, 1);
    lce_fem_perturb(&fem, 0.03 * fem.h[2], &rng);
    lce_fem_relax(&fem, &m, &so, &st);
    aflat215 = amp_t(&fem);
    m.lambda_s = 2.42;
    so.max_steps = CREASE_STEPS; /* enough for the crease to grow past 10%, not to converge */
    lce_fem_solver_reset(&fem);
    lce_rng_split(&rng, 1, 2);
    lce_fem_perturb(&fem, 0.03 * fem.h[2], &rng);
    lce_fem_relax(&fem, &m, &so, &st);
    a242 = amp_t(&fem);
    CHECK_MSG(a242 > 0.10, "creased at lambda_s = 2.42: amp/t = %g", a242);
    {   /* the crease is a cusp: its curvature is set by the mesh (kappa ~ 1/h; flat: ~0) */
        double k = lce_fem_surface_curvature(&fem, NULL) * o.L[2];
        double k2 = lce_fem_surface_curvature_smooth(&fem, o.L[2] / 2, NULL) * o.L[2];
        double k4 = lce_fem_surface_curvature_smooth(&fem, o.L[2] / 4, NULL) * o.L[2];
        double k8 = lce_fem_surface_curvature_smooth(&fem, o.L[2] / 8, NULL) * o.L[2];
        printf("crease 30x1x31 at 2.42: max surface curvature kappa t = %.2f (t/h = 30); pattern scale %.2f / %.2f / %.2f "
               "(wavelengths >= t/2, t/4, t/8)\n", k, k2, k4, k8);
        CHECK_MSG(k > 5, "crease curvature kappa t = %g, want a cusp (> 5)", k);
        /* a fold: its pattern-scale curvature keeps growing as the cut-off shrinks (a smooth
           cross-hatch gives about the same value at t/2 and t/4: docs/VALIDATION.md) */
        CHECK_MSG(k4 > 10 * k2 && k8 > 10 * k4, "crease pattern-scale curvature %g / %g / %g: want a fold's growth", k2, k4, k8);
    }
    m.lambda_s = 2.15;
    lce_fem_solver_reset(&fem);
    lce_fem_relax(&fem, &m, &so, &st);
    a215 = amp_t(&fem);
    CHECK_MSG(aflat215 < 0.01 && a215 > 0.05, "hysteresis at lambda_s = 2.15: loading %g, unloading %g", aflat215, a215);
    printf("crease 30x1x31 (h = t/30): amp/t %.4f at 2.0, %.4f at 2.15 (loading), %.4f at 2.42, %.4f at 2.15 (unloading)\n",
           a20, aflat215, a242, a215);
    lce_fem_free(&fem);
}

/* ---- the driver: a run interrupted mid-stage and resumed (-r) ends exactly as an
   uninterrupted one (summary files equal apart from the wall time line) ---------------------- */
static int read_summary(const char *path, char *buf, size_t n)
{
    FILE *fp = fopen(path, "r");
    char line[512];
    size_t used = 0;
    if (!fp) return 0;
    buf[0] = 0;
    while (fgets(line, sizeof line, fp))
        if (strncmp(line, "stages:", 7) != 0 && strncmp(line, "scene:", 6) != 0 && used + strlen(line) < n) {
            strcpy(buf + used, line); used += strlen(line);
        }
    fclose(fp);
    return 1;
}
/* ---- self-contact of the top surface (lce.h 8.2b) --------------------------------------- */
/* central differences of the energy against the forces over the top two layers' dofs:
   the worst |FD - f| relative to max |f| there */
static double contact_fd(lce_fem_t *fem, const lce_material_t *m)
{
    const long n3 = 3 * fem->nnodes, d0 = 3 * lce_fem_node(fem, 0, 0, fem->nz - 2);
    double *f = (double *)malloc(sizeof(double) * (size_t)n3), E, worst = 0, fm;
    long d;
    lce_fem_forces(fem, m, fem->u, f, &E);
    fm = maxabs(f + d0, n3 - d0);
    for (d = d0; d < n3; d++) {
        double s = fem->u[d], Ep, Em, h = 1e-9;
        fem->u[d] = s + h; lce_fem_forces(fem, m, fem->u, fem->f, &Ep);
        fem->u[d] = s - h; lce_fem_forces(fem, m, fem->u, fem->f, &Em);
        fem->u[d] = s;
        if (fabs(-(Ep - Em) / (2 * h) - f[d]) > worst) worst = fabs(-(Ep - Em) / (2 * h) - f[d]);
    }
    lce_fem_forces(fem, m, fem->u, fem->f, &E);
    free(f);
    return worst / fm;
}

static void test_contact(void)
{
    /* a crease grown at lambda_s = 2.5 on 20 x 1 x 21 nodes (plane strain), static solver, with
       and without contact (kappa 0.5), from the same noisy flat state */
    lce_fem_mesh_options_t o = mesh(0.1, 0.005, 0.1, 20, 1, 21);
    lce_fem_t A, C, T;
    lce_material_t m = nhs(2.3);
    lce_fem_solve_options_t so = lce_fem_solve_options_default();
    lce_rng_t rng;
    double EA, EC, ls, e, *f1;
    long n3, i;
    int j, k, q;
    so.method = LCE_FEM_STATIC; so.ftol = 1e-8; so.max_steps = 20000;
    CHECK(lce_fem_create(&A, &o) == LCE_OK);
    o.contact = 0.5;
    CHECK(lce_fem_create(&C, &o) == LCE_OK);
    lce_rng_seed(&rng, 1);
    lce_fem_perturb(&A, 0.03 * A.h[2], &rng);
    memcpy(C.u, A.u, 3 * A.nnodes * sizeof(double));
    n3 = 3 * A.nnodes;
    /* a flat state has no contact: the same energy and forces to the bit */
    {
        double E1, E2;
        f1 = (double *)malloc(sizeof(double) * (size_t)n3);
        lce_fem_forces(&A, &m, A.u, f1, &E1);
        lce_fem_forces(&C, &m, C.u, C.f, &E2);
        CHECK(E1 == E2 && C.ncontact == 0 && memcmp(f1, C.f, sizeof(double) * (size_t)n3) == 0);
        free(f1);
    }
    for (ls = 2.3; ls < 2.55; ls += 0.1) {
        m.lambda_s = ls;
        lce_fem_solver_reset(&A); lce_fem_solver_reset(&C);
        if (ls > 2.35) {
            /* noise at each stage (as lce-fem's), the same for both: off the flat saddle */
            lce_fem_t *pf[2] = {&A, &C};
            int w;
            for (w = 0; w < 2; w++) { lce_rng_seed(&rng, 10 + (int)(10 * ls)); lce_fem_perturb(pf[w], 0.03 * A.h[2], &rng); }
        }
        CHECK(lce_fem_relax(&A, &m, &so, NULL) == LCE_OK);
        CHECK(lce_fem_relax(&C, &m, &so, NULL) == LCE_OK);
    }
    lce_fem_forces(&A, &m, A.u, A.f, &EA);
    lce_fem_forces(&C, &m, C.u, C.f, &EC);
    printf("contact: crease at 2.5, E/V %.9f without, %.9f with contact (%ld nodes, depth %.4f hz)\n",
           EA / 5e-5, EC / 5e-5, C.ncontact, C.contact_depth / C.h[2]);
    CHECK(C.ncontact > 0 && C.contact_depth < 0.05 * C.h[2]);
    CHECK(EC > EA);  /* the fold's interpenetration lowered the energy */
    /* the state grown without contact, seen with it: its fold has passed through itself */
    CHECK(lce_fem_create(&T, &o) == LCE_OK);
    memcpy(T.u, A.u, sizeof(double) * (size_t)n3);
    lce_fem_forces(&T, &m, T.u, T.f, &e);
    printf("contact: the no-contact crease has %ld nodes behind the surface, depth %.3f hz\n", T.ncontact, T.contact_depth / T.h[2]);
    CHECK(T.ncontact > 0 && T.contact_depth > 0.2 * T.h[2]);
    /* forces = -dE/du with contacts active (plane strain, and the same fold in 3D: 20 x 3 x 21 with
       the state copied to every y row and made three-dimensional by noise) */
    lce_rng_seed(&rng, 5);
    lce_fem_perturb(&T, 0.003 * T.h[2], &rng);
    e = contact_fd(&T, &m);
    printf("contact: forces against central differences, plane strain: %.2e of max |f| (%ld contacts)\n", e, T.ncontact);
    CHECK_MSG(e < 1e-6 && T.ncontact > 0, "%g", e);
    lce_fem_free(&T);
    {
        lce_fem_mesh_options_t o3 = mesh(0.1, 0.015, 0.1, 20, 3, 21);
        o3.contact = 0.5;
        CHECK(lce_fem_create(&T, &o3) == LCE_OK);
        for (k = 0; k < 21; k++)
            for (j = 0; j < 3; j++)
                for (i = 0; i < 20; i++)
                    for (q = 0; q < 3; q++)
                        T.u[3 * lce_fem_node(&T, (int)i, j, k) + q] = A.u[3 * lce_fem_node(&A, (int)i, 0, k) + q];
        lce_rng_seed(&rng, 6);
        lce_fem_perturb(&T, 0.003 * T.h[2], &rng);
        e = contact_fd(&T, &m);
        printf("contact: forces against central differences, 3D 20 x 3 x 21: %.2e of max |f| (%ld contacts)\n", e, T.ncontact);
        CHECK_MSG(e < 1e-6 && T.ncontact >= 3, "%g (%ld contacts)", e, T.ncontact);
        lce_fem_free(&T);
    }
    /* bad penalty refused; a clamped top has no contact */
    o.contact = -1;
    CHECK(lce_fem_create(&T, &o) == LCE_ERR_ARGS);
    o.contact = 0.5; o.clamp_top = 1;
    CHECK(lce_fem_create(&T, &o) == LCE_OK && T.contact == 0);
    lce_fem_free(&T);
    lce_fem_free(&A); lce_fem_free(&C);
}

/* ---- mesh sequencing: lce_fem_interpolate and lce_fem_checkpoint_mesh --------------------- */
static void fill(lce_fem_t *fem, double (*fn)(const double X[3], const double L[3], int q))
{
    long a;
    int q;
    for (a = 0; a < fem->nnodes; a++) {
        double X[3];
        lce_fem_node_ref(fem, a, X);
        for (q = 0; q < 3; q++) fem->u[3 * a + q] = lce_fem_node_fixed(fem, a) ? 0 : fn(X, fem->L, q);
    }
}
/* periodic in x, y (in fractional coordinates), zero at the clamped bottom */
static double smooth_u(const double X[3], const double L[3], int q)
{
    const double z = 1 + X[2] / L[2], c = 2 * LCE__PI * X[0] / L[0], d = 2 * LCE__PI * X[1] / L[1];
    return 1e-3 * (q + 1) * z * (1 + z) * (sin(c + 0.3 * q) * cos(d) + 0.5 * cos(2 * c - d));
}
static double linz_u(const double X[3], const double L[3], int q) { return 1e-2 * (q + 1) * (1 + X[2] / L[2]); }
static double err_to(lce_fem_t *fine, double (*fn)(const double X[3], const double L[3], int q), double scale_x)
{
    double e = 0;
    long a;
    int q;
    for (a = 0; a < fine->nnodes; a++) {
        double X[3], w;
        lce_fem_node_ref(fine, a, X);
        for (q = 0; q < 3; q++) {
            w = lce_fem_node_fixed(fine, a) ? 0 : (q == 0 ? scale_x : 1) * fn(X, fine->L, q);
            if (fabs(fine->u[3 * a + q] - w) > e) e = fabs(fine->u[3 * a + q] - w);
        }
    }
    return e;
}
static void test_interpolate(void)
{
    lce_fem_t c, f, g;
    lce_fem_mesh_options_t oc = mesh(0.3, 0.2, 0.1, 6, 4, 4), of = mesh(0.3, 0.2, 0.1, 12, 8, 7), om;
    double e1, e2, rel;
    long a, bad = 0;
    int k, q;
    CHECK(lce_fem_create(&c, &oc) == LCE_OK && lce_fem_create(&f, &of) == LCE_OK);
    /* shared nodes are exact: coarse -> fine (every other node, nz - 1 doubled) -> coarse by
       injection gives the coarse field back bitwise */
    fill(&c, smooth_u);
    f.steps = 7; f.v[5] = 1;
    CHECK(lce_fem_interpolate(&f, &c) == LCE_OK);
    CHECK(f.steps == 0 && f.v[5] == 0);
    CHECK(lce_fem_create(&g, &oc) == LCE_OK);
    CHECK(lce_fem_interpolate(&g, &f) == LCE_OK);
    for (a = 0; a < 3 * c.nnodes; a++) bad += g.u[a] != c.u[a];
    CHECK_MSG(bad == 0, "coarse -> fine -> coarse: %ld components changed", bad);
    for (a = 0; a < f.nnodes; a++) if (lce_fem_node_fixed(&f, a)) for (q = 0; q < 3; q++) bad += f.u[3 * a + q] != 0;
    CHECK_MSG(bad == 0, "clamped nodes moved");
    lce_fem_free(&g);
    /* a field linear in z is carried exactly between any meshes */
    {
        lce_fem_mesh_options_t o1 = mesh(0.3, 0.2, 0.1, 5, 3, 4), o2 = mesh(0.3, 0.2, 0.1, 7, 5, 9);
        lce_fem_t m1, m2;
        CHECK(lce_fem_create(&m1, &o1) == LCE_OK && lce_fem_create(&m2, &o2) == LCE_OK);
        fill(&m1, linz_u);
        CHECK(lce_fem_interpolate(&m2, &m1) == LCE_OK);
        e1 = err_to(&m2, linz_u, 1);
        CHECK_MSG(e1 < 1e-16, "linear in z: error %.3g", e1);
        lce_fem_free(&m1); lce_fem_free(&m2);
    }
    /* a smooth field: second order in the spacing of the source (onto a fixed fine mesh) */
    {
        lce_fem_mesh_options_t o3 = mesh(0.3, 0.2, 0.1, 48, 32, 25);
        lce_fem_t t3, s1, s2;
        lce_fem_mesh_options_t os1 = mesh(0.3, 0.2, 0.1, 12, 8, 7), os2 = mesh(0.3, 0.2, 0.1, 24, 16, 13);
        CHECK(lce_fem_create(&t3, &o3) == LCE_OK && lce_fem_create(&s1, &os1) == LCE_OK && lce_fem_create(&s2, &os2) == LCE_OK);
        fill(&s1, smooth_u); fill(&s2, smooth_u);
        CHECK(lce_fem_interpolate(&t3, &s1) == LCE_OK); e1 = err_to(&t3, smooth_u, 1);
        CHECK(lce_fem_interpolate(&t3, &s2) == LCE_OK); e2 = err_to(&t3, smooth_u, 1);
        CHECK_MSG(e2 > 0 && e1 / e2 > 3.5 && e1 / e2 < 4.5, "interpolation error %.3g -> %.3g on halving h: ratio %.2f, want ~4", e1, e2, e1 / e2);
        lce_fem_free(&t3); lce_fem_free(&s1); lce_fem_free(&s2);
    }
    /* another box: the field is carried in fractional coordinates, u_x stretched by Lx/Lx'
       (same node counts: every node lands on a node) */
    {
        lce_fem_mesh_options_t o4 = mesh(0.33, 0.2, 0.1, 6, 4, 4);
        lce_fem_t b4;
        CHECK(lce_fem_create(&b4, &o4) == LCE_OK);
        CHECK(lce_fem_interpolate(&b4, &c) == LCE_OK);
        rel = err_to(&b4, smooth_u, 0.33 / 0.3);
        CHECK_MSG(rel < 1e-15, "scaled box: error %.3g", rel);
        lce_fem_free(&b4);
    }
    /* refused: another thickness, another clamping */
    {
        lce_fem_mesh_options_t o5 = mesh(0.3, 0.2, 0.11, 6, 4, 4), o6 = oc;
        lce_fem_t b5, b6;
        o6.clamp_top = 1;
        CHECK(lce_fem_create(&b5, &o5) == LCE_OK && lce_fem_create(&b6, &o6) == LCE_OK);
        CHECK(lce_fem_interpolate(&b5, &c) == LCE_ERR_ARGS);
        CHECK(lce_fem_interpolate(&b6, &c) == LCE_ERR_ARGS);
        lce_fem_free(&b5); lce_fem_free(&b6);
    }
    /* the mesh of a checkpoint, read back */
    {
        char dir[] = "/tmp/lce_test_interp_XXXXXX", path[256];
        lce_fem_mesh_options_t o7 = mesh(0.3, 0.2, 0.1, 6, 4, 5);
        lce_fem_t b7;
        FILE *fp;
        o7.split = LCE_FEM_SPLIT_KUHN; o7.vol_element = 0.25; o7.clamp_top = 1;
        CHECK(mkdtemp(dir) != NULL);
        CHECK(lce_fem_create(&b7, &o7) == LCE_OK);
        snprintf(path, sizeof path, "%s/a.ckpt", dir);
        CHECK(lce_fem_save(&b7, path, NULL, 0) == LCE_OK);
        CHECK(lce_fem_checkpoint_mesh(path, &om) == LCE_OK);
        for (k = 0; k < 3; k++) CHECK(om.n[k] == o7.n[k] && om.L[k] == o7.L[k]);
        CHECK(om.split == LCE_FEM_SPLIT_KUHN && om.vol_element == 0.25 && om.clamp_top == 1 && om.volumetric == LCE_FEM_VOL_NODAL);
        snprintf(path, sizeof path, "%s/b.ckpt", dir);
        fp = fopen(path, "wb"); fputs("LCEFEMC2 short", fp); fclose(fp);
        CHECK(lce_fem_checkpoint_mesh(path, &om) == LCE_ERR_FORMAT);
        snprintf(path, sizeof path, "%s/missing.ckpt", dir);
        CHECK(lce_fem_checkpoint_mesh(path, &om) == LCE_ERR_IO);
        snprintf(path, sizeof path, "rm -rf '%s'", dir);
        if (system(path) != 0) printf("could not remove %s\n", dir);
        lce_fem_free(&b7);
    }
    lce_fem_free(&c); lce_fem_free(&f);
}

static void test_driver_resume(void)
{
    static char a[16384], b[16384];
    const char *base = "Lx = 0.1\nLy = 0.01\nLz = 0.1\nnx = 10\nny = 1\nnz = 8\nlaw = nh-spont\nramp = lambda_s\n"
                       "ramp_from = 1.2\nramp_to = 1.8\nramp_step = 0.3\nftol = 1e-9\nprogress = 0\nheight = 0\nsvg = 0\n";
    char dir[] = "/tmp/lce_test_fem_XXXXXX", path[256], cmd[1024];
    FILE *fp = fopen("bin/lce-fem", "rb"), *sc;
    int rc;
    if (!fp) { printf("driver resume: bin/lce-fem not built, skipped\n"); return; }
    fclose(fp);
    if (!mkdtemp(dir)) { CHECK(0); return; }
    snprintf(path, sizeof path, "%s/a.scene", dir);
    sc = fopen(path, "w"); fprintf(sc, "%sout = %s/a\n", base, dir); fclose(sc);
    snprintf(path, sizeof path, "%s/b.scene", dir);
    sc = fopen(path, "w"); fprintf(sc, "%sout = %s/b\nstop_after = 200\n", base, dir); /* mid-stage: the static solver state is resumed */ fclose(sc);
    snprintf(cmd, sizeof cmd, "./bin/lce-fem %s/a.scene > /dev/null 2>&1", dir);
    rc = system(cmd);
    CHECK(rc == 0);
    snprintf(cmd, sizeof cmd, "./bin/lce-fem %s/b.scene > /dev/null 2>&1", dir);
    rc = system(cmd);
    CHECK_MSG(WIFEXITED(rc) && WEXITSTATUS(rc) == 130, "interrupted run must exit 130, got %d", rc);
    /* resume with the same scene minus the simulated interruption */
    sc = fopen(path, "w"); fprintf(sc, "%sout = %s/b\n", base, dir); fclose(sc);
    snprintf(cmd, sizeof cmd, "./bin/lce-fem -r %s/b.scene > /dev/null 2>&1", dir);
    rc = system(cmd);
    CHECK(rc == 0);
    snprintf(path, sizeof path, "%s/a_summary.txt", dir);
    CHECK(read_summary(path, a, sizeof a));
    snprintf(path, sizeof path, "%s/b_summary.txt", dir);
    CHECK(read_summary(path, b, sizeof b));
    CHECK_MSG(strcmp(a, b) == 0 && strlen(a) > 100, "resumed summary differs:\n%s\n---\n%s", a, b);
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", dir);
    if (system(cmd) != 0) printf("could not remove %s\n", dir);
}

int main(void)
{
    lce_material_t ni = lce_material_default(LCE_LAW_NI);
    test_mesh(6, 5, 4, LCE_FEM_SPLIT_MIRRORED);
    test_mesh(7, 7, 3, LCE_FEM_SPLIT_MIRRORED);
    test_mesh(4, 1, 3, LCE_FEM_SPLIT_MIRRORED);
    test_mesh(5, 4, 3, LCE_FEM_SPLIT_KUHN);
    test_invcbrt();
    test_cos_acos3();
    test_fd(nhs(1.7), LCE_FEM_VOL_NODAL, "nh-spont nodal");
    test_fd(nhs(1.7), LCE_FEM_VOL_ELEMENT, "nh-spont element");
    ni.bulk = 100; ni.lambda_s = 1.4; ni.alpha = 0.05;
    test_fd(ni, LCE_FEM_VOL_NODAL, "ni nodal");
    ni.f = 0.6;
    test_fd(ni, LCE_FEM_VOL_ELEMENT, "ni mixture element");
    lce__fem_generic_only = 1;
    test_fd(ni, LCE_FEM_VOL_NODAL, "ni mixture nodal, generic path");
    lce__fem_generic_only = 0;
    test_fast_vs_generic();
    test_vector_vs_scalar();
    /* the kernels again with a fraction of the bulk term per element */
    g_beta = 0.3;
    test_fd(nhs(1.7), LCE_FEM_VOL_NODAL, "nh-spont nodal, beta 0.3");
    test_fd(ni, LCE_FEM_VOL_NODAL, "ni mixture nodal, beta 0.3");
    lce__fem_generic_only = 1;
    test_fd(ni, LCE_FEM_VOL_NODAL, "ni mixture nodal, beta 0.3, generic path");
    lce__fem_generic_only = 0;
    test_fast_vs_generic();
    test_vector_vs_scalar();
    g_beta = 0;
    test_vol_element();
    test_curvature();
    test_curvature_smooth();
    test_perturb_wave();
    test_plugin_law();
    test_patch(LCE_FEM_VOL_NODAL);
    test_patch(LCE_FEM_VOL_ELEMENT);
    test_symmetry();
    test_inverted();
    test_threads();
    test_energy();
    test_resume();
    test_interpolate();
    test_driver_resume();
    test_crease();
    test_contact();
    return TEST_REPORT();
}
