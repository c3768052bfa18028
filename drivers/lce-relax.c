/* lce-relax: build a table of the microstructurally relaxed non-ideal LCE energy (W_R1 or W_R2)
   over the four invariants (t, L3, theta, phi), with a progress bar, checkpoint/resume, grid
   slicing for job arrays (--part k/N, --merge) and a header dump (--info).

     lce-relax --lambda-s 2 --alpha 0.05 -o data/r2_ls2_a0.05.lcet
     lce-relax --order 1 --grid 5,11,5,5 -o small_r1.lcet
     lce-relax --part 0/4 -o p0.lcet ; ... ; lce-relax --merge -o full.lcet p0.lcet p1.lcet ...
     lce-relax --info full.lcet

   A build writes OUT.ckpt as it goes (one checksummed record per finished grid point, flushed);
   rerunning the same command resumes from it, so killing the build loses at most the points
   that were in flight. The checkpoint is removed after the table is written.
   Exit status: 0 done, 1 bad input (a table or checkpoint that cannot be used), 2 usage,
   3 a failed build or write, 130 interrupted (rerun the same command to resume). */
#define _POSIX_C_SOURCE 200809L /* sigaction (lce_cli.h) */
#ifndef LCE_LINKED /* make links one shared build of the implementation, build/lce.o */
#define LCE_IMPLEMENTATION
#endif
#include "lce.h"
#include "lce_cli.h"
#include <time.h>
#ifdef _OPENMP
#include <omp.h>
#endif

typedef struct params {
    lce_tab_options_t o;
    const char *out;
    const char *info;
    const char *seed_table;
    int merge;
    int quiet;
    int checkpoint;
} params;

static volatile int g_interrupt = 0;

static double now_s(void)
{
#ifdef _OPENMP
    return omp_get_wtime();
#else
    return (double)clock() / CLOCKS_PER_SEC;
#endif
}

static void usage_short(FILE *f)
{
    fprintf(f, "usage: lce-relax [options] -o TABLE.lcet | --merge -o TABLE.lcet PART... | --info TABLE.lcet   (-h: every option)\n");
}

static void usage(FILE *f)
{
    lce_tab_options_t d = lce_tab_options_default();
    fprintf(f,
        "usage: lce-relax [options] -o TABLE.lcet\n"
        "       lce-relax --merge [--sweeps N] [--cg-iter N] [-t N] [-q] -o TABLE.lcet PART1.lcet ...\n"
        "       lce-relax --info TABLE.lcet\n"
        "Builds the relaxed energy table W_R1 (--order 1) or W_R2 (--order 2) of W_NI.\n"
        "  --lambda-s X      spontaneous elongation, in [1e-3, 1e3] (default %g)\n"
        "  --alpha X         non-ideality, in [0, 1e3] (default %g)\n"
        "  --mu X            shear modulus of the table, in [1e-30, 1e30] (default %g; tables scale with mu)\n"
        "  --order 1|2       rank-1 or rank-2 relaxation (default %d)\n"
        "  --grid A,B,C,D    grid over (t, L3, theta, phi), each in [2, 1000] (default %d,%d,%d,%d)\n"
        "  --l3-max X        largest stretch L3, in (1, 1e3] (default %g)\n"
        "  --method M        fast (multi-start CG + propagation) or paper (SI pipeline) (default fast)\n"
        "  --starts N        fast: random 15-parameter CG starts per point, in [0, 1e6] (default %d)\n"
        "  --starts1 N       fast: random 5-parameter starts per point, in [0, 1e6] (default %d)\n"
        "  --paper-starts N  paper: CG starts besides the SA result, in [0, 1e6] (default %d)\n"
        "  --sa-evals N      paper: simulated-annealing evaluations per point, in [1, 1e9] (default %d)\n"
        "  --cg-iter N       CG iterations per start, in [1, 1e7] (default %d)\n"
        "  --s-max X         largest shear amplitude of random starts, in (0, 1e3] (default %g)\n"
        "  --sweeps N        maximum propagation sweeps, in [0, 1e6], 0 = none (default %d)\n"
        "  --seed S          random seed, an unsigned 64-bit integer (default %llu)\n"
        "  -t, --threads N   OpenMP threads, in [0, 1024], 0 = all (default 0)\n"
        "  --seed-table FILE order 2: an order-1 table on the same grid whose microstructure seeds the\n"
        "                    rank-2 search at each point (then W_R2 <= that W_R1 everywhere) (default none)\n"
        "  --part k/N        fast: compute only slice k of N (stage 1, no propagation); join with --merge\n"
        "  --merge           join the PART files given after the options, propagate, write -o\n"
        "  --checkpoint, --no-checkpoint  write/resume OUT.ckpt (default: on; fast builds only)\n"
        "  --info FILE       print a table's header and summary\n"
        "  -o FILE           output table (required for builds)\n"
        "  -q, --quiet       no progress bar\n"
        "  -h, --help        this help\n"
        "exit status: 0 done, 1 bad input, 2 usage, 3 failed build or write, 130 interrupted\n",
        d.lambda_s, d.alpha, d.mu, d.order, d.n[0], d.n[1], d.n[2], d.n[3], d.l3_max, d.starts,
        d.starts1, d.paper_starts, d.sa_evals, d.cg_max_iter, d.s_max, d.max_sweeps,
        (unsigned long long)d.seed);
}

