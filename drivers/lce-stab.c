/* lce-stab: linear (Biot-type) stability of a clamped-free LCE half-space, SI "Linear stability".

   lce-stab --law nh-spont|ni|r2 [--lambda-s L] [--alpha A] [--f F] [--bulk B] [--table FILE]
            [--moduli paper-lce|paper-fc] [--norm impedance|paper] [--theta-steps N]
            [--find lambda-s|f] [-o out.csv] [--svg plot.svg]          (-h: every option)

   For each wavevector angle theta in [0, pi/2] (from the director n0 = x) it prints
   "theta/pi  min_eigenvalue": the smallest eigenvalue of the energy of the decaying half-space
   solutions about the base state F0 = I + gamma z(x)z (P(F0) z = 0), with the incremental moduli
   from central differences of the PK1 stress. Negative = unstable. The header names the
   normalisation (impedance: invariant, units of mu; paper: the Supplement's z-normalised modes).
   --find bisects for the threshold (lambda_s or f) at which the most unstable angle first goes
   unstable and prints the threshold and that angle. --svg draws the curves like Fig. 5(a).
   r2 needs a relaxation table (lce-relax); a mixture f W_R2 + (1-f) W_NH is --law r2 --f F.
   The moduli come from the exactly re-minimised stress (lce_tab_exact), every finite-difference
   point seeded from the base state's microstructure so all of them follow one minimisation branch.
   Exit status: 0 done, 1 bad input (a table, a bracket without a sign change), 2 usage, 3 a
   numerical failure (non-finite moduli or eigenvalues) or a failed write. */
#define _POSIX_C_SOURCE 200809L /* sigaction (lce_cli.h) */
#ifndef LCE_LINKED /* make links one shared build of the implementation, build/lce.o */
#define LCE_IMPLEMENTATION
#endif
#include "lce.h"
#include "lce_cli.h"

#define STAB_PI 3.14159265358979323846

typedef struct params {
    const char *law;      /* nh-spont | ni | r2 */
    double lambda_s, alpha, f, bulk, mu;
    int f_given, ls_given, alpha_given, bulk_given, exact_given, h_given, norm_given, tol_given;
    const char *table;
    int exact;            /* r2: 1 exact seeded re-minimisation (default), 0 interpolated table */
    const char *moduli;   /* NULL, paper-lce, paper-fc */
    int transpose;        /* 1: A_ijkl -> A_jilk (the Supplement's equations' reading) */
    lce_stab_norm norm;
    int steps;
    double h;             /* FD step */
    int richardson;
    double zero_tol;
    const char *find;     /* NULL, lambda-s, f */
    double find_a, find_b, ptol;
    int range_given;
    const char *out, *svg, *svg_values;
    int quiet;
    int print_moduli;
} params_t;

static params_t params_default(void)
{
    params_t p;
    memset(&p, 0, sizeof p);
    p.law = "nh-spont";
    p.lambda_s = 2.0; p.alpha = 0.05; p.f = 1.0; p.bulk = -1; /* 100 mu */ p.mu = 1.0;
    p.exact = 1;
    p.norm = LCE_STAB_NORM_IMPEDANCE;
    p.steps = 50;
    p.h = 1e-4;
    p.ptol = 1e-6;
    return p;
}

static void usage_short(FILE *o)
{
    fprintf(o, "usage: lce-stab --law nh-spont|ni|r2 [options]   (-h: every option)\n");
}

