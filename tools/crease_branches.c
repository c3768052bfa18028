/* crease_branches: the creased and flat branches of lambda_s ramps (lce-fem summaries), the energy
   of the crease against the flat state at the same lambda_s, and where the two cross.

     cc -O2 -I. -o build/crease_branches tools/crease_branches.c -lm
     build/crease_branches [-o PREFIX] [-x LMAX] LABEL=RUN_summary.txt ...

   Each summary is a loading-unloading ramp in lambda_s (scene keys ramp = lambda_s, unload = 1).
   A stage is creased when amp/t >= 0.02 (the amplitude lce-fem reports), flat otherwise. The
   flat energy at a creased stage's lambda_s is the Lagrange interpolant of the six flat stages
   nearest in lambda_s (distinct lambda_s: of a value flat on both ramps, the first; the flat branch is smooth: its E/V is that of the homogeneous state plus
   the decayed noise). Writes PREFIX.csv (label, stage, lambda_s, direction, amp/t, E/V, flat E/V,
   dE/V) and PREFIX.svg (dE/V against lambda_s <= LMAX on unloading, one curve per run), and prints per
   run: the onset on loading, the last creased stage on unloading, and the lambda_s where dE/V
   changes sign on unloading (linear between the two stages around it): the Maxwell point of
   that mesh and period, where the crease stops being the lower-energy state. */
#define LCE_IMPLEMENTATION
#include "lce.h"
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

enum { MAXST = 4096, MAXRUN = 16 };
typedef struct run { const char *label; int n; double lam[MAXST], amp[MAXST], E[MAXST]; int unl[MAXST]; } run;

static double flat_at(const run *r, double lam)
{
    int idx[6], m = 0, i, j;
    double s = 0;
    for (i = 0; i < r->n; i++) {
        int dup = 0;
        if (r->amp[i] >= 0.02) continue;
        for (j = 0; j < m; j++) if (fabs(r->lam[idx[j]] - r->lam[i]) < 1e-9) dup = 1;
        if (dup) continue; /* a flat stage on both ramps: the first */
        if (m < 6) idx[m++] = i;
        else { /* replace the farthest */
            int far = 0;
            for (j = 1; j < 6; j++) if (fabs(r->lam[idx[j]] - lam) > fabs(r->lam[idx[far]] - lam)) far = j;
            if (fabs(r->lam[i] - lam) < fabs(r->lam[idx[far]] - lam)) idx[far] = i;
        }
    }
    if (m < 6) return NAN;
    for (i = 0; i < 6; i++) {
        double w = 1;
        for (j = 0; j < 6; j++)
            if (j != i) w *= (lam - r->lam[idx[j]]) / (r->lam[idx[i]] - r->lam[idx[j]]);
        s += w * r->E[idx[i]];
    }
    return s;
}