/* ---- progress bar ---------------------------------------------------------------------- */
typedef struct prog {
    double t0, tstage, last;
    int stage, quiet;
    FILE *ckpt;
    long written;
} prog;

static int progress_cb(void *user, int stage, long done, long total)
{
    prog *p = (prog *)user;
    double t = now_s();
    if (stage != p->stage) { p->stage = stage; p->tstage = t; }
    if (!p->quiet && (t - p->last > 0.5 || done == total)) {
        double el = t - p->tstage, eta = done > 0 ? el * (total - done) / done : 0;
        int w = 30, k, fill = total > 0 ? (int)(w * (double)done / total) : w;
        char bar[64];
        for (k = 0; k < w; k++) bar[k] = k < fill ? '#' : '.';
        bar[w] = 0;
        fprintf(stderr, "\r%s [%s] %ld/%ld  %.0f s elapsed, ~%.0f s left   ",
                stage == 1 ? "minimise " : "propagate", bar, done, total, t - p->t0, eta);
        if (done == total) fputc('\n', stderr);
        fflush(stderr);
        p->last = t;
    }
    return g_interrupt ? 1 : 0;
}

/* ---- checkpoint records ------------------------------------------------------------------ */
#define CK_MAGIC 0x4C43504Bu /* "KPCL" */
typedef struct ck_rec {
    uint32_t magic, stage;
    int64_t index;
    double W, P[9], l[15];
    int32_t order;
    uint32_t improved;
    uint64_t sum;
} ck_rec;

static uint64_t fnv(const void *d, size_t n) { return lce_fnv1a(LCE_FNV1A_INIT, d, n); }

typedef struct ck_hdr {
    char magic[8];
    int32_t order, n[4], method, part_k, part_n;
    double mu, ls, alpha, l3max;
    uint64_t seed;
    uint64_t sum;
} ck_hdr;

static void ck_hdr_fill(ck_hdr *h, const lce_tab_options_t *o)
{
    memset(h, 0, sizeof *h);
    memcpy(h->magic, "LCECKPT1", 8);
    h->order = o->order;
    memcpy(h->n, o->n, sizeof h->n);
    h->method = o->method; h->part_k = o->part_k; h->part_n = o->part_n;
    h->mu = o->mu; h->ls = o->lambda_s; h->alpha = o->alpha; h->l3max = o->l3_max; h->seed = o->seed;
    h->sum = fnv(h, offsetof(ck_hdr, sum));
}

static void point_cb(void *user, const lce_table_t *t, long index, int stage)
{
    prog *p = (prog *)user;
    lce_tab_point_t pt;
    ck_rec r;
    if (!p->ckpt) return;
    lce_tab_get_point(t, index, &pt);
    memset(&r, 0, sizeof r);
    r.magic = CK_MAGIC;
    r.stage = (uint32_t)stage;
    r.index = index;
    r.W = pt.W;
    memcpy(r.P, pt.P, sizeof r.P);
    memcpy(r.l, pt.l, sizeof r.l);
    r.order = pt.order;
    r.improved = pt.improved;
    r.sum = fnv(&r, offsetof(ck_rec, sum));
    if (fwrite(&r, sizeof r, 1, p->ckpt) == 1) p->written++;
    fflush(p->ckpt);
}

