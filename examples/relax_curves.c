/* relax_curves: the relaxed energy W_R2 and its stress along the two paths of the paper's Fig. 3,
   with the microstructure order along the path (grey none, blue rank-1, red rank-2):
     (a) uniaxial stretch along n0 = x:  L = l n0(x)n0 + l^-1/2 (I - n0(x)n0)
     (b) simple shear perpendicular:     L = I + g (n0 x n0p)(x)n0p,  n0p = y
   W_NI (unrelaxed), the interpolated table and the exact re-minimisation are compared.
   Usage: relax_curves [TABLE [OUTDIR]]   (default data/r2_ls2_a0.05.lcet, out/)
   Writes OUTDIR/relax_uniaxial.csv, relax_shear.csv and four SVG plots. */
#ifndef LCE_LINKED /* make links one shared build of the implementation, build/lce.o */
#define LCE_IMPLEMENTATION
#endif
#include "lce.h"
#include <math.h>
#include <stdio.h>
#include <string.h>

#define NPT 81

typedef struct curve {
    double x[NPT], wni[NPT], wtab[NPT], wex[NPT], sni[NPT], stab[NPT], sex[NPT];
    int order[NPT];
} curve;

/* L(x) and dL/dx for the two paths */
static void path(int kind, double x, double L[9], double dL[9])
{
    memset(L, 0, 9 * sizeof(double));
    memset(dL, 0, 9 * sizeof(double));
    if (kind == 0) {
        L[0] = x; L[4] = L[8] = 1 / sqrt(x);
        dL[0] = 1; dL[4] = dL[8] = -0.5 * pow(x, -1.5);
    } else {
        L[0] = L[4] = L[8] = 1;
        L[7] = x;           /* (z (x) y): row z, column y */
        dL[7] = 1;
    }
}

static int run(const lce_table_t *t, int kind, const char *dir)
{
    curve c;
    double n0[3] = {1, 0, 0}, x0 = kind == 0 ? 0.6 : 0.0, x1 = kind == 0 ? 2.6 : 1.6;
    int i, nb = 0;
    char path_csv[512], path_e[512], path_s[512];
    lce_svg_band_t bands[NPT];
    const char *bandcol[3] = {"#bbbbbb", "#4a7bd0", "#d04a4a"};
    const char *bandlab[3] = {"no microstructure", "rank-1 laminate", "rank-2 laminate"};
    FILE *f;
    for (i = 0; i < NPT; i++) {
        double L[9], dL[9], P[9], W;
        lce_tab_micro_t mi;
        c.x[i] = x0 + (x1 - x0) * i / (NPT - 1);
        path(kind, c.x[i], L, dL);
        c.wni[i] = lce_ni_eval(1, 2, 0.05, n0, L, P, NULL);
        c.sni[i] = lce_m3_ddot(P, dL);
        lce_tab_eval(t, NULL, L, &W, P, NULL);
        c.wtab[i] = W;
        c.stab[i] = lce_m3_ddot(P, dL);
        lce_tab_exact(t, NULL, L, NULL, &W, P, &mi, NULL);
        c.wex[i] = W;
        c.sex[i] = lce_m3_ddot(P, dL);
        c.order[i] = mi.order;
    }
    /* bands: runs of equal order, split half-way between samples */
    for (i = 0; i < NPT;) {
        int j = i;
        while (j + 1 < NPT && c.order[j + 1] == c.order[i]) j++;
        bands[nb].x0 = i == 0 ? c.x[0] : 0.5 * (c.x[i - 1] + c.x[i]);
        bands[nb].x1 = j == NPT - 1 ? c.x[j] : 0.5 * (c.x[j] + c.x[j + 1]);
        bands[nb].color = bandcol[c.order[i]];
        bands[nb].label = bandlab[c.order[i]];
        nb++;
        i = j + 1;
    }
    snprintf(path_csv, sizeof path_csv, "%s/relax_%s.csv", dir, kind == 0 ? "uniaxial" : "shear");
    f = fopen(path_csv, "w");
    if (!f) { fprintf(stderr, "relax_curves: %s: cannot write\n", path_csv); return 1; }
    fprintf(f, "%s,W_NI,W_R2_table,W_R2_exact,stress_NI,stress_R2_table,stress_R2_exact,order\n",
            kind == 0 ? "lambda" : "gamma");
    for (i = 0; i < NPT; i++)
        fprintf(f, "%.6f,%.10f,%.10f,%.10f,%.10f,%.10f,%.10f,%d\n", c.x[i], c.wni[i], c.wtab[i], c.wex[i],
                c.sni[i], c.stab[i], c.sex[i], c.order[i]);
    fclose(f);
    {
        lce_svg_series_t se[3] = {
            {NULL, NULL, NPT, "W_NI", "#444444", 0}, {NULL, NULL, NPT, "W_R2 table", "#d04a4a", 0},
            {NULL, NULL, NPT, "W_R2 exact", "#000000", 1}};
        lce_svg_series_t ss[3] = {
            {NULL, NULL, NPT, "W_NI", "#444444", 0}, {NULL, NULL, NPT, "W_R2 table", "#d04a4a", 0},
            {NULL, NULL, NPT, "W_R2 exact", "#000000", 1}};
        lce_svg_plot_t pe, ps;
        se[0].x = se[1].x = se[2].x = c.x; se[0].y = c.wni; se[1].y = c.wtab; se[2].y = c.wex;
        ss[0].x = ss[1].x = ss[2].x = c.x; ss[0].y = c.sni; ss[1].y = c.stab; ss[2].y = c.sex;
        memset(&pe, 0, sizeof pe);
        pe.title = kind == 0 ? "Uniaxial stretch along n0: energy (grey none, blue rank-1, red rank-2)"
                             : "Simple shear perpendicular to n0: energy";
        pe.xlabel = kind == 0 ? "lambda" : "gamma";
        pe.ylabel = "W / mu";
        pe.series = se; pe.nseries = 3; pe.bands = bands; pe.nbands = nb;
        ps = pe;
        ps.title = kind == 0 ? "Uniaxial stretch along n0: nominal stress dW/dlambda" : "Simple shear: shear stress dW/dgamma";
        ps.ylabel = "stress / mu";
        ps.series = ss; ps.y_zero_line = 1;
        snprintf(path_e, sizeof path_e, "%s/relax_%s_energy.svg", dir, kind == 0 ? "uniaxial" : "shear");
        snprintf(path_s, sizeof path_s, "%s/relax_%s_stress.svg", dir, kind == 0 ? "uniaxial" : "shear");
        if (lce_svg_plot_write(path_e, &pe) != LCE_OK || lce_svg_plot_write(path_s, &ps) != LCE_OK) {
            fprintf(stderr, "relax_curves: cannot write the SVG files in %s\n", dir);
            return 1;
        }
    }
    printf("%s: %s, %s, %s\n", kind == 0 ? "uniaxial" : "shear", path_csv, path_e, path_s);
    return 0;
}

int main(int argc, char **argv)
{
    const char *tp = argc > 1 ? argv[1] : "data/r2_ls2_a0.05.lcet", *dir = argc > 2 ? argv[2] : "out";
    lce_table_t *t;
    char err[512];
    int rc;
    if (lce_tab_load(&t, tp, err, sizeof err) != LCE_OK) {
        fprintf(stderr, "relax_curves: %s\n  (build the table: bin/lce-relax -o %s)\n", err, tp);
        return 1;
    }
    rc = run(t, 0, dir) || run(t, 1, dir);
    lce_tab_free(t);
    return rc;
}
