/* lce-stab: linear (Biot-type) stability of a clamped-free LCE half-space, SI "Linear stability".

   lce-stab --law nh-spont|ni|r2|mix [--lambda-s L] [--alpha A] [--f F] [--bulk B] [--table FILE]
            [--moduli paper-lce|paper-fc] [--norm impedance|paper] [--theta-steps N]
            [--find lambda-s|f] [-o out.csv] [--svg plot.svg]          (-h: every option)

   For each wavevector angle theta in [0, pi/2] (from the director n0 = x) it prints
   "theta/pi  min_eigenvalue": the smallest eigenvalue of the energy of the decaying half-space
   solutions about the base state F0 = I + gamma z(x)z (P(F0) z = 0), with the incremental moduli
   from central differences of the PK1 stress. Negative = unstable. The header names the
   normalisation (impedance: invariant, units of mu; paper: the Supplement's z-normalised modes).
   --find bisects for the threshold (lambda_s or f) at which the most unstable angle first goes
   unstable and prints the threshold and that angle. --svg draws the curves like Fig. 5(a).
   r2 and mix (f W_R2 + (1-f) W_NH) need a relaxation table (lce-relax); the moduli come from the
   exactly re-minimised stress (lce_tab_exact), every finite-difference point seeded from the base
   state's microstructure so all of them follow one minimisation branch. */
#define LCE_IMPLEMENTATION
#include "lce.h"

#include <errno.h>

typedef struct params {
    const char *law;      /* nh-spont | ni | r2 | mix */
    double lambda_s, alpha, f, bulk, mu;
    int f_given, ls_given;
    const char *table;
    int exact;            /* r2/mix: 1 exact seeded re-minimisation (default), 0 interpolated table */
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
    p.lambda_s = 2.0; p.alpha = 0.05; p.f = 1.0; p.bulk = 100.0; p.mu = 1.0;
    p.exact = 1;
    p.norm = LCE_STAB_NORM_IMPEDANCE;
    p.steps = 50;
    p.h = 1e-4;
    p.ptol = 1e-6;
    return p;
}

static void usage(FILE *o)
{
    fprintf(o,
        "usage: lce-stab [options]\n"
        "  --law nh-spont|ni|r2|mix  energy (default nh-spont): nh-spont W_NH(F Ls^-1(x)); ni W_NI (S9);\n"
        "                            r2 relaxed W_R2 (table); mix f W_R2 + (1-f) W_NH (table)\n"
        "  --lambda-s L      spontaneous elongation (default 2; r2/mix: the table's)\n"
        "  --alpha A         non-ideality of W_NI (default 0.05; r2/mix: the table's)\n"
        "  --f F             nematic fraction f W_LCE + (1-f) W_NH (default 1; mix: 0.95)\n"
        "  --bulk B          bulk modulus of W(F J^-1/3) + B/2 (J-1)^2 (default 100, units of mu)\n"
        "  --mu M            shear modulus (default 1)\n"
        "  --table FILE      relaxation table for r2/mix (lce-relax output; required for them)\n"
        "  --exact 0|1       r2/mix: 1 = exact seeded re-minimisation at every FD point (default),\n"
        "                    0 = interpolated table stress\n"
        "  --moduli paper-lce|paper-fc  use the Supplement's listed moduli (pure LCE, or f_c = 0.963)\n"
        "                    instead of a law (no base state or FD needed)\n"
        "  --transpose 0|1   1: use A_ijkl := A_jilk, the reading the Supplement's equations EL(1-3)\n"
        "                    imply (Lambda_rc = delta + du_c/dX_r); default 0 (F_ij = delta + du_i/dX_j)\n"
        "  --norm impedance|paper  normalisation of the eigenvalue (default impedance)\n"
        "  --theta-steps N   theta grid 0..pi/2 in N intervals (default 50)\n"
        "  --h H             finite-difference step on F (default 1e-4)\n"
        "  --richardson 0|1  Richardson-extrapolated moduli (default 0)\n"
        "  --zero-tol Z      set moduli |A| <= Z to zero (default 0 = off)\n"
        "  --find lambda-s|f threshold search (nh-spont/ni: lambda-s; ni/r2/mix: f)\n"
        "  --find-range A,B  bracket (default lambda-s: 1.5,3; f: 0.9,1)\n"
        "  --ptol P          threshold tolerance (default 1e-6)\n"
        "  -o FILE           write the sweep as CSV\n"
        "  --svg FILE        plot min eigenvalue vs theta/pi like Fig. 5(a)\n"
        "  --svg-values LIST curves for several f (r2/mix/ni, default 0.95,0.963,1) or lambda_s\n"
        "                    (nh-spont, default 2,2.25,2.5); with --moduli both paper lists\n"
        "  --print-moduli    list the non-zero A_ijkl = d2W/dF_ij dF_kl (ij <= kl) and the\n"
        "                    Supplement's name W^{pattern} of each, before the sweep\n"
        "  --quiet           no progress on stderr\n"
        "  -h, --help        this help\n");
}

