/* bench_static: the static solver (fem_static.h) against damped dynamics and FIRE on
   (a) a flat NH-spont slab at lambda_s = 2.2 from the reference state, (b) a creased slab (the
   2.45 stage from the 2.40 creased state), (c) the relaxed law R2 at f = 1 on a 2t x 2t x t
   slab from F = I with noise (long: make validate runs it with a budget), (a3) = (a) on the 3D mesh
   of scenes/default.scene, (e) = (b) on that 3D mesh (b3), (k) a ramp of ten noisy flat stages
   (lambda_s 2.0 .. 2.18 on 30 x 15 x 31, Kuhn and mirrored) with the measured Fourier blocks
   measured at every stage against kept for five (fourier_keep, lce-fem's fourier_every = 5). Prints: problem, solver, force evaluations, wall time, residual, E/V,
   ratios of evaluations and time to damped dynamics. Usage: bench_static [abcd] [solver ids]
   (ids: -1 damped, -2 fire, 0 lbfgs, 1 cg, 2 fire2, 3 newton, 4 lbfgs with the exact tangent
   preconditioner (precond = 5; in 3D on the y-invariant fields; its evaluations include the 76 that build it), 5 lbfgs-ty
   the same on every y-Fourier mode (TMODES = n: the first n, tangent_modes), 6 lbfgs-m with the measured Fourier
   blocks (fourier_measured; its evaluations include the 31-61 that measure them); env MEM, PRE, MAXSTEP, DTMAX set the
   static options, FM=1 the measured Fourier blocks for every static solver, DAMP and DTF the damping gamma and step factor c of damped dynamics and FIRE,
   MON=n prints the residual every n iterations). Default: a, b, a3, b3, k. */
#define _POSIX_C_SOURCE 200809L
#define LCE_IMPLEMENTATION
#include "lce.h"
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