static void usage(FILE *o)
{
    fprintf(o,
        "usage: lce-stab --law nh-spont|ni|r2 [options]\n"
        "       lce-stab --moduli paper-lce|paper-fc [options]\n"
        "  --law nh-spont|ni|r2  energy: nh-spont W_NH(F Ls^-1(x)); ni W_NI (S9); r2 relaxed W_R2 (table);\n"
        "                    a mixture f W_LCE + (1-f) W_NH is --f F with ni or r2\n"
        "  --lambda-s L      spontaneous elongation, in [1e-3, 1e3] (default 2; r2: the table's)\n"
        "  --alpha A         non-ideality of W_NI, in [0, 1e3] (default 0.05; r2: the table's)\n"
        "  --f F             nematic fraction f W_LCE + (1-f) W_NH, in [0, 1] (default 1; ni, r2)\n"
        "  --bulk B          bulk modulus of W(F J^-1/3) + B/2 (J-1)^2, in (0, 1e30] (default 100 mu)\n"
        "  --mu M            shear modulus, in [1e-30, 1e30] (default 1)\n"
        "  --table FILE      relaxation table for r2 (lce-relax output; required for it)\n"
        "  --exact, --no-exact  r2: exact seeded re-minimisation at every FD point (default), or the\n"
        "                    interpolated table stress\n"
        "  --moduli paper-lce|paper-fc  use the Supplement's listed moduli (pure LCE, or f_c = 0.963)\n"
        "                    instead of a law (no base state or FD needed)\n"
        "  --transpose       use A_ijkl := A_jilk, the reading the Supplement's equations EL(1-3)\n"
        "                    imply (Lambda_rc = delta + du_c/dX_r); default off (F_ij = delta + du_i/dX_j)\n"
        "  --norm impedance|paper  normalisation of the eigenvalue (default impedance)\n"
        "  --theta-steps N   theta grid 0..pi/2 in N intervals, in [1, 100000] (default 50)\n"
        "  --h H             finite-difference step on F, in (0, 0.1] (default 1e-4)\n"
        "  --richardson      Richardson-extrapolated moduli (default off)\n"
        "  --zero-tol Z      set moduli |A| <= Z to zero, >= 0 (default 0 = off)\n"
        "  --find lambda-s|f threshold search (nh-spont/ni: lambda-s; ni/r2: f)\n"
        "  --find-range A,B  bracket (default lambda-s: 1.5,3; f: 0.9,1)\n"
        "  --ptol P          threshold tolerance, in (0, 0.1] (default 1e-6)\n"
        "  -o FILE           write the sweep as CSV\n"
        "  --svg FILE        plot min eigenvalue vs theta/pi like Fig. 5(a)\n"
        "  --svg-values LIST curves for several f (ni/r2, default 0.95,0.963,1) or lambda_s\n"
        "                    (nh-spont, default 2,2.25,2.5); with --moduli both paper lists\n"
        "  --print-moduli    list the non-zero A_ijkl = d2W/dF_ij dF_kl (ij <= kl) and the\n"
        "                    Supplement's name W^{pattern} of each, before the sweep\n"
        "  -q, --quiet       no progress on stderr\n"
        "  -h, --help        this help\n"
        "exit status: 0 done, 1 bad input, 2 usage, 3 numerical failure or write error\n");
}

/* ---- moduli of a configuration ---- */
typedef struct ctx {
    const params_t *p;
    lce_table_t *tab;
    int kind;             /* what --find / the svg family varies: 0 lambda_s, 1 f */
    double ls, f;         /* current values */
    /* report of the last build */
    double gamma, base_res, fd_err, fd_asym;
    int base_iters, nzeroed;
} ctx_t;

static int is_relaxed(const params_t *p) { return !strcmp(p->law, "r2"); }

static lce_result build_material(ctx_t *c, lce_material_t *m)
{
    const params_t *p = c->p;
    if (!strcmp(p->law, "nh-spont")) *m = lce_material_default(LCE_LAW_NH_SPONT);
    else if (!strcmp(p->law, "ni")) *m = lce_material_default(LCE_LAW_NI);
    else {
        lce_result r;
        *m = lce_material_default(LCE_LAW_R2);
        r = lce_tab_material(m, c->tab, 0); /* interpolated table stress (--exact 0) */
        if (r != LCE_OK) return r;
    }
    m->mu = p->mu;
    m->bulk = p->bulk;
    if (!is_relaxed(p)) { m->lambda_s = c->ls; m->alpha = p->alpha; }
    if (strcmp(p->law, "nh-spont")) m->f = c->f;
    return LCE_OK;
}

static void transpose_moduli(double A[81])
{
    double B[81];
    int i, j, k, l;
    for (i = 0; i < 3; i++)
        for (j = 0; j < 3; j++)
            for (k = 0; k < 3; k++)
                for (l = 0; l < 3; l++) B[27 * i + 9 * j + 3 * k + l] = A[27 * j + 9 * i + 3 * l + k];
    memcpy(A, B, sizeof B);
}