/* replay OUT.ckpt into t; returns the number of records applied, -1 on mismatch */
static long ck_replay(const char *path, lce_table_t *t, const lce_tab_options_t *o)
{
    FILE *f = fopen(path, "rb");
    ck_hdr h, want;
    ck_rec r;
    long n = 0;
    if (!f) return 0;
    ck_hdr_fill(&want, o);
    if (fread(&h, sizeof h, 1, f) != 1 || memcmp(&h, &want, sizeof h) != 0) {
        fclose(f);
        return -1;
    }
    while (fread(&r, sizeof r, 1, f) == 1) {
        lce_tab_point_t pt;
        if (r.magic != CK_MAGIC || r.sum != fnv(&r, offsetof(ck_rec, sum))) break; /* torn record */
        pt.W = r.W;
        memcpy(pt.P, r.P, sizeof pt.P);
        memcpy(pt.l, r.l, sizeof pt.l);
        pt.order = r.order;
        pt.stage = (int)r.stage;
        pt.improved = r.improved;
        if (lce_tab_set_point(t, (long)r.index, &pt) != LCE_OK) break;
        n++;
    }
    fclose(f);
    return n;
}

static int info(const char *path)
{
    lce_table_t *t;
    lce_tab_info_t in;
    char err[512];
    long i, cnt[3] = {0, 0, 0};
    double wmin = HUGE_VAL, wmax = -HUGE_VAL;
    lce_result r = cli_tab_load(&t, path, err, sizeof err);
    if (r != LCE_OK) { cli_err("--info %s", err[0] ? err : lce_result_string(r)); return CLI_INPUT; }
    lce_tab_get_info(t, &in);
    for (i = 0; i < in.points; i++) {
        lce_tab_point_t p;
        lce_tab_get_point(t, i, &p);
        if (p.stage < 1) continue;
        cnt[p.order]++;
        if (p.W < wmin) wmin = p.W;
        if (p.W > wmax) wmax = p.W;
    }
    printf("file        %s\n", path);
    printf("order       %d (W_R%d)\n", in.order, in.order);
    printf("method      %s\n", in.method == LCE_TAB_PAPER ? "paper" : "fast");
    printf("mu          %g\nlambda_s    %g\nalpha       %g\n", in.mu, in.lambda_s, in.alpha);
    printf("grid        %d x %d x %d x %d over t in [0,1], L3 in [1,%g], theta, phi in [0,pi/2]\n",
           in.n[0], in.n[1], in.n[2], in.n[3], in.l3_max);
    printf("seed        %llu\n", (unsigned long long)in.seed);
    if (in.part_n > 1) printf("part        %d/%d\n", in.part_k, in.part_n);
    printf("points      %ld, done %ld%s, lowest stage %d\n", in.points, in.done,
           in.complete ? " (complete)" : " (INCOMPLETE)", in.stage_max);
    printf("orders      none %ld, rank-1 %ld, rank-2 %ld\n", cnt[0], cnt[1], cnt[2]);
    printf("energy      %.10g .. %.10g\n", wmin, wmax);
    printf("build time  %.1f s (wall, summed over resumed runs and parts; 0 = not recorded)\n", in.build_seconds);
    lce_tab_free(t);
    if (fflush(stdout) != 0 || ferror(stdout)) { cli_err("cannot write to stdout: %s", strerror(errno ? errno : EIO)); return CLI_FAIL; }
    return CLI_OK;
}

static int parse_grid(const char *s, int n[4])
{
    double v[4];
    int k;
    if (cli_list(s, v, 4) != 4) return 0;
    for (k = 0; k < 4; k++) {
        if (!(v[k] >= 2 && v[k] <= 1000) || v[k] != floor(v[k])) return 0;
        n[k] = (int)v[k];
    }
    return 1;
}

typedef struct res {
    const char **inputs;
    lce_table_t *t, *seed_table;
    FILE *ckpt;
} res_t;

#define USAGE_ERR(...) do { cli_err(__VA_ARGS__); return CLI_USAGE; } while (0)