static double now_s(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

typedef struct run {
    long evals; double sec, fres, EV; lce_result r;
} run_t;

static int mon(void *ctx, lce_fem_t *fem, const lce_fem_stats_t *st)
{
    (void)ctx; (void)fem;
    fprintf(stderr, "   steps %6ld fres %.3e E %.15e\n", st->steps, st->fres, st->energy);
    return 0;
}

/* solver: -1 damped, -2 FIRE (lce_fem_relax), >= 0 lce_fem_static_method */
static run_t solve(lce_fem_t *fem, const lce_material_t *m, int solver, double ftol, long budget)
{
    lce_fem_solve_options_t so = lce_fem_solve_options_default();
    lce_fem_stats_t st;
    run_t R;
    double t0 = now_s();
    so.ftol = ftol; so.max_steps = budget;
    if (getenv("MON")) { so.monitor = mon; so.monitor_every = atoi(getenv("MON")); }
    lce_fem_solver_reset(fem);
    if (solver < 0) {
        so.method = solver == -1 ? LCE_FEM_DAMPED : LCE_FEM_FIRE;
        if (getenv("DAMP")) so.damping = atof(getenv("DAMP"));      /* gamma of damped dynamics */
        if (getenv("DTF")) so.dt_factor = atof(getenv("DTF"));      /* c of the explicit step */
        R.r = lce_fem_relax(fem, m, &so, &st);
        R.evals = st.steps + 1;
    } else {
        lce_fem_static_options_t sp = lce_fem_static_options_default();
        lce_fem_static_t S;
        sp.method = solver >= 4 ? LCE_FEM_STATIC_LBFGS : solver;
        if (solver == 4 || solver == 5) sp.precond = 5;
        if (solver == 6 || (getenv("FM") && atoi(getenv("FM")))) sp.fourier_measured = 1;   /* the measured Fourier blocks (lce.h 8.3b) */
        /* 5: the tangent on every y-Fourier mode (TMODES = n: on the first n) */
        if (solver == 5) sp.tangent_modes = getenv("TMODES") ? atoi(getenv("TMODES")) : 0;
        if (getenv("MEM")) sp.memory = atoi(getenv("MEM"));
        if (getenv("PRE")) sp.precond = atoi(getenv("PRE"));
        if (getenv("DTMAX")) sp.fire_dtmax = atof(getenv("DTMAX"));
        if (getenv("MAXSTEP")) sp.max_step = atof(getenv("MAXSTEP"));
        lce_fem_static_create(&S, fem, &sp);
        R.r = lce_fem_minimize(fem, m, &so, &sp, &S, &st, &R.evals);
        if (getenv("VERBOSE")) fprintf(stderr, "  iter %ld rejected %ld restarts %ld force_mode %d\n", S.iter, S.rejected, S.restarts, S.force_mode);
        lce_fem_static_free(&S);
    }
    R.sec = now_s() - t0;
    R.fres = st.fres;
    R.EV = st.energy / (fem->L[0] * fem->L[1] * fem->L[2]);
    return R;
}

static const char *sname(int s)
{
    return s == -1 ? "damped" : s == -2 ? "fire" : s == 0 ? "lbfgs" : s == 1 ? "cg" : s == 2 ? "fire2" : s == 3 ? "newton" : s == 4 ? "lbfgs-t" : s == 5 ? "lbfgs-ty" : "lbfgs-m";
}

static void row(const char *prob, int s, run_t R, const run_t *ref)
{
    printf("%-28s %-7s %9ld %9.2f %10.2e %18.12f", prob, sname(s), R.evals, R.sec, R.fres, R.EV);
    if (ref) printf("  %7.1fx %6.1fx  %.1e", (double)ref->evals / R.evals, ref->sec / R.sec, fabs(R.EV - ref->EV) / fabs(ref->EV));
    printf("  %s\n", R.r == LCE_OK ? "" : lce_result_string(R.r));
    fflush(stdout);
}

static lce_fem_mesh_options_t mesh(double Lx, double Ly, double Lz, int nx, int ny, int nz)
{
    lce_fem_mesh_options_t o = lce_fem_mesh_options_default();
    o.L[0] = Lx; o.L[1] = Ly; o.L[2] = Lz; o.n[0] = nx; o.n[1] = ny; o.n[2] = nz;
    return o;
}

static int solvers[10], nsolvers, user_solvers = 0;
static void set_solvers(int n, const int *list)
{
    int q;
    if (user_solvers) return;
    nsolvers = n;
    for (q = 0; q < n; q++) solvers[q] = list[q];
}
static const int all_solvers[8] = {-1, -2, 0, 6, 4, 3, 1, 2}, main_solvers[4] = {-1, 0, 6, 3}, crease_solvers[6] = {-1, -2, 0, 6, 4, 3},
                 relaxed_solvers[3] = {-1, 0, 6}, crease3_solvers[5] = {-1, 0, 6, 4, 5};

/* the 2.40 creased state of mesh o, cached in ck: grown at 2.45 from noise 0.03 h by solver s1,
   relaxed at 2.40 by s2 to 1e-10; prints its amplitude */
static void creased_state(lce_fem_t *fem, lce_material_t *m, const char *ck, int s1, int s2)
{
    long i, n = (long)fem->nx * fem->ny;
    double *hg = (double *)malloc(n * sizeof(double)), mn = 1e300, mx = -1e300;
    if (lce_fem_load(fem, ck, NULL, 0, NULL) != LCE_OK) {
        lce_rng_t rng;
        run_t R;
        char lab[64];
        lce_rng_seed(&rng, 4);
        lce_fem_perturb(fem, 0.03 * fem->h[2], &rng);
        m->lambda_s = 2.45;
        R = solve(fem, m, s1, 1e-6, 40000);
        snprintf(lab, sizeof lab, "    prep: %s at 2.45", sname(s1));
        row(lab, s1, R, NULL);
        m->lambda_s = 2.40;
        R = solve(fem, m, s2, 1e-10, 100000);
        snprintf(lab, sizeof lab, "    prep: %s at 2.40", sname(s2));
        row(lab, s2, R, NULL);
        lce_fem_save(fem, ck, NULL, 0);
    }
    lce_fem_height(fem, hg);
    for (i = 0; i < n; i++) { if (hg[i] < mn) mn = hg[i]; if (hg[i] > mx) mx = hg[i]; }
    printf("    2.40 state: amplitude/t = %.4f (creased if >> 0.02)\n", (mx - mn) / fem->L[2]);
    free(hg);
}

static void problem(const char *name, lce_fem_mesh_options_t o, const lce_material_t *m, const double *u0,
                    double ftol, long budget)
{
    lce_fem_t fem;
    run_t ref, R;
    int q, have = 0;
    lce_fem_create(&fem, &o);
    for (q = 0; q < nsolvers; q++) {
        memcpy(fem.u, u0, 3 * fem.nnodes * sizeof(double));
        R = solve(&fem, m, solvers[q], ftol, budget);
        if (solvers[q] == -1) { ref = R; have = 1; }
        row(name, solvers[q], R, have && solvers[q] != -1 ? &ref : NULL);
    }
    lce_fem_free(&fem);
}

int main(int argc, char **argv)
{
    int a;
    const char *which = argc > 1 ? argv[1] : "abdek";
    if (argc > 2) { nsolvers = 0; user_solvers = 1; for (a = 2; a < argc && a < 10; a++) solvers[nsolvers++] = atoi(argv[a]); }
    printf("static equilibrium: force evaluations (line-search trials and Hessian products included) and wall time\n"
           "to the residual max|f|/(mu hbar^2) < ftol; ratios are damped dynamics / solver. Solvers: damped and fire\n"
           "(lce_fem_relax), lbfgs (default: memory 20, Fourier preconditioner), newton (truncated Newton, same\n"
           "preconditioner), cg (PR+), fire2 (FIRE 2.0 on lumped masses). OMP threads: default.\n");
    printf("%-28s %-7s %9s %9s %10s %18s  %8s %7s  %s\n", "problem", "solver", "evals", "wall s", "residual", "E/V",
           "evals/x", "time/x", "|dE/E|");
    if (strchr(which, 'a')) {
        lce_fem_mesh_options_t o = mesh(0.1, 0.1 / 30, 0.1, 30, 1, 31);
        lce_material_t m = lce_material_default(LCE_LAW_NH_SPONT);
        lce_fem_t fem;
        lce_rng_t rng;
        m.bulk = 100; m.lambda_s = 2.2;
        lce_fem_create(&fem, &o);
        lce_rng_seed(&rng, 4);
        lce_fem_perturb(&fem, 0.03 * fem.h[2], &rng);
        set_solvers(8, all_solvers);
        problem("(a) flat 30x1x31 ls 2.2", o, &m, fem.u, 1e-8, 400000);
        lce_fem_free(&fem);
    }
    if (strchr(which, 'd')) {
        /* (a) on the 3D mesh of scenes/default.scene */
        lce_fem_mesh_options_t o = mesh(0.1, 0.05, 0.1, 30, 15, 31);
        lce_material_t m = lce_material_default(LCE_LAW_NH_SPONT);
        lce_fem_t fem;
        lce_rng_t rng;
        m.bulk = 100; m.lambda_s = 2.2;
        lce_fem_create(&fem, &o);
        lce_rng_seed(&rng, 4);
        lce_fem_perturb(&fem, 0.03 * fem.h[2], &rng);
        set_solvers(4, main_solvers);
        problem("(a3) flat 30x15x31 ls 2.2", o, &m, fem.u, 1e-8, getenv("BUDGET") ? atol(getenv("BUDGET")) : 400000);
        lce_fem_free(&fem);
    }
    if (strchr(which, 'b')) {
        /* the 2.40 creased state: FIRE grows a crease at 2.45 out of the noisy flat state, the
           static solver then relaxes it at 2.40 (cached in build/) */
        lce_fem_mesh_options_t o = mesh(0.1, 0.1 / 30, 0.1, 30, 1, 31);
        lce_material_t m = lce_material_default(LCE_LAW_NH_SPONT);
        lce_fem_t fem;
        m.bulk = 100;
        lce_fem_create(&fem, &o);
        creased_state(&fem, &m, "build/bench_static_b240.ckpt", -2, 0);
        m.lambda_s = 2.45;
        /* cg and fire2 take 190000 evaluations here (measured): left out */
        set_solvers(6, crease_solvers);
        problem("(b) creased 2.40->2.45", o, &m, fem.u, 1e-8, 400000);
        lce_fem_free(&fem);
    }
    if (strchr(which, 'e')) {
        /* (b) on the 3D mesh of scenes/default.scene: the 2.45 stage from the 2.40 crease (a line
           along y; prepared by the tangent-preconditioned solver, cached in build/) */
        lce_fem_mesh_options_t o = mesh(0.1, 0.05, 0.1, 30, 15, 31);
        lce_material_t m = lce_material_default(LCE_LAW_NH_SPONT);
        lce_fem_t fem;
        m.bulk = 100;
        lce_fem_create(&fem, &o);
        creased_state(&fem, &m, "build/bench_static_e240.ckpt", 4, 4);
        m.lambda_s = 2.45;
        set_solvers(5, crease3_solvers);
        problem("(b3) creased 30x15x31", o, &m, fem.u, 1e-8, 400000);
        lce_fem_free(&fem);
    }
    if (strchr(which, 'k')) {
        /* ten flat stages, each from the last stage's state plus noise 0.03 h, blocks measured at
           every stage (keep 0) or at stages 1 and 6 and kept between (keep 1, fourier_material =
           the material of that stage): evaluations and time of the ten, and the largest |dE/E|
           of a stage against the first route */
        int split;
        for (split = 0; split < 2; split++) {
            lce_fem_mesh_options_t o = mesh(0.1, 0.05, 0.1, 30, 15, 31);
            lce_fem_t fem;
            double E0[10], dE = 0, *u0;
            int keep, sgi;
            o.split = split ? LCE_FEM_SPLIT_MIRRORED : LCE_FEM_SPLIT_KUHN;
            lce_fem_create(&fem, &o);
            u0 = (double *)malloc(3 * fem.nnodes * sizeof(double));
            memcpy(u0, fem.u, 3 * fem.nnodes * sizeof(double));
            for (keep = 0; keep < 2; keep++) {
                lce_fem_solve_options_t so = lce_fem_solve_options_default();
                lce_fem_static_options_t sp = lce_fem_static_options_default();
                lce_fem_static_t S;
                lce_material_t m = lce_material_default(LCE_LAW_NH_SPONT), fm;
                lce_fem_stats_t st;
                run_t R;
                double t0 = now_s();
                m.bulk = 100;
                memcpy(fem.u, u0, 3 * fem.nnodes * sizeof(double));
                sp.fourier_measured = 1; sp.fourier_keep = keep; sp.fourier_material = keep ? &fm : NULL;
                so.ftol = 1e-8; so.max_steps = 20000;
                lce_fem_static_create(&S, &fem, &sp);
                R.evals = 0; R.r = LCE_OK;
                for (sgi = 0; sgi < 10; sgi++) {
                    lce_rng_t rng;
                    long ev = 0;
                    lce_result r;
                    m.lambda_s = 2.0 + 0.02 * sgi;
                    if (sgi % 5 == 0) fm = m;
                    lce_rng_seed(&rng, 40 + (uint64_t)sgi);
                    lce_fem_perturb(&fem, 0.03 * fem.h[2], &rng);
                    lce_fem_solver_reset(&fem);
                    lce_fem_static_reset(&S);
                    r = lce_fem_minimize(&fem, &m, &so, &sp, &S, &st, &ev);
                    if (r != LCE_OK) R.r = r;
                    R.evals += ev;
                    if (keep) dE = fmax(dE, fabs(st.energy - E0[sgi]) / fabs(E0[sgi]));
                    else E0[sgi] = st.energy;
                }
                R.sec = now_s() - t0;
                R.fres = st.fres;
                R.EV = st.energy / (fem.L[0] * fem.L[1] * fem.L[2]);
                lce_fem_static_free(&S);
                printf("%-28s %-7s %9ld %9.2f %10.2e %18.12f  %s\n", split ? "(k) 10 flat, mirrored" : "(k) 10 flat, kuhn",
                       keep ? "kept5" : "each", R.evals, R.sec, R.fres, R.EV, R.r == LCE_OK ? "" : lce_result_string(R.r));
                if (keep) printf("%-28s largest |dE/E| of a stage against measuring at each: %.1e\n", "", dE);
            }
            free(u0);
            lce_fem_free(&fem);
        }
    }
    if (strchr(which, 'c')) {
        /* the relaxed law (the smooth law of the shipped table, variational) at f = 1, 2t x 2t x t,
           20 x 20 x 11 nodes, from F = I + noise; with the nodal bulk term alone (the paper's form)
           and with beta = 0.02 of it per element (lce.h 8.2: the element-volume modes) */
        lce_fem_mesh_options_t o = mesh(0.1, 0.1, 0.05, 20, 20, 11);
        lce_material_t m = lce_material_default(LCE_LAW_NH_SPONT);
        lce_table_t *tab = NULL;
        lce_fem_t fem;
        lce_rng_t rng;
        char err[256];
        int b;
        if (lce_tab_load(&tab, "data/r2_ls2_a0.05.lcet", err, sizeof err) != LCE_OK) {
            printf("(c) skipped: %s\n", err);
        } else {
            lce_tab_material(&m, tab, 0);
            m.bulk = 100; m.f = 1;
            for (b = getenv("CFORM") ? atoi(getenv("CFORM")) : 0; b < 2; b++) {   /* CFORM=1: only beta = 0.02 */
                o.vol_element = b ? 0.02 : 0.0;
                lce_fem_create(&fem, &o);
                lce_rng_seed(&rng, 4);
                lce_fem_perturb(&fem, 0.01 * fem.h[2], &rng);
                set_solvers(3, relaxed_solvers);
                problem(b ? "(c) r2 f=1 20x20x11 b0.02" : "(c) r2 f=1 20x20x11 b0", o, &m, fem.u, 1e-6,
                        getenv("BUDGET") ? atol(getenv("BUDGET")) : 400000);
                lce_fem_free(&fem);
            }
            lce_tab_free(tab);
        }
    }
    if (strchr(which, 's')) {
        /* mesh sequencing (lce_fem_interpolate) on (c) with beta = 0.02: the pattern grown on the
           mesh of half the nodes per length (10 x 10 x 6, from F = I + noise), carried over and
           finished on 20 x 20 x 11, against (c) directly from noise on 20 x 20 x 11. Costs in
           evaluations of the fine mesh: a coarse evaluation counts its share of the tets. The two
           routes start from different noise, so they may end in different local minima of the
           patterned energy: |dE/E| says how far apart. */
        lce_fem_mesh_options_t o = mesh(0.1, 0.1, 0.05, 20, 20, 11), oc = mesh(0.1, 0.1, 0.05, 10, 10, 6);
        lce_material_t m = lce_material_default(LCE_LAW_NH_SPONT);
        lce_table_t *tab = NULL;
        lce_fem_t fem, cf;
        lce_rng_t rng;
        char err[256];
        long budget = getenv("BUDGET") ? atol(getenv("BUDGET")) : 400000;
        if (lce_tab_load(&tab, "data/r2_ls2_a0.05.lcet", err, sizeof err) != LCE_OK) {
            printf("(s) skipped: %s\n", err);
        } else {
            run_t ref, Rc, Rf, R;
            double share;
            lce_tab_material(&m, tab, 0);
            m.bulk = 100; m.f = 1;
            o.vol_element = oc.vol_element = 0.02;
            lce_fem_create(&fem, &o);
            lce_fem_create(&cf, &oc);
            share = (double)cf.ntets / (double)fem.ntets;
            lce_rng_seed(&rng, 4);
            lce_fem_perturb(&fem, 0.01 * fem.h[2], &rng);
            ref = solve(&fem, &m, 0, 1e-6, budget);
            row("(s) direct 20x20x11", 0, ref, NULL);
            lce_rng_seed(&rng, 4);
            lce_fem_perturb(&cf, 0.01 * cf.h[2], &rng);
            Rc = solve(&cf, &m, 0, 1e-6, budget);
            row("(s) coarse 10x10x6", 0, Rc, NULL);
            lce_fem_interpolate(&fem, &cf);
            Rf = solve(&fem, &m, 0, 1e-6, budget);
            row("(s) then 20x20x11", 0, Rf, NULL);
            R = Rf;
            R.evals = (long)floor(Rf.evals + share * Rc.evals + 0.5);
            R.sec = Rf.sec + Rc.sec;
            R.r = Rc.r != LCE_OK ? Rc.r : Rf.r;
            row("(s) sequenced, fine-equiv.", 0, R, &ref);
            lce_fem_free(&fem); lce_fem_free(&cf);
            lce_tab_free(tab);
        }
    }
    return 0;
}