int main(int argc, char **argv)
{
    static run R[MAXRUN];
    static double xs[MAXRUN][MAXST], ys[MAXRUN][MAXST];
    lce_svg_series_t ser[MAXRUN];
    lce_svg_plot_t pl;
    const char *prefix = "crease_branches";
    double lmax = HUGE_VAL;
    char path[1024];
    int nr = 0, a, k, i;
    FILE *csv;
    for (a = 1; a < argc; a++) {
        char *eq, line[512];
        FILE *f;
        int peak = 0;
        if (!strcmp(argv[a], "-o") && a + 1 < argc) { prefix = argv[++a]; continue; }
        if (!strcmp(argv[a], "-x") && a + 1 < argc) { lmax = atof(argv[++a]); continue; }
        if (nr == MAXRUN) { fprintf(stderr, "crease_branches: at most %d runs\n", MAXRUN); return 2; }
        eq = strrchr(argv[a], '='); /* labels may hold '=', file names not */
        if (!eq) { fprintf(stderr, "crease_branches: %s: want LABEL=FILE\n", argv[a]); return 2; }
        *eq = 0;
        R[nr].label = argv[a];
        f = fopen(eq + 1, "r");
        if (!f) { fprintf(stderr, "crease_branches: %s: cannot open\n", eq + 1); return 1; }
        while (fgets(line, sizeof line, f)) {
            int s;
            double l, am, e;
            if (sscanf(line, "stage %d lambda_s %lf amp/t %lf E/V %lf", &s, &l, &am, &e) != 4) continue;
            if (R[nr].n == MAXST) { fprintf(stderr, "crease_branches: %s: more than %d stages\n", eq + 1, MAXST); fclose(f); return 1; }
            R[nr].lam[R[nr].n] = l; R[nr].amp[R[nr].n] = am; R[nr].E[R[nr].n] = e;
            R[nr].n++;
        }
        fclose(f);
        if (R[nr].n < 8) { fprintf(stderr, "crease_branches: %s: %d lambda_s stages (want a ramp)\n", eq + 1, R[nr].n); return 1; }
        for (i = 1; i < R[nr].n; i++) if (R[nr].lam[i] > R[nr].lam[peak]) peak = i;
        for (i = 0; i < R[nr].n; i++) R[nr].unl[i] = i > peak;
        nr++;
    }
    if (!nr) { fprintf(stderr, "usage: crease_branches [-o PREFIX] [-x LMAX] LABEL=RUN_summary.txt ...\n"); return 2; }
    snprintf(path, sizeof path, "%s.csv", prefix);
    csv = fopen(path, "w");
    if (!csv) { fprintf(stderr, "crease_branches: %s: cannot write\n", path); return 1; }
    fprintf(csv, "label,stage,lambda_s,direction,amplitude_over_t,E_over_V,E_flat_over_V,dE_over_V\n");
    for (k = 0; k < nr; k++) {
        run *r = &R[k];
        double onset = NAN, last = NAN, cross = NAN, pl_ = NAN, pd = NAN;
        int m = 0;
        for (i = 0; i < r->n; i++) {
            double ef = r->amp[i] >= 0.02 ? flat_at(r, r->lam[i]) : r->E[i], d = r->E[i] - ef;
            fprintf(csv, "%s,%d,%.6f,%s,%.6f,%.12e,%.12e,%.6e\n", r->label, i + 1, r->lam[i], r->unl[i] ? "unloading" : "loading",
                    r->amp[i], r->E[i], ef, d);
            if (r->amp[i] < 0.02) continue;
            if (!r->unl[i] && !(onset <= r->lam[i])) onset = r->lam[i];
            if (r->unl[i]) {
                last = r->lam[i];
                if (d == d && r->lam[i] <= lmax) { xs[k][m] = r->lam[i]; ys[k][m] = d; m++; }
                if (pd == pd && pd < 0 && d >= 0 && cross != cross) cross = pl_ + (r->lam[i] - pl_) * (0 - pd) / (d - pd);
                pl_ = r->lam[i]; pd = d;
            }
        }
        printf("%-12s onset on loading %.3f, last creased on unloading %.3f, creased = flat energy at %.4f\n", r->label,
               onset, last, cross);
        memset(&ser[k], 0, sizeof ser[k]);
        ser[k].x = xs[k]; ser[k].y = ys[k]; ser[k].n = m; ser[k].label = r->label; ser[k].style = 2;
    }
    fclose(csv);
    memset(&pl, 0, sizeof pl);
    pl.title = "Crease on unloading: E/V (creased) - E/V (flat) at the same lambda_s";
    pl.xlabel = "lambda_s";
    pl.ylabel = "dE/V (mu)";
    pl.series = ser; pl.nseries = nr;
    pl.y_zero_line = 1;
    snprintf(path, sizeof path, "%s.svg", prefix);
    if (lce_svg_plot_write(path, &pl) != LCE_OK) { fprintf(stderr, "crease_branches: %s: cannot write\n", path); return 1; }
    return 0;
}
