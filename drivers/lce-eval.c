/* lce-eval: evaluate an energy and its PK1 stress for deformation gradients read from stdin.

   lce-eval --law nh|nh-spont|ideal|ni|r1|r2 [--mu M] [--bulk B] [--lambda-s L] [--alpha A]
            [--f F] [--n0 x,y,z] [--table FILE] [--exact] [-q]

   Input: one F per line, 9 numbers row-major (F11 F12 F13 F21 ... F33); blank lines and lines
   starting with '#' are skipped. Output: one line per F, "W P11 P12 P13 P21 P22 P23 P31 P32 P33",
   followed by "n1 n2 n3" for laws with a director (ideal, ni), 17 significant digits.
   A mixture f W_LCE + (1-f) W_NH is --f F with an LCE law (ideal, ni, r1, r2).
   Without --bulk the law is evaluated as written (incompressible form, F taken as given); with
   --bulk B the near-incompressible wrapper W(F J^-1/3) + B/2 (J-1)^2 is applied.
   Constant offsets: W_NH here is mu/2 tr(F F^T) exactly; the paper's FEM form subtracts 3 mu/2,
   which changes no stress.
   Exit status: 0 done; 1 bad input (a malformed line, a non-finite number, det F <= 0, a NUL
   byte, a bad table; the line number is named and nothing is printed for it); 2 usage; 3 a
   non-finite result (the line is named) or a failed write. */
#define _POSIX_C_SOURCE 200809L /* sigaction (lce_cli.h) */
#ifndef LCE_LINKED /* make links one shared build of the implementation, build/lce.o */
#define LCE_IMPLEMENTATION
#endif
#include "lce.h"
#include "lce_cli.h"

#include <ctype.h>

static const struct { const char *name; lce_law_kind law; } laws[] = {
    {"nh", LCE_LAW_NH}, {"nh-spont", LCE_LAW_NH_SPONT}, {"ideal", LCE_LAW_IDEAL},
    {"ni", LCE_LAW_NI}, {"r1", LCE_LAW_R1}, {"r2", LCE_LAW_R2}, {NULL, LCE_LAW_NH}};

static void usage_short(FILE *o)
{
    fprintf(o, "usage: lce-eval --law nh|nh-spont|ideal|ni|r1|r2 [options] < F.txt   (-h: every option)\n");
}

static void usage(FILE *o)
{
    fprintf(o,
            "usage: lce-eval --law LAW [options] < F.txt\n"
            "  --law nh|nh-spont|ideal|ni|r1|r2   energy law (required); a mixture is --f F with ideal, ni, r1, r2\n"
            "  --mu M          shear modulus, in [1e-30, 1e30] (default 1)\n"
            "  --bulk B        bulk modulus of W(F J^-1/3) + B/2 (J-1)^2, in (0, 1e30] (default none: the law as written)\n"
            "  --lambda-s L    spontaneous elongation, in [1e-3, 1e3] (default 2; r1|r2: the table's)\n"
            "  --alpha A       non-ideality of W_NI, in [0, 1e3] (default 0.05; r1|r2: the table's)\n"
            "  --f F           nematic fraction f W_LCE + (1-f) W_NH, in [0, 1] (default 1)\n"
            "  --n0 x,y,z      imprinted director (default 1,0,0; normalised)\n"
            "  --table FILE    relaxation table for r1|r2 (from lce-relax)\n"
            "  --exact         r1|r2: re-minimise at each F seeded from the table (default: interpolate)\n"
            "  -q, --quiet     no notes on stderr (errors are always printed)\n"
            "  -h, --help      this help\n"
            "input: 9 numbers per line, row-major F; '#' comments and blank lines skipped\n"
            "output: W P11..P33 [n1 n2 n3], %%.17g\n"
            "exit status: 0 done, 1 bad input, 2 usage, 3 non-finite result or write error\n");
}

/* one line of stdin into buf (without the newline); 1 a line, 0 end of input, -1 too long,
   -2 a NUL byte */
static int read_line(char *buf, size_t n, int *eof)
{
    size_t k = 0;
    int c;
    for (;;) {
        c = getchar();
        if (c == EOF) { *eof = 1; break; }
        if (c == '\n') break;
        if (c == 0) {
            while ((c = getchar()) != EOF && c != '\n') {}
            return -2;
        }
        if (k + 1 >= n) return -1;
        buf[k++] = (char)c;
    }
    buf[k] = 0;
    return k > 0 || c == '\n' ? 1 : 0;
}

static int all_finite(const double *v, int n)
{
    int k;
    for (k = 0; k < n; k++) if (!(v[k] - v[k] == 0)) return 0;
    return 1;
}

