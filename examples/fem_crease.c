/* fem_crease: the finite-element API in one page. A plane-strain slab (one node in y) of the
   spontaneously elongating neo-Hookean rubber W_NH(F Ls^-1(x)), B = 100 mu, is clamped below and
   loaded by raising lambda_s; past the Biot point (~2.3 on this mesh) its free surface creases.
   Prints amplitude/thickness per stage. Runs in ~15 s. */
#ifndef LCE_LINKED /* make links one shared build of the implementation, build/lce.o */
#define LCE_IMPLEMENTATION
#endif
#include "lce.h"
#include <stdio.h>

int main(void)
{
    lce_fem_mesh_options_t mo = lce_fem_mesh_options_default();
    lce_material_t m = lce_material_default(LCE_LAW_NH_SPONT);
    lce_fem_solve_options_t so = lce_fem_solve_options_default();
    lce_fem_t fem;
    lce_fem_stats_t st;
    lce_rng_t rng;
    double ls, h[30];
    int i, k = 0;
    mo.L[0] = 0.1; mo.L[1] = 0.1 / 30; mo.L[2] = 0.1;  /* t x h x t, h = t/30 */
    mo.n[0] = 30; mo.n[1] = 1; mo.n[2] = 31;
    m.bulk = 100 * m.mu;
    so.ftol = 1e-9; so.max_steps = 30000;
    so.method = LCE_FEM_FIRE; /* FIRE grows the crease out of the flat state fastest */
    if (lce_fem_create(&fem, &mo) != LCE_OK) return 1;
    for (ls = 2.0; ls < 2.4201; ls += 0.14, k++) {
        double mn = 1e9, mx = -1e9;
        m.lambda_s = ls;
        lce_fem_solver_reset(&fem);
        lce_rng_split(&rng, 1, (uint64_t)k);             /* seeded symmetry breaking */
        lce_fem_perturb(&fem, 0.03 * fem.h[2], &rng);
        lce_fem_relax(&fem, &m, &so, &st);               /* FIRE to equilibrium */
        lce_fem_height(&fem, h);
        for (i = 0; i < fem.nx; i++) { if (h[i] < mn) mn = h[i]; if (h[i] > mx) mx = h[i]; }
        printf("lambda_s %.2f  steps %6ld  E/V %.8f  amplitude/thickness %.4f\n", ls, st.steps,
               st.energy / (mo.L[0] * mo.L[1] * mo.L[2]), (mx - mn) / mo.L[2]);
    }
    lce_fem_free(&fem);
    return 0;
}