static int relax_main(res_t *R, int argc, char **argv)
{
    params P;
    int i, nin = 0, nbuild = 0, nfast = 0, npaper = 0;
    lce_tab_stats_t st;
    lce_result r;
    prog pg;
    char ckpath[4096];
    double t0;
    memset(&P, 0, sizeof P);
    P.o = lce_tab_options_default();
    P.checkpoint = 1;
    if (argc < 2) { usage_short(stderr); return CLI_USAGE; }
    R->inputs = (const char **)calloc((size_t)argc + 1, sizeof(char *));
    if (!R->inputs) { cli_err("out of memory"); return CLI_FAIL; }
    for (i = 1; i < argc; i++) {
        const char *a = argv[i], *v = NULL;
        long x;
        double d;
        int isnum = 1;
#define NEEDV() do { if (!(v = cli_value(argc, argv, &i))) return CLI_USAGE; } while (0)
#define DBL(opt, dst, ok, rng) do { NEEDV(); if (!cli_num(v, &d) || !(ok)) USAGE_ERR("%s '%s': expected a number in %s", opt, v, rng); dst = d; } while (0)
#define INT(opt, dst, lo, hi) do { NEEDV(); if (!cli_long(v, lo, hi, &x)) USAGE_ERR("%s '%s': expected an integer in [%ld, %ld]", opt, v, (long)(lo), (long)(hi)); dst = (int)x; } while (0)
        if (cli_is(a, "--help", "-h")) { usage(stdout); return -1; }
        else if (cli_is(a, "--lambda-s", NULL)) DBL(a, P.o.lambda_s, d >= 1e-3 && d <= 1e3, "[1e-3, 1e3]");
        else if (cli_is(a, "--alpha", NULL)) DBL(a, P.o.alpha, d >= 0 && d <= 1e3, "[0, 1e3]");
        else if (cli_is(a, "--mu", NULL)) DBL(a, P.o.mu, d >= 1e-30 && d <= 1e30, "[1e-30, 1e30]");
        else if (cli_is(a, "--order", NULL)) INT(a, P.o.order, 1, 2);
        else if (cli_is(a, "--grid", NULL)) { NEEDV(); if (!parse_grid(v, P.o.n)) USAGE_ERR("--grid '%s': expected A,B,C,D, integers in [2, 1000]", v); }
        else if (cli_is(a, "--l3-max", NULL)) DBL(a, P.o.l3_max, d > 1 && d <= 1e3, "(1, 1e3]");
        else if (cli_is(a, "--method", NULL)) {
            NEEDV();
            if (!strcmp(v, "fast")) P.o.method = LCE_TAB_FAST;
            else if (!strcmp(v, "paper")) P.o.method = LCE_TAB_PAPER;
            else USAGE_ERR("--method '%s': expected fast or paper", v);
        }
        else if (cli_is(a, "--starts", NULL)) { INT(a, P.o.starts, 0, 1000000); nfast++; }
        else if (cli_is(a, "--starts1", NULL)) { INT(a, P.o.starts1, 0, 1000000); nfast++; }
        else if (cli_is(a, "--paper-starts", NULL)) { INT(a, P.o.paper_starts, 0, 1000000); npaper++; }
        else if (cli_is(a, "--sa-evals", NULL)) { INT(a, P.o.sa_evals, 1, 1000000000); npaper++; }
        else if (cli_is(a, "--cg-iter", NULL)) { INT(a, P.o.cg_max_iter, 1, 10000000); isnum = 0; }
        else if (cli_is(a, "--s-max", NULL)) DBL(a, P.o.s_max, d > 0 && d <= 1e3, "(0, 1e3]");
        else if (cli_is(a, "--sweeps", NULL)) { INT(a, P.o.max_sweeps, 0, 1000000); isnum = 0; }
        else if (cli_is(a, "--seed", NULL)) {
            unsigned long long u;
            NEEDV();
            if (!cli_u64(v, &u)) USAGE_ERR("--seed '%s': expected an unsigned 64-bit integer", v);
            P.o.seed = (uint64_t)u;
        }
        else if (cli_is(a, "--threads", "-t")) { INT(a, P.o.threads, 0, 1024); isnum = 0; }
        else if (cli_is(a, "--part", NULL)) {
            long k, n;
            char *sl;
            NEEDV();
            sl = strchr(v, '/');
            if (sl) *sl = 0;
            if (!sl || !cli_long(v, 0, 1000000, &k) || !cli_long(sl + 1, 1, 1000000, &n) || k >= n) {
                if (sl) *sl = '/';
                USAGE_ERR("--part '%s': expected k/N with 0 <= k < N", v);
            }
            *sl = '/';
            P.o.part_k = (int)k; P.o.part_n = (int)n;
        }
        else if (cli_is(a, "--seed-table", NULL)) { NEEDV(); P.seed_table = v; }
        else if (cli_is(a, "--merge", NULL)) { P.merge = 1; isnum = 0; }
        else if (cli_is(a, "--no-checkpoint", NULL)) { P.checkpoint = 0; isnum = 0; }
        else if (cli_is(a, "--checkpoint", NULL)) { P.checkpoint = 1; isnum = 0; }
        else if (cli_is(a, "--info", NULL)) { NEEDV(); P.info = v; isnum = 0; }
        else if (cli_is(a, "-o", NULL)) { NEEDV(); P.out = v; isnum = 0; }
        else if (cli_is(a, "--quiet", "-q")) { P.quiet = 1; isnum = 0; }
        else if (a[0] == '-' && a[1]) return cli_unknown(a);
        else { R->inputs[nin++] = a; isnum = 0; }
        if (isnum) nbuild++;
#undef NEEDV
#undef DBL
#undef INT
    }
    /* combinations: an option that would have no effect is an error */
    if (P.info) {
        if (argc != 3) USAGE_ERR("--info FILE takes no other options or files");
        return info(P.info);
    }
    if (!P.out) USAGE_ERR("no output file (-o FILE)");
    if ((double)P.o.n[0] * P.o.n[1] * P.o.n[2] * P.o.n[3] > 1e7)
        USAGE_ERR("--grid %d,%d,%d,%d: %.0f points, more than 1e7 (about 2 GB)", P.o.n[0], P.o.n[1], P.o.n[2], P.o.n[3],
                  (double)P.o.n[0] * P.o.n[1] * P.o.n[2] * P.o.n[3]);
    if (P.merge) {
        if (nbuild || P.seed_table || P.o.part_n) USAGE_ERR("--merge takes the parameters of its parts: only --sweeps, --cg-iter, --threads, -q and -o apply");
        if (nin < 1) USAGE_ERR("--merge needs part files");
    } else if (nin) USAGE_ERR("'%s': input files are read only with --merge", R->inputs[0]);
    if (P.o.method == LCE_TAB_PAPER && (P.o.part_n > 1 || nfast)) USAGE_ERR("--part, --starts and --starts1 apply to --method fast only");
    if (P.o.method == LCE_TAB_FAST && npaper) USAGE_ERR("--paper-starts and --sa-evals apply to --method paper only");
    if (P.seed_table && P.o.order != 2) USAGE_ERR("--seed-table seeds a rank-2 build (--order 2)");
    if (P.seed_table) {
        char err[512];
        lce_tab_info_t in;
        if (cli_tab_load(&R->seed_table, P.seed_table, err, sizeof err) != LCE_OK) { cli_err("--seed-table %s", err); return CLI_INPUT; }
        lce_tab_get_info(R->seed_table, &in);
        if (in.order != 1 || memcmp(in.n, P.o.n, sizeof in.n) || in.lambda_s != P.o.lambda_s || in.alpha != P.o.alpha ||
            in.l3_max != P.o.l3_max || !in.complete) {
            cli_err("--seed-table %s: not a complete order-1 table with this grid, lambda_s, alpha and l3_max", P.seed_table);
            return CLI_INPUT;
        }
        P.o.seed_table = R->seed_table;
    }
    cli_catch_interrupts(&g_interrupt);
    memset(&pg, 0, sizeof pg);
    pg.t0 = pg.tstage = now_s();
    pg.quiet = P.quiet;
    pg.stage = 0;
    if (P.merge) {
        char err[512];
        lce_tab_info_t in;
        for (i = 0; i < nin; i++) {
            lce_table_t *b;
            r = cli_tab_load(&b, R->inputs[i], err, sizeof err);
            if (r != LCE_OK) { cli_err("%s", err); return CLI_INPUT; }
            if (!R->t) R->t = b;
            else {
                r = lce_tab_merge(R->t, b, err, sizeof err);
                lce_tab_free(b);
                if (r != LCE_OK) { cli_err("%s: %s", R->inputs[i], err); return CLI_INPUT; }
            }
        }
        lce_tab_get_info(R->t, &in);
        if (!in.complete) {
            cli_err("merged parts cover %ld of %ld points (missing parts?)", in.done, in.points);
            return CLI_INPUT;
        }
        /* continue with the parameters of the parts (they are not part of the command line) */
        P.o.order = in.order; memcpy(P.o.n, in.n, sizeof P.o.n); P.o.mu = in.mu;
        P.o.lambda_s = in.lambda_s; P.o.alpha = in.alpha; P.o.l3_max = in.l3_max; P.o.seed = in.seed;
        P.o.method = in.method; P.o.part_k = 0; P.o.part_n = 0;
        P.checkpoint = 0;
    } else {
        r = lce_tab_create(&R->t, &P.o);
        if (r != LCE_OK) { cli_err("cannot create the table: %s", lce_result_string(r)); return r == LCE_ERR_NOMEM ? CLI_FAIL : CLI_INPUT; }
    }
    snprintf(ckpath, sizeof ckpath, "%s.ckpt", P.out);
    if (P.checkpoint && P.o.method == LCE_TAB_FAST) {
        long n = ck_replay(ckpath, R->t, &P.o);
        ck_hdr h;
        if (n < 0) {
            cli_err("%s: checkpoint of a different build (parameters differ); remove it or use the same options", ckpath);
            return CLI_INPUT;
        }
        if (n > 0) fprintf(stderr, "lce-relax: resuming from %s (%ld records)\n", ckpath, n);
        pg.ckpt = R->ckpt = fopen(ckpath, n > 0 ? "ab" : "wb");
        if (!pg.ckpt) { cli_err("%s: cannot write the checkpoint: %s", ckpath, strerror(errno)); return CLI_FAIL; }
        if (n == 0) {
            ck_hdr_fill(&h, &P.o);
            if (fwrite(&h, sizeof h, 1, pg.ckpt) != 1 || fflush(pg.ckpt) != 0) { cli_err("%s: write failed: %s", ckpath, strerror(errno)); return CLI_FAIL; }
        }
    }
    P.o.progress = progress_cb;
    P.o.point_done = point_cb;
    P.o.user = &pg;
    t0 = now_s();
    r = lce_tab_build(&R->t, &P.o, &st);
    if (R->ckpt) {
        int bad = cli_close(R->ckpt);
        R->ckpt = pg.ckpt = NULL;
        if (bad) { cli_err("%s: checkpoint write failed: %s", ckpath, strerror(errno ? errno : EIO)); return CLI_FAIL; }
    }
    if (r == LCE_ERR_INTERRUPTED) {
        fprintf(stderr, "\n");
        cli_err("interrupted; %s holds the finished points, rerun the same command to resume", ckpath);
        return CLI_INTERRUPTED;
    }
    if (r != LCE_OK) { cli_err("build failed: %s", lce_result_string(r)); return CLI_FAIL; }
    errno = 0;
    r = lce_tab_save(R->t, P.out);
    if (r != LCE_OK) { cli_err("%s: cannot write: %s%s%s", P.out, lce_result_string(r), errno ? ": " : "", errno ? strerror(errno) : ""); return CLI_FAIL; }
    if (P.checkpoint) remove(ckpath);
    fprintf(stderr, "lce-relax: wrote %s: %ld points (%ld minimisations this run, %d sweeps, %ld improved "
                    "by propagation), orders none/rank-1/rank-2 = %d/%d/%d, %.1f s\n",
            P.out, st.points, st.computed, st.sweeps, st.improved, st.order_count[0], st.order_count[1],
            st.order_count[2], now_s() - t0);
    return CLI_OK;
}

int main(int argc, char **argv)
{
    res_t R;
    int rc;
    cli_prog = "lce-relax";
    memset(&R, 0, sizeof R);
    rc = relax_main(&R, argc, argv);
    if (rc < 0) rc = CLI_OK;
    if (R.ckpt) fclose(R.ckpt);
    if (R.t) lce_tab_free(R.t);
    if (R.seed_table) lce_tab_free(R.seed_table);
    free((void *)R.inputs);
    return rc;
}