static lce_result moduli_now(ctx_t *c, double A[81])
{
    const params_t *p = c->p;
    lce_material_t m;
    lce_stab_base_stats_t bs;
    lce_stab_fd_stats_t fs;
    lce_stab_fd_options_t fo = lce_stab_fd_options_default();
    double F0[9];
    lce_result r;
    if (p->moduli) {
        r = lce_stab_moduli_paper(A, !strcmp(p->moduli, "paper-fc") ? LCE_STAB_PAPER_FC : LCE_STAB_PAPER_LCE,
                                  0, &c->gamma);
        c->base_res = 0; c->fd_err = 0; c->fd_asym = 0; c->nzeroed = 0; c->base_iters = 0;
        if (r == LCE_OK && p->transpose) transpose_moduli(A);
        return r;
    }
    fo.h = p->h; fo.richardson = p->richardson; fo.zero_tol = p->zero_tol;
    if (is_relaxed(p) && p->exact) {
        /* the paper's route: exact re-minimisation at every point, seeded from the base state */
        r = lce_stab_relaxed_moduli(A, &c->gamma, c->tab, p->mu, p->bulk, c->f, &fo, &fs, &bs);
        if (r != LCE_OK) return r;
        c->base_res = bs.residual; c->base_iters = bs.iterations;
        c->fd_err = fs.err_est; c->fd_asym = fs.asym; c->nzeroed = fs.nzeroed;
        if (p->transpose) transpose_moduli(A);
        return LCE_OK;
    }
    r = build_material(c, &m);
    if (r != LCE_OK) return r;
    r = lce_stab_base_state(&m, &c->gamma, &bs);
    if (r != LCE_OK) return r;
    c->base_res = bs.residual; c->base_iters = bs.iterations;
    lce_m3_identity(F0); F0[8] += c->gamma;
    r = lce_stab_moduli(A, &m, F0, &fo, &fs);
    if (r != LCE_OK) return r;
    c->fd_err = fs.err_est; c->fd_asym = fs.asym; c->nzeroed = fs.nzeroed;
    if (p->transpose) transpose_moduli(A);
    return LCE_OK;
}

static lce_result moduli_at(void *vc, double val, double A[81])
{
    ctx_t *c = (ctx_t *)vc;
    if (c->kind == 0) c->ls = val; else c->f = val;
    if (!c->p->quiet) fprintf(stderr, "  %s = %.9g\n", c->kind == 0 ? "lambda_s" : "f", val);
    return moduli_now(c, A);
}

/* the Supplement's W_N^{pattern} name of d2W/dF_ij dF_kl: a 3x3 pattern, 1 at (i,j) and (k,l) */
static void print_moduli(const double A[81])
{
    double amax = 0;
    int ij, kl, r;
    for (ij = 0; ij < 81; ij++) amax = fmax(amax, fabs(A[ij]));
    printf("# moduli A_ijkl (F_ij = delta_ij + du_i/dX_j, indices 1..3), |A| > 1e-9 max|A|:\n");
    for (ij = 0; ij < 9; ij++)
        for (kl = ij; kl < 9; kl++) {
            int pat[9] = {0, 0, 0, 0, 0, 0, 0, 0, 0};
            double v = A[9 * ij + kl];
            if (!(fabs(v) > 1e-9 * amax)) continue;
            pat[ij]++; pat[kl]++;
            printf("#   A_%d%d%d%d = %12.6g   W^((", ij / 3 + 1, ij % 3 + 1, kl / 3 + 1, kl % 3 + 1, v);
            for (r = 0; r < 3; r++) printf("(%d,%d,%d)%s", pat[3 * r], pat[3 * r + 1], pat[3 * r + 2], r < 2 ? "," : "");
            printf(")\n");
        }
}

#define USAGE_ERR(...) do { cli_err(__VA_ARGS__); return CLI_USAGE; } while (0)

static int all_finite(const double *v, int n)
{
    int k;
    for (k = 0; k < n; k++) if (!(v[k] - v[k] == 0)) return 0;
    return 1;
}

