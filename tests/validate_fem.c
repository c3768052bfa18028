/* Long validations of section 8 against the paper (minutes; `make validate`):
   A. NH crease in 3D on a reduced slab (t x t/2 x t, 30 x 15 x 31 nodes, h = t/30 as the paper):
      flat at lambda_s = 2.0, creases past the Biot point with the wave vector along n0 (within
      10 degrees), amplitude > 10% of the thickness at 2.42, unloading hysteresis.
   B. W_NI slab clamped top and bottom, cooled 1 -> 2 (reduced 26 x 26 x 6, same spacing as the
      paper's 101 x 101 x 21): director microstructure (fraction of tets far from n0).
   C. W_NI with a free top: topography (amplitude, dominant wave vector).
   Last line "N passed, N failed". Pass an argument A, B or C to run one part. */
#define _POSIX_C_SOURCE 200809L
#define LCE_IMPLEMENTATION
#include "../lce.h"
#include "harness.h"
#include <stdlib.h>
#include <string.h>
#include <time.h>

static double now_s(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

typedef struct stage_out { double ls, amp, angle, wl, epv, frac; long steps; int conv; } stage_out;

/* one equilibrated stage: set lambda_s, optional noise, relax, measure */
static stage_out stage(lce_fem_t *fem, lce_material_t *m, double ls, double noise, uint64_t k,
                       long max_steps, double ftol)
{
    lce_fem_solve_options_t so = lce_fem_solve_options_default();
    lce_fem_stats_t st;
    lce_fem_pattern_t pat;
    stage_out o;
    double *h = (double *)malloc((size_t)fem->nx * fem->ny * sizeof(double)), t0 = now_s();
    lce_result r;
    m->lambda_s = ls;
    lce_fem_solver_reset(fem);
    if (noise > 0) {
        lce_rng_t rng;
        lce_rng_split(&rng, 1, k);
        lce_fem_perturb(fem, noise * fem->h[2], &rng);
    }
    so.ftol = ftol; so.max_steps = max_steps;
    /* as lce-fem's solver = auto: FIRE from a flat surface, damped dynamics once patterned */
    lce_fem_height(fem, h);
    {
        long a;
        double mn = h[0], mx = h[0];
        for (a = 1; a < (long)fem->nx * fem->ny; a++) { if (h[a] < mn) mn = h[a]; if (h[a] > mx) mx = h[a]; }
        so.method = (mx - mn) / fem->L[2] <= 0.02 ? LCE_FEM_FIRE : LCE_FEM_DAMPED;
    }
    r = lce_fem_relax(fem, m, &so, &st);
    lce_fem_height(fem, h);
    lce_fem_pattern(&pat, h, fem->nx, fem->ny, fem->L[0], fem->L[1], m->n0);
    o.ls = ls; o.amp = pat.amplitude / fem->L[2]; o.angle = pat.mode[0].angle;
    o.wl = pat.mode[0].wavelength / fem->L[2]; o.epv = st.energy / (fem->L[0] * fem->L[1] * fem->L[2]);
    o.steps = st.steps; o.conv = r == LCE_OK; o.frac = -1;
    if (lce_law_has_director(m)) {
        long t, nf = 0;
        double *dir = (double *)malloc(3 * fem->ntets * sizeof(double)), Q[9] = {0}, w[3], V[9];
        lce_fem_element_fields(fem, m, NULL, NULL, dir);
        for (t = 0; t < fem->ntets; t++) {
            int a, b;
            if (fabs(dir[3 * t]) < cos(30 * LCE__PI / 180)) nf++;
            for (a = 0; a < 3; a++) for (b = 0; b < 3; b++) Q[3 * a + b] += dir[3 * t + a] * dir[3 * t + b] / fem->ntets;
        }
        lce_eig3_sym(Q, w, V);
        o.frac = (double)nf / fem->ntets;
        printf("      director order tensor <n n> eigenvalues %.3f %.3f %.3f; top eigenvector (%.2f %.2f %.2f)\n",
               w[0], w[1], w[2], V[2], V[5], V[8]);
        free(dir);
    }
    printf("    lambda_s %.3f: amp/t %.4f  wave lambda/t %.3f angle %.1f deg (%d,%d)  E/V %.10f  steps %ld %s %.0fs%s\n",
           ls, o.amp, o.wl, o.angle, pat.mode[0].mx, pat.mode[0].my, o.epv, o.steps,
           o.conv ? "converged" : "(step limit)", now_s() - t0,
           o.frac >= 0 ? "" : "");
    if (o.frac >= 0) printf("      fraction of tets with director > 30 deg from n0: %.4f\n", o.frac);
    fflush(stdout);
    free(h);
    return o;
}

static lce_fem_mesh_options_t mesh(double Lx, double Ly, double Lz, int nx, int ny, int nz, int top)
{
    lce_fem_mesh_options_t o = lce_fem_mesh_options_default();
    o.L[0] = Lx; o.L[1] = Ly; o.L[2] = Lz; o.n[0] = nx; o.n[1] = ny; o.n[2] = nz; o.clamp_top = top;
    return o;
}

static void part_a(void)
{
    static const double load[] = {2.0, 2.2, 2.3, 2.36, 2.42}, unload[] = {2.3, 2.2, 2.1, 2.0, 1.9, 1.8};
    lce_fem_t fem;
    lce_fem_mesh_options_t o = mesh(0.1, 0.05, 0.1, 30, 15, 31, 0);
    lce_material_t m = lce_material_default(LCE_LAW_NH_SPONT);
    stage_out s[16];
    int q, n = 0, onset = -1, vanish = -1;
    double t0 = now_s();
    m.bulk = 100; m.n0[0] = 1; m.n0[1] = 0; m.n0[2] = 0;
    printf("A. NH crease, 3D slab 0.1 x 0.05 x 0.1, 30 x 15 x 31 nodes (81000 tets), B = 100 mu, FIRE\n");
    lce_fem_create(&fem, &o);
    for (q = 0; q < 5; q++, n++) {
        s[n] = stage(&fem, &m, load[q], 0.03, (uint64_t)q, 40000, 1e-8);
        if (onset < 0 && s[n].amp > 0.02) onset = n;
    }
    for (q = 0; q < 6; q++, n++) {
        s[n] = stage(&fem, &m, unload[q], 0, 0, 40000, 1e-8);
        if (vanish < 0 && s[n].amp < 0.02) vanish = n;
    }
    CHECK_MSG(s[0].amp < 0.01, "flat at 2.0: amp/t %g", s[0].amp);
    CHECK_MSG(s[4].amp > 0.10, "amp/t at 2.42 = %g", s[4].amp);
    CHECK_MSG(s[4].angle < 10, "wave vector angle to n0 at 2.42 = %g deg", s[4].angle);
    CHECK_MSG(onset >= 1 && s[onset - 1].ls >= 2.2, "onset after 2.2: stage %d", onset);
    /* hysteresis: at 2.2 on unloading still creased, on loading flat */
    CHECK_MSG(s[1].amp < 0.01 && s[6].amp > 0.05, "hysteresis at 2.2: loading %g, unloading %g", s[1].amp, s[6].amp);
    if (onset > 0) printf("    creases appear on loading between lambda_s %.2f and %.2f\n", s[onset - 1].ls, s[onset].ls);
    if (vanish > 0) printf("    creases vanish on unloading between lambda_s %.2f and %.2f\n", s[vanish - 1].ls, s[vanish].ls);
    else printf("    creases survive unloading down to lambda_s %.2f\n", s[n - 1].ls);
    printf("    part A: %.0f s\n", now_s() - t0);
    lce_fem_free(&fem);
}

static void part_bc(int top)
{
    lce_fem_t fem;
    lce_fem_mesh_options_t o = mesh(0.125, 0.125, 0.025, 26, 26, 6, top);
    lce_material_t m = lce_material_default(LCE_LAW_NI);
    stage_out s;
    double ls, t0 = now_s();
    int k = 0;
    m.bulk = 100; m.alpha = 0.05; m.n0[0] = 1; m.n0[1] = 0; m.n0[2] = 0;
    printf("%s. W_NI slab, %s top, 0.125 x 0.125 x 0.025, 26 x 26 x 6 nodes (paper spacing of 101x101x21), lambda_s 1 -> 2\n",
           top ? "B" : "C", top ? "clamped" : "free");
    lce_fem_create(&fem, &o);
    for (ls = 1.0; ls < 2.0001; ls += 0.25, k++) s = stage(&fem, &m, ls, k == 0 ? 0.01 : 0.0, (uint64_t)k, 20000, 1e-7);
    if (top) CHECK_MSG(s.frac > 0.2, "director microstructure fraction %g", s.frac);
    else CHECK_MSG(s.amp > 0.02, "free top: amp/t %g", s.amp);
    printf("    part %s: %.0f s\n", top ? "B" : "C", now_s() - t0);
    lce_fem_free(&fem);
}

int main(int argc, char **argv)
{
    const char *only = argc > 1 ? argv[1] : "";
    if (!*only || strchr(only, 'A')) part_a();
    if (!*only || strchr(only, 'B')) part_bc(1);
    if (!*only || strchr(only, 'C')) part_bc(0);
    return TEST_REPORT();
}
