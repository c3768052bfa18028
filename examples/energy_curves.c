/* energy_curves: the unrelaxed energies along a stretch perpendicular to the imprinted director.
   Demonstrates lce_law_energy/lce_law_pk1 and lce_svg_plot_write. A sheet with n0 = y is
   stretched by l along x, thickness z free (F = diag(l, 1/(l lz), lz) with lz minimising W,
   found by golden section). The ideal energy W_I rotates its director at l = ls^(3/2) with no
   cost at the end points, the non-ideal W_NI pays for leaving n0; neither is relaxed by
   microstructure here (see relax_curves for that). Writes energy_curves.csv and .svg. */
#ifndef LCE_LINKED /* make links one shared build of the implementation, build/lce.o */
#define LCE_IMPLEMENTATION
#endif
#include "lce.h"
#include <math.h>
#include <stdio.h>

static double energy_at(const lce_material_t *m, double l, double lz)
{
    double F[9] = {0}, W;
    F[0] = l; F[4] = 1.0 / (l * lz); F[8] = lz;
    lce_law_energy(m, F, &W);
    return W;
}

static double relax_thickness(const lce_material_t *m, double l)
{
    /* W(lz) can have two basins (director along y or along z): scan, then golden section */
    double best = 0.2, wb = HUGE_VAL, a, b, g = 0.6180339887498949, c, d;
    int it;
    for (it = 0; it <= 280; it++) {
        double lz = 0.2 + 0.01 * it, w = energy_at(m, l, lz);
        if (w < wb) { wb = w; best = lz; }
    }
    a = best - 0.01; b = best + 0.01;
    c = b - g * (b - a); d = a + g * (b - a);
    for (it = 0; it < 60; it++) {
        if (energy_at(m, l, c) < energy_at(m, l, d)) b = d; else a = c;
        c = b - g * (b - a); d = a + g * (b - a);
    }
    return energy_at(m, l, 0.5 * (a + b));
}

int main(void)
{
    enum { N = 121 };
    static double x[N], wi[N], wni[N], wnh[N];
    lce_material_t ideal = lce_material_default(LCE_LAW_IDEAL), ni = lce_material_default(LCE_LAW_NI);
    lce_material_t sp = lce_material_default(LCE_LAW_NH_SPONT);
    FILE *fp = fopen("energy_curves.csv", "w");
    int i;
    ni.n0[0] = 0; ni.n0[1] = 1; sp.n0[0] = 0; sp.n0[1] = 1;
    if (!fp) { perror("energy_curves.csv"); return 1; }
    fprintf(fp, "stretch,W_ideal,W_NI,W_NH_spont\n");
    for (i = 0; i < N; i++) {
        /* stretch measured from the relaxed nematic state Ls(y): along x that state has l = ls^-1/2 */
        double l = pow(2.0, -0.5) * (1.0 + 2.0 * i / (N - 1));
        x[i] = l / pow(2.0, -0.5);
        wi[i] = relax_thickness(&ideal, l);
        wni[i] = relax_thickness(&ni, l);
        wnh[i] = relax_thickness(&sp, l);
        fprintf(fp, "%.6f,%.10f,%.10f,%.10f\n", x[i], wi[i], wni[i], wnh[i]);
    }
    fclose(fp);
    {
        lce_svg_series_t s[3] = {{x, wi, N, "ideal W_I", NULL, 0}, {x, wni, N, "non-ideal W_NI", NULL, 0},
                                 {x, wnh, N, "rubber W_NH(F Ls^-1)", NULL, 0}};
        lce_svg_plot_t p = {"Stretch perpendicular to n0 (ls = 2, alpha = 0.05), thickness free",
                            "stretch from the nematic state", "energy density / mu", 0, 0, s, 3, NULL, 0, 0, 0};
        if (lce_svg_plot_write("energy_curves.svg", &p) != LCE_OK) { fprintf(stderr, "cannot write svg\n"); return 1; }
    }
    printf("energy_curves: W at stretch 1: ideal %.6f, NI %.6f (both 3/2 in the ground state)\n", wi[0], wni[0]);
    if (fabs(wi[0] - 1.5) > 1e-9 || fabs(wni[0] - 1.5) > 1e-9) { fprintf(stderr, "ground state wrong\n"); return 1; }
    printf("               at stretch ls^(3/2) = %.4f: ideal %.6f (soft: director along x), NI %.6f\n",
           x[N - 1] > 2.82 ? 2.828 : x[N - 1], relax_thickness(&ideal, pow(2.0, 1.5) * pow(2.0, -0.5)),
           relax_thickness(&ni, pow(2.0, 1.5) * pow(2.0, -0.5)));
    printf("wrote energy_curves.csv, energy_curves.svg\n");
    return 0;
}