/* the command line into p; CLI_OK, or an exit status after a message (-h: returns -1) */
static int parse_args(params_t *p, int argc, char **argv)
{
    int i, given_o = 0, given_svg_values = 0;
    int gave_range = 0, gave_ptol = 0, gave_fdopt = 0, gave_law = 0;
    if (argc < 2) { usage_short(stderr); return CLI_USAGE; }
    for (i = 1; i < argc; i++) {
        const char *a = argv[i], *v;
        double x;
        int n;
        if (cli_is(a, "--help", "-h")) { usage(stdout); return -1; }
        if (cli_is(a, "--quiet", "-q")) { p->quiet = 1; continue; }
        if (cli_is(a, "--print-moduli", NULL)) { p->print_moduli = 1; continue; }
        if (cli_is(a, "--exact", NULL)) { p->exact = 1; p->exact_given = 1; continue; }
        if (cli_is(a, "--no-exact", NULL)) { p->exact = 0; p->exact_given = 1; continue; }
        if (cli_is(a, "--transpose", NULL)) { p->transpose = 1; continue; }
        if (cli_is(a, "--richardson", NULL)) { p->richardson = 1; gave_fdopt = 1; continue; }
        if (!(cli_is(a, "--law", NULL) || cli_is(a, "--lambda-s", NULL) || cli_is(a, "--alpha", NULL) ||
              cli_is(a, "--f", NULL) || cli_is(a, "--bulk", NULL) || cli_is(a, "--mu", NULL) ||
              cli_is(a, "--table", NULL) || cli_is(a, "--moduli", NULL) || cli_is(a, "--norm", NULL) ||
              cli_is(a, "--theta-steps", NULL) || cli_is(a, "--h", NULL) || cli_is(a, "--zero-tol", NULL) ||
              cli_is(a, "--find", NULL) || cli_is(a, "--find-range", NULL) || cli_is(a, "--ptol", NULL) ||
              cli_is(a, "-o", NULL) || cli_is(a, "--svg", NULL) || cli_is(a, "--svg-values", NULL)))
            return cli_unknown(a);
        if (!(v = cli_value(argc, argv, &i))) return CLI_USAGE;
        if (!strcmp(a, "--law")) {
            if (!strcmp(v, "mix")) USAGE_ERR("--law mix was removed: a mixture f W_R2 + (1-f) W_NH is --law r2 --f F");
            if (strcmp(v, "nh-spont") && strcmp(v, "ni") && strcmp(v, "r2")) USAGE_ERR("--law '%s': expected nh-spont, ni or r2", v);
            p->law = v; gave_law = 1;
        } else if (!strcmp(a, "--lambda-s")) {
            if (!cli_num(v, &p->lambda_s) || !(p->lambda_s >= 1e-3 && p->lambda_s <= 1e3)) USAGE_ERR("--lambda-s '%s': expected a number in [1e-3, 1e3]", v);
            p->ls_given = 1;
        } else if (!strcmp(a, "--alpha")) {
            if (!cli_num(v, &p->alpha) || !(p->alpha >= 0 && p->alpha <= 1e3)) USAGE_ERR("--alpha '%s': expected a number in [0, 1e3]", v);
            p->alpha_given = 1;
        } else if (!strcmp(a, "--f")) {
            if (!cli_num(v, &p->f) || !(p->f >= 0 && p->f <= 1)) USAGE_ERR("--f '%s': expected a number in [0, 1]", v);
            p->f_given = 1;
        } else if (!strcmp(a, "--bulk")) {
            if (!cli_num(v, &p->bulk) || !(p->bulk > 0 && p->bulk <= 1e30)) USAGE_ERR("--bulk '%s': expected a number in (0, 1e30]", v);
            p->bulk_given = 1;
        } else if (!strcmp(a, "--mu")) {
            if (!cli_num(v, &p->mu) || !(p->mu >= 1e-30 && p->mu <= 1e30)) USAGE_ERR("--mu '%s': expected a number in [1e-30, 1e30]", v);
        } else if (!strcmp(a, "--table")) {
            p->table = v;
        } else if (!strcmp(a, "--moduli")) {
            if (strcmp(v, "paper-lce") && strcmp(v, "paper-fc")) USAGE_ERR("--moduli '%s': expected paper-lce or paper-fc", v);
            p->moduli = v;
        } else if (!strcmp(a, "--norm")) {
            if (!strcmp(v, "impedance")) p->norm = LCE_STAB_NORM_IMPEDANCE;
            else if (!strcmp(v, "paper")) p->norm = LCE_STAB_NORM_PAPER;
            else USAGE_ERR("--norm '%s': expected impedance or paper", v);
            p->norm_given = 1;
        } else if (!strcmp(a, "--theta-steps")) {
            if (!cli_int(v, 1, 100000, &p->steps)) USAGE_ERR("--theta-steps '%s': expected an integer in [1, 100000]", v);
        } else if (!strcmp(a, "--h")) {
            if (!cli_num(v, &p->h) || !(p->h > 0) || p->h > 0.1) USAGE_ERR("--h '%s': expected a number in (0, 0.1]", v);
            gave_fdopt = 1;
        } else if (!strcmp(a, "--zero-tol")) {
            if (!cli_num(v, &p->zero_tol) || !(p->zero_tol >= 0 && p->zero_tol <= 1e30)) USAGE_ERR("--zero-tol '%s': expected a number >= 0", v);
            gave_fdopt = 1;
        } else if (!strcmp(a, "--find")) {
            if (strcmp(v, "lambda-s") && strcmp(v, "f")) USAGE_ERR("--find '%s': expected lambda-s or f", v);
            p->find = v;
        } else if (!strcmp(a, "--find-range")) {
            double ab[2];
            if (cli_list(v, ab, 2) != 2 || ab[0] == ab[1]) USAGE_ERR("--find-range '%s': expected A,B with A != B", v);
            p->find_a = ab[0]; p->find_b = ab[1]; p->range_given = 1; gave_range = 1;
        } else if (!strcmp(a, "--ptol")) {
            if (!cli_num(v, &p->ptol) || !(p->ptol > 0 && p->ptol <= 0.1)) USAGE_ERR("--ptol '%s': expected a number in (0, 0.1]", v);
            gave_ptol = 1;
        } else if (!strcmp(a, "-o")) {
            p->out = v; given_o = 1;
        } else if (!strcmp(a, "--svg")) {
            p->svg = v;
        } else {
            p->svg_values = v; given_svg_values = 1;
        }
        (void)x; (void)n;
    }
    /* combinations: an option that would have no effect is an error */
    if (p->moduli && (gave_law || p->ls_given || p->alpha_given || p->f_given || p->bulk_given || p->table ||
                      p->exact_given || gave_fdopt || p->find))
        USAGE_ERR("--moduli %s takes the Supplement's moduli: --law, its parameters, --table, --exact, --h, "
                  "--richardson, --zero-tol and --find do not apply", p->moduli);
    if (!p->moduli && !gave_law) USAGE_ERR("--law (or --moduli) is required");
    if (p->f_given && !strcmp(p->law, "nh-spont")) USAGE_ERR("--f: law nh-spont has no nematic fraction (use ni or r2)");
    if (p->alpha_given && !strcmp(p->law, "nh-spont")) USAGE_ERR("--alpha: law nh-spont has no non-ideality");
    if (!is_relaxed(p) && (p->table || p->exact_given)) USAGE_ERR("--table, --exact and --no-exact apply to --law r2 only");
    if (p->find && !strcmp(p->find, "lambda-s") && is_relaxed(p))
        USAGE_ERR("--find lambda-s needs an analytic law (nh-spont or ni): a table has one lambda_s");
    if (p->find && !strcmp(p->find, "f") && !strcmp(p->law, "nh-spont"))
        USAGE_ERR("--find f needs ni or r2 (nh-spont has no nematic fraction)");
    if (p->find && (!strcmp(p->find, "f") ? p->f_given : p->ls_given))
        USAGE_ERR("--find %s searches that parameter: do not give it too", p->find);
    if (!p->find && (gave_range || gave_ptol)) USAGE_ERR("--find-range and --ptol apply to --find only");
    if (p->find && (given_o || p->svg || p->print_moduli || p->norm_given))
        USAGE_ERR("--find prints the threshold only: -o, --svg, --print-moduli and --norm apply to the sweep");
    if (given_svg_values && !p->svg) USAGE_ERR("--svg-values applies to --svg only");
    if (given_svg_values && p->moduli) USAGE_ERR("--svg-values: with --moduli the plot shows both paper lists");
    if (p->bulk < 0) p->bulk = 100.0 * p->mu;
    return CLI_OK;
}