static int parse_double(const char *s, double *v)
{
    char *end;
    errno = 0;
    *v = strtod(s, &end);
    return end != s && *end == '\0' && errno == 0 && *v - *v == 0.0;
}
static int parse_int(const char *s, int *v)
{
    char *end;
    long x;
    errno = 0;
    x = strtol(s, &end, 10);
    if (end == s || *end != '\0' || errno != 0 || x < -1000000000L || x > 1000000000L) return 0;
    *v = (int)x;
    return 1;
}
static int parse_list(const char *s, double *v, int nmax)
{
    int n = 0;
    char buf[512], *tok;
    if (strlen(s) >= sizeof buf) return -1;
    strcpy(buf, s);
    for (tok = strtok(buf, ","); tok; tok = strtok(NULL, ",")) {
        if (n >= nmax || !parse_double(tok, &v[n])) return -1;
        n++;
    }
    return n;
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

static int is_relaxed(const params_t *p) { return !strcmp(p->law, "r2") || !strcmp(p->law, "mix"); }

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

static void die(const char *msg, const char *arg)
{
    fprintf(stderr, "lce-stab: %s%s%s\n", msg, arg ? ": " : "", arg ? arg : "");
    exit(2);
}

int main(int argc, char **argv)
{
    params_t p = params_default();
    ctx_t c;
    int i, s;
    double A[81], *curve = NULL, *curve2 = NULL, thmin, emin, thmin2, emin2;
    lce_stab_sweep_stats_t sst, sst2;
    int ndeg = 0, nnonell = 0, nreg = 0;
    lce_stab_sweep_options_t so = lce_stab_sweep_options_default();
    lce_result r;
    FILE *csv = NULL;
    char err[256];

    for (i = 1; i < argc; i++) {
        const char *a = argv[i], *v = (i + 1 < argc) ? argv[i + 1] : NULL;
        double x;
        int n;
        if (!strcmp(a, "-h") || !strcmp(a, "--help")) { usage(stdout); return 0; }
        if (!strcmp(a, "--quiet")) { p.quiet = 1; continue; }
        if (!strcmp(a, "--print-moduli")) { p.print_moduli = 1; continue; }
        if (!v) { fprintf(stderr, "lce-stab: option %s needs a value (see -h)\n", a); return 2; }
        i++;
        if (!strcmp(a, "--law")) {
            if (strcmp(v, "nh-spont") && strcmp(v, "ni") && strcmp(v, "r2") && strcmp(v, "mix"))
                die("--law must be nh-spont, ni, r2 or mix, not", v);
            p.law = v;
        } else if (!strcmp(a, "--lambda-s")) {
            if (!parse_double(v, &p.lambda_s) || !(p.lambda_s > 0)) die("--lambda-s needs a number > 0, not", v);
            p.ls_given = 1;
        } else if (!strcmp(a, "--alpha")) {
            if (!parse_double(v, &p.alpha) || p.alpha < 0) die("--alpha needs a number >= 0, not", v);
        } else if (!strcmp(a, "--f")) {
            if (!parse_double(v, &p.f) || p.f < 0 || p.f > 1) die("--f needs a number in [0,1], not", v);
            p.f_given = 1;
        } else if (!strcmp(a, "--bulk")) {
            if (!parse_double(v, &p.bulk) || !(p.bulk > 0)) die("--bulk needs a number > 0, not", v);
        } else if (!strcmp(a, "--mu")) {
            if (!parse_double(v, &p.mu) || !(p.mu > 0)) die("--mu needs a number > 0, not", v);
        } else if (!strcmp(a, "--table")) {
            p.table = v;
        } else if (!strcmp(a, "--exact")) {
            if (!parse_int(v, &p.exact) || (p.exact != 0 && p.exact != 1)) die("--exact needs 0 or 1, not", v);
        } else if (!strcmp(a, "--moduli")) {
            if (strcmp(v, "paper-lce") && strcmp(v, "paper-fc")) die("--moduli must be paper-lce or paper-fc, not", v);
            p.moduli = v;
        } else if (!strcmp(a, "--transpose")) {
            if (!parse_int(v, &p.transpose) || (p.transpose != 0 && p.transpose != 1)) die("--transpose needs 0 or 1, not", v);
        } else if (!strcmp(a, "--norm")) {
            if (!strcmp(v, "impedance")) p.norm = LCE_STAB_NORM_IMPEDANCE;
            else if (!strcmp(v, "paper")) p.norm = LCE_STAB_NORM_PAPER;
            else die("--norm must be impedance or paper, not", v);
        } else if (!strcmp(a, "--theta-steps")) {
            if (!parse_int(v, &p.steps) || p.steps < 1 || p.steps > 1000000) die("--theta-steps needs an integer >= 1, not", v);
        } else if (!strcmp(a, "--h")) {
            if (!parse_double(v, &p.h) || !(p.h > 0) || p.h > 0.1) die("--h needs a number in (0, 0.1], not", v);
        } else if (!strcmp(a, "--richardson")) {
            if (!parse_int(v, &p.richardson) || (p.richardson != 0 && p.richardson != 1)) die("--richardson needs 0 or 1, not", v);
        } else if (!strcmp(a, "--zero-tol")) {
            if (!parse_double(v, &p.zero_tol) || p.zero_tol < 0) die("--zero-tol needs a number >= 0, not", v);
        } else if (!strcmp(a, "--find")) {
            if (strcmp(v, "lambda-s") && strcmp(v, "f")) die("--find must be lambda-s or f, not", v);
            p.find = v;
        } else if (!strcmp(a, "--find-range")) {
            double ab[2];
            if (parse_list(v, ab, 2) != 2 || ab[0] == ab[1]) die("--find-range needs A,B with A != B, not", v);
            p.find_a = ab[0]; p.find_b = ab[1]; p.range_given = 1;
        } else if (!strcmp(a, "--ptol")) {
            if (!parse_double(v, &p.ptol) || !(p.ptol > 0)) die("--ptol needs a number > 0, not", v);
        } else if (!strcmp(a, "-o")) {
            p.out = v;
        } else if (!strcmp(a, "--svg")) {
            p.svg = v;
        } else if (!strcmp(a, "--svg-values")) {
            p.svg_values = v;
        } else {
            fprintf(stderr, "lce-stab: unknown option %s (see -h)\n", a);
            return 2;
        }
        (void)x; (void)n;
    }
    if (!strcmp(p.law, "mix") && !p.f_given) p.f = 0.95;
    if (p.moduli && p.find) die("--find needs a law, not --moduli", p.moduli);
    if (p.find && !strcmp(p.find, "lambda-s") && is_relaxed(&p))
        die("--find lambda-s needs an analytic law (nh-spont or ni): a table has one lambda_s", NULL);
    if (p.find && !strcmp(p.find, "f") && !strcmp(p.law, "nh-spont"))
        die("--find f needs ni, r2 or mix (nh-spont has no nematic fraction)", NULL);

    memset(&c, 0, sizeof c);
    c.p = &p; c.ls = p.lambda_s; c.f = p.f;
    c.kind = ((p.find && !strcmp(p.find, "f")) || is_relaxed(&p)) ? 1 : 0; /* 0 lambda_s, 1 f */
    if (!p.moduli && is_relaxed(&p)) {
        lce_tab_info_t ti;
        if (!p.table) die("--law r2/mix needs --table FILE (a relaxation table from lce-relax)", NULL);
        r = lce_tab_load(&c.tab, p.table, err, sizeof err);
        if (r != LCE_OK) {
            if (err[0]) fprintf(stderr, "lce-stab: --table: %s\n", err);
            else fprintf(stderr, "lce-stab: --table %s: %s\n", p.table, lce_result_string(r));
            return 1;
        }
        lce_tab_get_info(c.tab, &ti);
        if (ti.order != 2) { fprintf(stderr, "lce-stab: %s: an order-%d table; r2/mix need order 2\n", p.table, ti.order); return 1; }
        if (p.ls_given && fabs(p.lambda_s - ti.lambda_s) > 1e-12)
            { fprintf(stderr, "lce-stab: --lambda-s %g does not match the table's %g\n", p.lambda_s, ti.lambda_s); return 2; }
        p.lambda_s = ti.lambda_s; p.alpha = ti.alpha; c.ls = ti.lambda_s;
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
        if (!p.quiet) fprintf(stderr, "lce-stab: threshold search for %s in [%g, %g]\n", p.find, a0, b0);
        r = lce_stab_find(&pc, &thc, moduli_at, &c, a0, b0, p.ptol, &so, &fst);
        if (r == LCE_ERR_ARGS) {
            fprintf(stderr, "lce-stab: no sign change of the min eigenvalue in [%g, %g] (%g, %g)\n", a0, b0, fst.g_lo, fst.g_hi);
            return 1;
        }
        if (r != LCE_OK) { fprintf(stderr, "lce-stab: threshold search failed: %s\n", lce_result_string(r)); return 1; }
        if (!strcmp(p.find, "f"))
            printf("# law %s, lambda_s %g, alpha %g, bulk %g, mu %g, FD step %g\n", p.law, p.lambda_s, p.alpha,
                   p.bulk, p.mu, p.h);
        else
            printf("# law %s, alpha %g, f %g, bulk %g, mu %g, FD step %g\n", p.law, p.alpha,
                   strcmp(p.law, "nh-spont") ? p.f : 1.0, p.bulk, p.mu, p.h);
        printf("# threshold search: %d sweeps, final bracket %.2e (min eigenvalue %.3e .. %.3e, impedance norm)\n",
               fst.iterations, fst.bracket, fst.g_lo, fst.g_hi);
        printf("threshold %s = %.7f  critical theta/pi = %.5f\n", p.find, pc, thc / LCE__PI);
        /* both normalisations of the most unstable angle just above the threshold */
        if (!strcmp(p.find, "lambda-s")) printf("# (lambda_z/lambda_x at threshold: lambda_s^1.5 = %.5f)\n", pow(pc, 1.5));
        lce_tab_free(c.tab);
        return 0;
    }

    /* ---- sweep ---- */
    if (p.out) {
        csv = fopen(p.out, "w");
        if (!csv) { fprintf(stderr, "lce-stab: -o %s: cannot open for writing: %s\n", p.out, strerror(errno)); return 1; }
    }
    r = moduli_now(&c, A);
    if (r != LCE_OK) { fprintf(stderr, "lce-stab: moduli: %s\n", lce_result_string(r)); lce_tab_free(c.tab); return 1; }
    if (p.print_moduli) print_moduli(A);
    curve = (double *)malloc((size_t)(p.steps + 1) * sizeof(double));
    curve2 = (double *)malloc((size_t)(p.steps + 1) * sizeof(double));
    if (!curve || !curve2) { fprintf(stderr, "lce-stab: out of memory\n"); return 1; }
    so.norm = p.norm;
    r = lce_stab_sweep(&thmin, &emin, curve, A, &so, &sst);
    if (r == LCE_OK) {
        so.norm = p.norm == LCE_STAB_NORM_PAPER ? LCE_STAB_NORM_IMPEDANCE : LCE_STAB_NORM_PAPER;
        r = lce_stab_sweep(&thmin2, &emin2, curve2, A, &so, &sst2);
        so.norm = p.norm;
    }
    if (r == LCE_OK) { /* the paper form's flags come from whichever sweep used it */
        lce_stab_sweep_stats_t *sp = p.norm == LCE_STAB_NORM_PAPER ? &sst : &sst2;
        ndeg = sp->degenerate; nnonell = sst.nonelliptic; nreg = sst.regularized;
    }
    if (r != LCE_OK) { fprintf(stderr, "lce-stab: sweep: %s\n", lce_result_string(r)); return 1; }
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
                        strcmp(p.law, "nh-spont") ? c.f : 1.0, p.bulk, p.mu,
                        is_relaxed(&p) ? (p.exact ? ", exact seeded re-minimisation" : ", interpolated table") : "");
                fprintf(f, "# base state F0 = I + gamma z(x)z: gamma = %.9g, |P(F0) z| = %.2e (%d iterations)\n",
                        c.gamma, c.base_res, c.base_iters);
                fprintf(f, "# moduli: central differences of PK1, h = %g%s: estimated error %.2e, asymmetry %.2e, %d zeroed%s\n",
                        p.h, p.richardson ? " (Richardson)" : "", c.fd_err, c.fd_asym, c.nzeroed,
                        p.transpose ? ", then transposed A_ijkl := A_jilk" : "");
            }
            fprintf(f, "# normalisation: %s\n", nd);
            if (f == csv) fprintf(f, "theta_over_pi,min_eigenvalue_%s,min_eigenvalue_%s\n", nn,
                                  p.norm == LCE_STAB_NORM_PAPER ? "impedance" : "paper");
            else fprintf(f, "theta/pi  min_eigenvalue\n");
            for (s = 0; s <= p.steps; s++) {
                double th = s == p.steps ? 0.5 : 0.5 * s / p.steps;
                if (f == csv) fprintf(f, "%.6f,%.9g,%.9g\n", th, curve[s], curve2[s]);
                else fprintf(f, "%.4f  %.6f\n", th, curve[s]);
            }
            fprintf(f, "# most unstable (%s): theta/pi = %.5f, min eigenvalue = %.6g\n", nn, thmin / LCE__PI, emin);
            fprintf(f, "# most unstable (%s): theta/pi = %.5f, min eigenvalue = %.6g\n",
                    p.norm == LCE_STAB_NORM_PAPER ? "impedance" : "paper", thmin2 / LCE__PI, emin2);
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
        if (csv) fclose(csv);
    }

    /* ---- SVG like Fig. 5(a) ---- */
    if (p.svg) {
        double vals[16], *cv[16], *xs;
        char labels[16][64];
        lce_svg_series_t ser[16];
        lce_svg_plot_t pl;
        int nv = 0, k;
        xs = (double *)malloc((size_t)(p.steps + 1) * sizeof(double));
        for (s = 0; s <= p.steps; s++) xs[s] = 0.5 * s / p.steps;
        if (p.moduli) {
            nv = 2;
        } else if (p.svg_values) {
            nv = parse_list(p.svg_values, vals, 16);
            if (nv < 1) die("--svg-values needs a comma list of up to 16 numbers, not", p.svg_values);
        } else if (!strcmp(p.law, "nh-spont")) {
            vals[0] = 2; vals[1] = 2.25; vals[2] = 2.5; nv = 3;
        } else {
            vals[0] = 0.95; vals[1] = 0.963; vals[2] = 1.0; nv = 3;
        }
        for (k = 0; k < nv; k++) {
            double Ak[81], tk, ek;
            cv[k] = (double *)malloc((size_t)(p.steps + 1) * sizeof(double));
            if (p.moduli) {
                lce_stab_moduli_paper(Ak, k == 0 ? LCE_STAB_PAPER_FC : LCE_STAB_PAPER_LCE, 0, NULL);
                if (p.transpose) transpose_moduli(Ak);
                snprintf(labels[k], sizeof labels[k], "%s", k == 0 ? "f = 0.963 (SI list)" : "f = 1 (SI list)");
            } else {
                int fam = strcmp(p.law, "nh-spont") ? 1 : 0;
                ctx_t ck = c;
                ck.kind = fam;
                if (fam) { if (vals[k] < 0 || vals[k] > 1) die("--svg-values: f must be in [0,1]", p.svg_values); ck.f = vals[k]; }
                else { if (!(vals[k] > 0)) die("--svg-values: lambda_s must be > 0", p.svg_values); ck.ls = vals[k]; }
                if (!p.quiet) fprintf(stderr, "lce-stab: svg curve %s = %g\n", fam ? "f" : "lambda_s", vals[k]);
                r = moduli_now(&ck, Ak);
                if (r != LCE_OK) { fprintf(stderr, "lce-stab: moduli for the svg curve: %s\n", lce_result_string(r)); return 1; }
                snprintf(labels[k], sizeof labels[k], "%s = %g", fam ? "f" : "lambda_s", vals[k]);
            }
            r = lce_stab_sweep(&tk, &ek, cv[k], Ak, &so, NULL);
            if (r != LCE_OK) { fprintf(stderr, "lce-stab: sweep for the svg: %s\n", lce_result_string(r)); return 1; }
            ser[k].x = xs; ser[k].y = cv[k]; ser[k].n = p.steps + 1; ser[k].label = labels[k];
            ser[k].color = NULL; ser[k].style = 0;
        }
        memset(&pl, 0, sizeof pl);
        pl.title = p.norm == LCE_STAB_NORM_PAPER ? "Minimal Hessian eigenvalue vs angle (paper normalisation)"
                                                 : "Minimal impedance eigenvalue vs angle (units of mu)";
        pl.xlabel = "theta / pi";
        pl.ylabel = "min eigenvalue";
        pl.series = ser; pl.nseries = nv;
        pl.y_zero_line = 1;
        r = lce_svg_plot_write(p.svg, &pl);
        if (r != LCE_OK) { fprintf(stderr, "lce-stab: %s: %s\n", p.svg, lce_result_string(r)); return 1; }
        for (k = 0; k < nv; k++) free(cv[k]);
        free(xs);
    }
    free(curve); free(curve2);
    lce_tab_free(c.tab);
    return 0;
}