static int eval_main(int argc, char **argv, lce_table_t **tab)
{
    lce_material_t m = lce_material_default(LCE_LAW_NH);
    const char *lawname = NULL, *table = NULL, *what = NULL;
    int exact = 0, quiet = 0, i, lineno = 0, status = CLI_OK, eof = 0;
    char line[4096];
    int gave_ls = 0, gave_alpha = 0, gave_f = 0, gave_n0 = 0;

    if (argc < 2) { usage_short(stderr); return CLI_USAGE; }
    for (i = 1; i < argc; i++) {
        const char *a = argv[i], *v;
        double x;
        if (cli_is(a, "--help", "-h")) { usage(stdout); return CLI_OK; }
        if (cli_is(a, "--exact", NULL)) { exact = 1; continue; }
        if (cli_is(a, "--quiet", "-q")) { quiet = 1; continue; }
        if (!cli_is(a, "--law", NULL) && !cli_is(a, "--table", NULL) && !cli_is(a, "--n0", NULL) &&
            !cli_is(a, "--mu", NULL) && !cli_is(a, "--bulk", NULL) && !cli_is(a, "--lambda-s", NULL) &&
            !cli_is(a, "--alpha", NULL) && !cli_is(a, "--f", NULL))
            return cli_unknown(a);
        if (!(v = cli_value(argc, argv, &i))) return CLI_USAGE;
        if (!strcmp(a, "--law")) lawname = v;
        else if (!strcmp(a, "--table")) table = v;
        else if (!strcmp(a, "--n0")) {
            double n3[3], nn;
            if (cli_list(v, n3, 3) != 3 || !((nn = lce_v3_norm(n3)) > 0) || !(nn - nn == 0)) {
                cli_err("--n0 '%s': expected three numbers x,y,z, not all zero", v);
                return CLI_USAGE;
            }
            m.n0[0] = n3[0] / nn; m.n0[1] = n3[1] / nn; m.n0[2] = n3[2] / nn;
            gave_n0 = 1;
        } else {
            int ok = cli_num(v, &x);
            const char *rng = "";
            if (!strcmp(a, "--mu")) { rng = "[1e-30, 1e30]"; ok = ok && x >= 1e-30 && x <= 1e30; m.mu = x; }
            else if (!strcmp(a, "--bulk")) { rng = "(0, 1e30]"; ok = ok && x > 0 && x <= 1e30; m.bulk = x; }
            else if (!strcmp(a, "--lambda-s")) { rng = "[1e-3, 1e3]"; ok = ok && x >= 1e-3 && x <= 1e3; m.lambda_s = x; gave_ls = 1; }
            else if (!strcmp(a, "--alpha")) { rng = "[0, 1e3]"; ok = ok && x >= 0 && x <= 1e3; m.alpha = x; gave_alpha = 1; }
            else { rng = "[0, 1]"; ok = ok && x >= 0 && x <= 1; m.f = x; gave_f = 1; }
            if (!ok) { cli_err("%s '%s': expected a number in %s", a, v, rng); return CLI_USAGE; }
        }
    }
    if (!lawname) { cli_err("--law is required"); usage_short(stderr); return CLI_USAGE; }
    for (i = 0; laws[i].name; i++) if (!strcmp(lawname, laws[i].name)) break;
    if (!laws[i].name) {
        if (!strcmp(lawname, "mix")) cli_err("--law mix was removed: a mixture is --law ni --f F (or ideal, r1, r2 with --f)");
        else cli_err("unknown law '%s' (nh, nh-spont, ideal, ni, r1, r2)", lawname);
        return CLI_USAGE;
    }
    m.law = laws[i].law;
    /* options the law does not read are errors, not silently ignored */
    if (gave_f && (m.law == LCE_LAW_NH || m.law == LCE_LAW_NH_SPONT)) { cli_err("--f: law %s has no nematic fraction (a mixture needs ideal, ni, r1 or r2)", lawname); return CLI_USAGE; }
    if (gave_ls && m.law == LCE_LAW_NH) { cli_err("--lambda-s: law nh has no spontaneous elongation"); return CLI_USAGE; }
    if (gave_alpha && m.law != LCE_LAW_NI && m.law != LCE_LAW_R1 && m.law != LCE_LAW_R2) { cli_err("--alpha: law %s has no non-ideality", lawname); return CLI_USAGE; }
    if (gave_n0 && (m.law == LCE_LAW_NH || m.law == LCE_LAW_IDEAL)) { cli_err("--n0: law %s has no imprinted director", lawname); return CLI_USAGE; }
    if (m.law == LCE_LAW_R1 || m.law == LCE_LAW_R2) {
        char err[512];
        lce_law_kind want = m.law;
        double ls = m.lambda_s, al = m.alpha;
        if (!table) { cli_err("--law %s needs --table FILE", lawname); return CLI_USAGE; }
        if (cli_tab_load(tab, table, err, sizeof err) != LCE_OK) { cli_err("--table %s", err); return CLI_INPUT; }
        if (lce_tab_material(&m, *tab, exact) != LCE_OK || m.law != want) {
            cli_err("--table %s: the table is not of order %s", table, lawname);
            return CLI_INPUT;
        }
        /* the table fixes lambda_s and alpha: a different value on the command line is an error */
        if ((gave_ls && fabs(ls - m.lambda_s) > 1e-12 * ls) || (gave_alpha && fabs(al - m.alpha) > 1e-12)) {
            cli_err("--table %s was built for lambda_s = %g, alpha = %g, not %g, %g", table, m.lambda_s, m.alpha,
                    gave_ls ? ls : m.lambda_s, gave_alpha ? al : m.alpha);
            return CLI_INPUT;
        }
    } else if (table || exact) {
        cli_err("--table/--exact apply to r1|r2 only");
        return CLI_USAGE;
    }
    if (lce_material_check(&m, &what) != LCE_OK) {
        cli_err("bad material parameter: %s", what ? what : "?");
        return CLI_USAGE;
    }

    while (!eof) {
        double F[9], W, P[9], n[3];
        char *p = line, *end;
        int k = 0, bad = 0, got;
        lce_result r;
        lineno++;
        got = read_line(line, sizeof line, &eof);
        if (got == 0) break;
        if (got == -1) { cli_err("stdin:%d: line longer than %d characters", lineno, (int)sizeof line - 2); status = CLI_INPUT; break; }
        if (got == -2) { cli_err("stdin:%d: NUL byte (the input is not text)", lineno); status = CLI_INPUT; break; }
        while (isspace((unsigned char)*p)) p++;
        if (*p == '\0' || *p == '#') continue;
        while (*p && k <= 9) {
            double x;
            errno = 0;
            x = strtod(p, &end);
            if (end == p || errno == ERANGE) { bad = 1 + (end != p); break; }
            if (k < 9) F[k] = x;
            k++;
            p = end;
            while (isspace((unsigned char)*p) || *p == ',') p++;
        }
        if (bad == 2) {
            cli_err("stdin:%d: number %d is outside the double range", lineno, k + 1);
            status = CLI_INPUT;
            break;
        }
        if (bad || k != 9) {
            cli_err("stdin:%d: expected 9 numbers (row-major F), got %s", lineno,
                    bad ? "a non-number" : (k > 9 ? "more" : "fewer"));
            status = CLI_INPUT;
            break;
        }
        if (!lce_m3_isfinite(F)) {
            cli_err("stdin:%d: non-finite number in F", lineno);
            status = CLI_INPUT;
            break;
        }
        if (!(lce_m3_det(F) > 0)) {
            cli_err("stdin:%d: det F = %.17g <= 0 (inverted or singular F)", lineno, lce_m3_det(F));
            status = CLI_INPUT;
            break;
        }
        r = lce_law_pk1(&m, F, &W, P, n);
        if (r != LCE_OK) {
            cli_err("stdin:%d: %s", lineno, lce_result_string(r));
            status = r == LCE_ERR_NAN ? CLI_FAIL : CLI_INPUT;
            break;
        }
        if (!(W - W == 0) || !all_finite(P, 9) || (lce_law_has_director(&m) && !all_finite(n, 3))) {
            cli_err("stdin:%d: the energy or the stress is not finite (F's entries or the parameters are too large "
                    "for double precision)", lineno);
            status = CLI_FAIL;
            break;
        }
        printf("%.17g", W);
        for (k = 0; k < 9; k++) printf(" %.17g", P[k]);
        if (lce_law_has_director(&m)) printf(" %.17g %.17g %.17g", n[0], n[1], n[2]);
        printf("\n");
    }
    if (ferror(stdin)) { cli_err("stdin: read error: %s", strerror(errno)); status = CLI_INPUT; }
    if (fflush(stdout) != 0 || ferror(stdout)) {
        cli_err("cannot write the results to stdout: %s", strerror(errno ? errno : EIO));
        status = CLI_FAIL;
    }
    if (*tab && !quiet) {
        long oor = lce_tab_out_of_range(*tab);
        if (oor > 0)
            fprintf(stderr, "lce-eval: note: %ld evaluation(s) fell outside the table (see lce.h, section 7, "
                    "out-of-range policy)\n", oor);
    }
    return status;
}

int main(int argc, char **argv)
{
    lce_table_t *tab = NULL;
    int rc;
    cli_prog = "lce-eval";
    rc = eval_main(argc, argv, &tab);
    if (tab) lce_tab_free(tab);
    return rc;
}