typedef struct res {
    ctx_t c;
    double *curve, *curve2, *xs, *cv[16];
    cli_file csv;
} res_t;

static int stab_main(params_t *pp, res_t *R, int argc, char **argv)
{
    params_t p;
    ctx_t *cp = &R->c;
    int i, s, rc;
    double A[81], thmin, emin, thmin2, emin2;
    lce_stab_sweep_stats_t sst, sst2;
    int ndeg = 0, nnonell = 0, nreg = 0;
    lce_stab_sweep_options_t so = lce_stab_sweep_options_default();
    lce_result r;
    char err[512];
    FILE *csv = NULL;

    rc = parse_args(pp, argc, argv);
    if (rc < 0) return CLI_OK;
    if (rc != CLI_OK) return rc;
    p = *pp;
    memset(cp, 0, sizeof *cp);
    cp->p = pp; cp->ls = p.lambda_s; cp->f = p.f;
    cp->kind = ((p.find && !strcmp(p.find, "f")) || is_relaxed(&p)) ? 1 : 0; /* 0 lambda_s, 1 f */
    if (!p.moduli && is_relaxed(&p)) {
        lce_tab_info_t ti;
        if (!p.table) USAGE_ERR("--law r2 needs --table FILE (a relaxation table from lce-relax)");
        r = cli_tab_load(&cp->tab, p.table, err, sizeof err);
        if (r != LCE_OK) {
            if (err[0]) cli_err("--table %s", err);
            else cli_err("--table %s: %s", p.table, lce_result_string(r));
            return CLI_INPUT;
        }
        lce_tab_get_info(cp->tab, &ti);
        if (ti.order != 2) { cli_err("--table %s: an order-%d table; r2 needs order 2", p.table, ti.order); return CLI_INPUT; }
        if (p.ls_given && fabs(p.lambda_s - ti.lambda_s) > 1e-12 * ti.lambda_s)
            { cli_err("--lambda-s %g does not match the table's %g (%s)", p.lambda_s, ti.lambda_s, p.table); return CLI_INPUT; }
        if (p.alpha_given && fabs(p.alpha - ti.alpha) > 1e-12)
            { cli_err("--alpha %g does not match the table's %g (%s)", p.alpha, ti.alpha, p.table); return CLI_INPUT; }
        pp->lambda_s = ti.lambda_s; pp->alpha = ti.alpha; cp->ls = ti.lambda_s;
        p = *pp;
    }

    so.steps = p.steps;
    so.norm = LCE_STAB_NORM_IMPEDANCE;

    /* ---- threshold search ---- */
    if (p.find) {
        double pc, thc, a0 = p.find_a, b0 = p.find_b;
        lce_stab_find_stats_t fst;
        if (!p.range_given) {
            if (!strcmp(p.find, "lambda-s")) { a0 = 1.5; b0 = 3.0; } else { a0 = 0.9; b0 = 1.0; }
        }
        if (!strcmp(p.find, "f") ? !(a0 >= 0 && a0 <= 1 && b0 >= 0 && b0 <= 1) : !(a0 >= 1e-3 && a0 <= 1e3 && b0 >= 1e-3 && b0 <= 1e3))
            USAGE_ERR("--find-range %g,%g: outside the range of %s (%s)", a0, b0, p.find, !strcmp(p.find, "f") ? "[0, 1]" : "[1e-3, 1e3]");
        if (!p.quiet) fprintf(stderr, "lce-stab: threshold search for %s in [%g, %g]\n", p.find, a0, b0);
        r = lce_stab_find(&pc, &thc, moduli_at, cp, a0, b0, p.ptol, &so, &fst);
        if (r == LCE_ERR_ARGS) {
            cli_err("no sign change of the min eigenvalue in [%g, %g] (%g, %g): widen --find-range", a0, b0, fst.g_lo, fst.g_hi);
            return CLI_INPUT;
        }
        if (r != LCE_OK) { cli_err("threshold search failed: %s", lce_result_string(r)); return CLI_FAIL; }
        if (!(pc - pc == 0) || !(thc - thc == 0)) { cli_err("threshold search: non-finite result"); return CLI_FAIL; }
        if (!strcmp(p.find, "f"))
            printf("# law %s, lambda_s %g, alpha %g, bulk %g, mu %g, FD step %g\n", p.law, p.lambda_s, p.alpha,
                   p.bulk, p.mu, p.h);
        else
            printf("# law %s, alpha %g, f %g, bulk %g, mu %g, FD step %g\n", p.law, p.alpha,
                   strcmp(p.law, "nh-spont") ? p.f : 1.0, p.bulk, p.mu, p.h);
        printf("# threshold search: %d sweeps, final bracket %.2e (min eigenvalue %.3e .. %.3e, impedance norm)\n",
               fst.iterations, fst.bracket, fst.g_lo, fst.g_hi);
        printf("threshold %s = %.7f  critical theta/pi = %.5f\n", p.find, pc, thc / STAB_PI);
        if (!strcmp(p.find, "lambda-s")) printf("# (lambda_z/lambda_x at threshold: lambda_s^1.5 = %.5f)\n", pow(pc, 1.5));
        if (fflush(stdout) != 0 || ferror(stdout)) { cli_err("cannot write to stdout: %s", strerror(errno ? errno : EIO)); return CLI_FAIL; }
        return CLI_OK;
    }

    /* ---- sweep ---- */
    if (p.out) {
        if (cli_file_open(&R->csv, p.out) != 0) { cli_err("-o %s: cannot open %s for writing: %s", p.out, R->csv.tmp, strerror(errno)); return CLI_FAIL; }
        csv = R->csv.fp;
    }
    r = moduli_now(cp, A);
    if (r != LCE_OK) { cli_err("moduli: %s", lce_result_string(r)); return CLI_FAIL; }
    if (!all_finite(A, 81)) { cli_err("moduli are not finite (law %s, lambda_s %g, mu %g, bulk %g)", p.law, cp->ls, p.mu, p.bulk); return CLI_FAIL; }
    if (p.print_moduli) print_moduli(A);
    R->curve = (double *)malloc((size_t)(p.steps + 1) * sizeof(double));
    R->curve2 = (double *)malloc((size_t)(p.steps + 1) * sizeof(double));
    if (!R->curve || !R->curve2) { cli_err("out of memory"); return CLI_FAIL; }
    so.norm = p.norm;
    r = lce_stab_sweep(&thmin, &emin, R->curve, A, &so, &sst);
    if (r == LCE_OK) {
        so.norm = p.norm == LCE_STAB_NORM_PAPER ? LCE_STAB_NORM_IMPEDANCE : LCE_STAB_NORM_PAPER;
        r = lce_stab_sweep(&thmin2, &emin2, R->curve2, A, &so, &sst2);
        so.norm = p.norm;
    }
    if (r == LCE_OK) { /* the paper form's flags come from whichever sweep used it */
        lce_stab_sweep_stats_t *sp = p.norm == LCE_STAB_NORM_PAPER ? &sst : &sst2;
        ndeg = sp->degenerate; nnonell = sst.nonelliptic; nreg = sst.regularized;
    }
    if (r != LCE_OK) { cli_err("sweep: %s", lce_result_string(r)); return CLI_FAIL; }
    if (!all_finite(R->curve, p.steps + 1) || !(emin - emin == 0)) {
        cli_err("sweep: non-finite eigenvalues (law %s, lambda_s %g, f %g, mu %g, bulk %g)", p.law, cp->ls, cp->f, p.mu, p.bulk);
        return CLI_FAIL;
    }
    {
        const char *nn = p.norm == LCE_STAB_NORM_PAPER ? "paper" : "impedance";
        const char *nd = p.norm == LCE_STAB_NORM_PAPER
            ? "paper: Hessian of E = 1/2 int A du du over one wavelength at k = 1, each decaying mode's z-component = 1"
            : "impedance: eigenvalues of Z (t0 = Z U0) in units of mu; E/area = (k/4) U0^H Z U0";
        FILE *o[2];
        int fi;
        o[0] = stdout; o[1] = csv;
        for (fi = 0; fi < 2; fi++) {
            FILE *f = o[fi];
            if (!f) continue;
            if (p.moduli) fprintf(f, "# moduli: the Supplement's list %s%s\n", p.moduli,
                                  p.transpose ? ", transposed (A_ijkl := W^{ji,lk}, the Supplement's equations)" : " (F_ij reading)");
            else {
                fprintf(f, "# law %s, lambda_s %g, alpha %g, f %g, bulk %g, mu %g%s\n", p.law, p.lambda_s, p.alpha,
                        strcmp(p.law, "nh-spont") ? cp->f : 1.0, p.bulk, p.mu,
                        is_relaxed(&p) ? (p.exact ? ", exact seeded re-minimisation" : ", interpolated table") : "");
                fprintf(f, "# base state F0 = I + gamma z(x)z: gamma = %.9g, |P(F0) z| = %.2e (%d iterations)\n",
                        cp->gamma, cp->base_res, cp->base_iters);
                fprintf(f, "# moduli: central differences of PK1, h = %g%s: estimated error %.2e, asymmetry %.2e, %d zeroed%s\n",
                        p.h, p.richardson ? " (Richardson)" : "", cp->fd_err, cp->fd_asym, cp->nzeroed,
                        p.transpose ? ", then transposed A_ijkl := A_jilk" : "");
            }
            fprintf(f, "# normalisation: %s\n", nd);
            if (f == csv) fprintf(f, "theta_over_pi,min_eigenvalue_%s,min_eigenvalue_%s\n", nn,
                                  p.norm == LCE_STAB_NORM_PAPER ? "impedance" : "paper");
            else fprintf(f, "theta/pi  min_eigenvalue\n");
            for (s = 0; s <= p.steps; s++) {
                double th = s == p.steps ? 0.5 : 0.5 * s / p.steps;
                if (f == csv) fprintf(f, "%.6f,%.9g,%.9g\n", th, R->curve[s], R->curve2[s]);
                else fprintf(f, "%.4f  %.6f\n", th, R->curve[s]);
            }
            fprintf(f, "# most unstable (%s): theta/pi = %.5f, min eigenvalue = %.6g\n", nn, thmin / STAB_PI, emin);
            fprintf(f, "# most unstable (%s): theta/pi = %.5f, min eigenvalue = %.6g\n",
                    p.norm == LCE_STAB_NORM_PAPER ? "impedance" : "paper", thmin2 / STAB_PI, emin2);
            if (nnonell)
                fprintf(f, "# WARNING: strong ellipticity fails at %d of %d angles (real bulk waves: the bulk is unstable,\n"
                           "#          the half-space analysis does not apply there; no decaying solution counts as 0)\n",
                        nnonell, p.steps + 1);
            if (ndeg)
                fprintf(f, "# note: the paper normalisation is ill-posed at %d of %d angles (repeated roots or parallel\n"
                           "#       modes: its eigenvalue there is meaningless; the impedance is not affected)\n", ndeg, p.steps + 1);
            if (nreg)
                fprintf(f, "# note: singular pencil (a continuum of zero-energy fields) regularised at %d angles, see lce_stab_eval\n", nreg);
            fprintf(f, "# %s\n", nnonell ? "unstable (not strongly elliptic)" : emin < 0 ? "unstable" : "stable (no negative eigenvalue)");
        }
        if (csv && cli_file_commit(&R->csv) != 0) { cli_err("-o %s: write failed: %s", p.out, strerror(errno)); return CLI_FAIL; }
    }

    /* ---- SVG like Fig. 5(a) ---- */
    if (p.svg) {
        double vals[16];
        char labels[16][64];
        lce_svg_series_t ser[16];
        lce_svg_plot_t pl;
        int nv = 0, k;
        R->xs = (double *)malloc((size_t)(p.steps + 1) * sizeof(double));
        if (!R->xs) { cli_err("out of memory"); return CLI_FAIL; }
        for (s = 0; s <= p.steps; s++) R->xs[s] = 0.5 * s / p.steps;
        if (p.moduli) {
            nv = 2;
        } else if (p.svg_values) {
            int fam = strcmp(p.law, "nh-spont") ? 1 : 0;
            nv = cli_list(p.svg_values, vals, 16);
            if (nv < 1) USAGE_ERR("--svg-values '%s': expected a comma list of up to 16 numbers", p.svg_values);
            for (k = 0; k < nv; k++)
                if (fam ? !(vals[k] >= 0 && vals[k] <= 1) : !(vals[k] >= 1e-3 && vals[k] <= 1e3))
                    USAGE_ERR("--svg-values '%s': %s must be in %s", p.svg_values, fam ? "f" : "lambda_s", fam ? "[0, 1]" : "[1e-3, 1e3]");
        } else if (!strcmp(p.law, "nh-spont")) {
            vals[0] = 2; vals[1] = 2.25; vals[2] = 2.5; nv = 3;
        } else {
            vals[0] = 0.95; vals[1] = 0.963; vals[2] = 1.0; nv = 3;
        }
        for (k = 0; k < nv; k++) {
            double Ak[81], tk, ek;
            R->cv[k] = (double *)malloc((size_t)(p.steps + 1) * sizeof(double));
            if (!R->cv[k]) { cli_err("out of memory"); return CLI_FAIL; }
            if (p.moduli) {
                lce_stab_moduli_paper(Ak, k == 0 ? LCE_STAB_PAPER_FC : LCE_STAB_PAPER_LCE, 0, NULL);
                if (p.transpose) transpose_moduli(Ak);
                snprintf(labels[k], sizeof labels[k], "%s", k == 0 ? "f = 0.963 (SI list)" : "f = 1 (SI list)");
            } else {
                int fam = strcmp(p.law, "nh-spont") ? 1 : 0;
                ctx_t ck = *cp;
                ck.kind = fam;
                if (fam) ck.f = vals[k]; else ck.ls = vals[k];
                if (!p.quiet) fprintf(stderr, "lce-stab: svg curve %s = %g\n", fam ? "f" : "lambda_s", vals[k]);
                r = moduli_now(&ck, Ak);
                if (r != LCE_OK) { cli_err("moduli for the svg curve: %s", lce_result_string(r)); return CLI_FAIL; }
                snprintf(labels[k], sizeof labels[k], "%s = %g", fam ? "f" : "lambda_s", vals[k]);
            }
            r = lce_stab_sweep(&tk, &ek, R->cv[k], Ak, &so, NULL);
            if (r != LCE_OK) { cli_err("sweep for the svg: %s", lce_result_string(r)); return CLI_FAIL; }
            if (!all_finite(R->cv[k], p.steps + 1)) { cli_err("sweep for the svg curve %s: non-finite eigenvalues", labels[k]); return CLI_FAIL; }
            ser[k].x = R->xs; ser[k].y = R->cv[k]; ser[k].n = p.steps + 1; ser[k].label = labels[k];
            ser[k].color = NULL; ser[k].style = 0;
        }
        memset(&pl, 0, sizeof pl);
        pl.title = p.norm == LCE_STAB_NORM_PAPER ? "Minimal Hessian eigenvalue vs angle (paper normalisation)"
                                                 : "Minimal impedance eigenvalue vs angle (units of mu)";
        pl.xlabel = "theta / pi";
        pl.ylabel = "min eigenvalue";
        pl.series = ser; pl.nseries = nv;
        pl.y_zero_line = 1;
        errno = 0;
        r = lce_svg_plot_write(p.svg, &pl);
        if (r != LCE_OK) { cli_err("--svg %s: %s%s%s", p.svg, lce_result_string(r), errno ? ": " : "", errno ? strerror(errno) : ""); return CLI_FAIL; }
    }
    if (fflush(stdout) != 0 || ferror(stdout)) { cli_err("cannot write to stdout: %s", strerror(errno ? errno : EIO)); return CLI_FAIL; }
    (void)i;
    return CLI_OK;
}

int main(int argc, char **argv)
{
    params_t p = params_default();
    static res_t R;
    int rc, k;
    cli_prog = "lce-stab";
    rc = stab_main(&p, &R, argc, argv);
    cli_file_abort(&R.csv);
    free(R.curve); free(R.curve2); free(R.xs);
    for (k = 0; k < 16; k++) free(R.cv[k]);
    if (R.c.tab) lce_tab_free(R.c.tab);
    return rc;
}
