/* lce-relax: build a table of the microstructurally relaxed non-ideal LCE energy (W_R1 or W_R2)
   over the four invariants (t, L3, theta, phi), with a progress bar, checkpoint/resume, grid
   slicing for job arrays (--part k/N, --merge) and a header dump (--info).

     lce-relax --lambda-s 2 --alpha 0.05 -o data/r2_ls2_a0.05.lcet
     lce-relax --order 1 --grid 5,11,5,5 -o small_r1.lcet
     lce-relax --part 0/4 -o p0.lcet ; ... ; lce-relax --merge -o full.lcet p0.lcet p1.lcet ...
     lce-relax --info full.lcet

   A build writes OUT.ckpt as it goes (one checksummed record per finished grid point, flushed);
   rerunning the same command resumes from it, so killing the build loses at most the points
   that were in flight. The checkpoint is removed after the table is written. */
#define LCE_IMPLEMENTATION
#include "lce.h"
#include <signal.h>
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

static volatile sig_atomic_t g_interrupt = 0;
static void on_signal(int s) { (void)s; g_interrupt = 1; }

static double now_s(void)
{
#ifdef _OPENMP
    return omp_get_wtime();
#else
    return (double)clock() / CLOCKS_PER_SEC;
#endif
}

static void usage(FILE *f)
{
    lce_tab_options_t d = lce_tab_options_default();
    fprintf(f,
        "usage: lce-relax [options] -o TABLE.lcet\n"
        "       lce-relax --merge [options] -o TABLE.lcet PART1.lcet PART2.lcet ...\n"
        "       lce-relax --info TABLE.lcet\n"
        "Builds the relaxed energy table W_R1 (--order 1) or W_R2 (--order 2) of W_NI.\n"
        "  --lambda-s X      spontaneous elongation (default %g)\n"
        "  --alpha X         non-ideality (default %g)\n"
        "  --mu X            shear modulus of the table (default %g; tables scale with mu)\n"
        "  --order 1|2       rank-1 or rank-2 relaxation (default %d)\n"
        "  --grid A,B,C,D    grid over (t, L3, theta, phi) (default %d,%d,%d,%d)\n"
        "  --l3-max X        largest stretch L3 (default %g)\n"
        "  --method M        fast (multi-start CG + propagation) or paper (SI pipeline) (default fast)\n"
        "  --starts N        fast: random 15-parameter CG starts per point (default %d)\n"
        "  --starts1 N       fast: random 5-parameter starts per point (default %d)\n"
        "  --paper-starts N  paper: CG starts besides the SA result (default %d)\n"
        "  --sa-evals N      paper: simulated-annealing evaluations per point (default %d)\n"
        "  --cg-iter N       CG iterations per start (default %d)\n"
        "  --s-max X         largest shear amplitude of random starts (default %g)\n"
        "  --sweeps N        maximum propagation sweeps, 0 = none (default %d)\n"
        "  --seed S          random seed (default %llu)\n"
        "  --threads N       OpenMP threads, 0 = all (default 0)\n"
        "  --seed-table FILE an order-1 table on the same grid: its microstructure seeds the rank-2\n"
        "                    search at each point (then W_R2 <= that W_R1 everywhere) (default none)\n"
        "  --part k/N        compute only slice k of N (stage 1, no propagation); join with --merge\n"
        "  --merge           join the PART files given after the options, propagate, write -o\n"
        "  --no-checkpoint   do not write/resume OUT.ckpt (default: checkpoint on)\n"
        "  --info FILE       print a table's header and summary\n"
        "  -o FILE           output table (required for builds)\n"
        "  -q                no progress bar\n"
        "  -h, --help        this help\n",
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

static uint64_t fnv(const void *d, size_t n)
{
    const unsigned char *p = (const unsigned char *)d;
    uint64_t h = 0xCBF29CE484222325ull;
    size_t i;
    for (i = 0; i < n; i++) { h ^= p[i]; h *= 0x100000001B3ull; }
    return h;
}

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
    lce_result r = lce_tab_load(&t, path, err, sizeof err);
    if (r != LCE_OK) { fprintf(stderr, "lce-relax: %s\n", err); return 1; }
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
    return 0;
}

static int parse_grid(const char *s, int n[4])
{
    return sscanf(s, "%d,%d,%d,%d", &n[0], &n[1], &n[2], &n[3]) == 4 && n[0] >= 2 && n[1] >= 2 &&
           n[2] >= 2 && n[3] >= 2;
}

int main(int argc, char **argv)
{
    params P;
    int i, nin = 0;
    const char **inputs = (const char **)calloc((size_t)argc + 1, sizeof(char *));
    lce_table_t *t = NULL;
    lce_tab_stats_t st;
    lce_result r;
    prog pg;
    char ckpath[4096];
    double t0;
    memset(&P, 0, sizeof P);
    P.o = lce_tab_options_default();
    P.checkpoint = 1;
    if (!inputs) return 1;
    for (i = 1; i < argc; i++) {
        const char *a = argv[i];
        const char *v = (i + 1 < argc) ? argv[i + 1] : NULL;
#define NEEDV() do { if (!v) { fprintf(stderr, "lce-relax: option %s needs a value\n", a); return 2; } i++; } while (0)
        if (!strcmp(a, "-h") || !strcmp(a, "--help")) { usage(stdout); return 0; }
        else if (!strcmp(a, "--lambda-s")) { NEEDV(); P.o.lambda_s = atof(v); }
        else if (!strcmp(a, "--alpha")) { NEEDV(); P.o.alpha = atof(v); }
        else if (!strcmp(a, "--mu")) { NEEDV(); P.o.mu = atof(v); }
        else if (!strcmp(a, "--order")) { NEEDV(); P.o.order = atoi(v); }
        else if (!strcmp(a, "--grid")) { NEEDV(); if (!parse_grid(v, P.o.n)) { fprintf(stderr, "lce-relax: --grid wants A,B,C,D (each >= 2), got '%s'\n", v); return 2; } }
        else if (!strcmp(a, "--l3-max")) { NEEDV(); P.o.l3_max = atof(v); }
        else if (!strcmp(a, "--method")) {
            NEEDV();
            if (!strcmp(v, "fast")) P.o.method = LCE_TAB_FAST;
            else if (!strcmp(v, "paper")) P.o.method = LCE_TAB_PAPER;
            else { fprintf(stderr, "lce-relax: --method fast|paper, got '%s'\n", v); return 2; }
        }
        else if (!strcmp(a, "--starts")) { NEEDV(); P.o.starts = atoi(v); }
        else if (!strcmp(a, "--starts1")) { NEEDV(); P.o.starts1 = atoi(v); }
        else if (!strcmp(a, "--paper-starts")) { NEEDV(); P.o.paper_starts = atoi(v); }
        else if (!strcmp(a, "--sa-evals")) { NEEDV(); P.o.sa_evals = atoi(v); }
        else if (!strcmp(a, "--cg-iter")) { NEEDV(); P.o.cg_max_iter = atoi(v); }
        else if (!strcmp(a, "--s-max")) { NEEDV(); P.o.s_max = atof(v); }
        else if (!strcmp(a, "--sweeps")) { NEEDV(); P.o.max_sweeps = atoi(v); }
        else if (!strcmp(a, "--seed")) { NEEDV(); P.o.seed = strtoull(v, NULL, 10); }
        else if (!strcmp(a, "--threads")) { NEEDV(); P.o.threads = atoi(v); }
        else if (!strcmp(a, "--part")) {
            NEEDV();
            if (sscanf(v, "%d/%d", &P.o.part_k, &P.o.part_n) != 2 || P.o.part_n < 1 || P.o.part_k < 0 ||
                P.o.part_k >= P.o.part_n) { fprintf(stderr, "lce-relax: --part k/N with 0 <= k < N, got '%s'\n", v); return 2; }
        }
        else if (!strcmp(a, "--seed-table")) { NEEDV(); P.seed_table = v; }
        else if (!strcmp(a, "--merge")) P.merge = 1;
        else if (!strcmp(a, "--no-checkpoint")) P.checkpoint = 0;
        else if (!strcmp(a, "--info")) { NEEDV(); P.info = v; }
        else if (!strcmp(a, "-o")) { NEEDV(); P.out = v; }
        else if (!strcmp(a, "-q")) P.quiet = 1;
        else if (a[0] == '-' && a[1]) { fprintf(stderr, "lce-relax: unknown option '%s' (try -h)\n", a); return 2; }
        else inputs[nin++] = a;
#undef NEEDV
    }
    if (P.info) return info(P.info);
    if (!P.out) { fprintf(stderr, "lce-relax: no output file (-o FILE); try -h\n"); return 2; }
    if (P.o.order != 1 && P.o.order != 2) { fprintf(stderr, "lce-relax: --order must be 1 or 2\n"); return 2; }
    if (!(P.o.lambda_s > 0) || !(P.o.alpha >= 0) || !(P.o.l3_max > 1) || !(P.o.mu > 0)) {
        fprintf(stderr, "lce-relax: need lambda_s > 0, alpha >= 0, mu > 0, l3_max > 1\n");
        return 2;
    }
    if (P.o.method == LCE_TAB_PAPER && P.o.part_n > 1) {
        fprintf(stderr, "lce-relax: --part is only available for --method fast\n");
        return 2;
    }
    if (P.seed_table) {
        char err[512];
        lce_table_t *st1;
        lce_tab_info_t in;
        if (lce_tab_load(&st1, P.seed_table, err, sizeof err) != LCE_OK) { fprintf(stderr, "lce-relax: %s\n", err); return 1; }
        lce_tab_get_info(st1, &in);
        if (in.order != 1 || memcmp(in.n, P.o.n, sizeof in.n) || in.lambda_s != P.o.lambda_s || in.alpha != P.o.alpha ||
            in.l3_max != P.o.l3_max || !in.complete) {
            fprintf(stderr, "lce-relax: %s: not a complete order-1 table with this grid, lambda_s, alpha and l3_max\n", P.seed_table);
            return 1;
        }
        P.o.seed_table = st1; /* freed at exit */
    }
    signal(SIGINT, on_signal);
    signal(SIGTERM, on_signal);
    memset(&pg, 0, sizeof pg);
    pg.t0 = pg.tstage = now_s();
    pg.quiet = P.quiet;
    pg.stage = 0;
    if (P.merge) {
        char err[512];
        lce_tab_info_t in;
        if (nin < 1) { fprintf(stderr, "lce-relax: --merge needs part files\n"); return 2; }
        for (i = 0; i < nin; i++) {
            lce_table_t *b;
            r = lce_tab_load(&b, inputs[i], err, sizeof err);
            if (r != LCE_OK) { fprintf(stderr, "lce-relax: %s\n", err); lce_tab_free(t); return 1; }
            if (!t) t = b;
            else {
                r = lce_tab_merge(t, b, err, sizeof err);
                lce_tab_free(b);
                if (r != LCE_OK) { fprintf(stderr, "lce-relax: %s: %s\n", inputs[i], err); lce_tab_free(t); return 1; }
            }
        }
        lce_tab_get_info(t, &in);
        if (!in.complete) {
            fprintf(stderr, "lce-relax: merged parts cover %ld of %ld points (missing parts?)\n", in.done, in.points);
            lce_tab_free(t);
            return 1;
        }
        /* continue with the parameters of the parts (they are not part of the command line) */
        P.o.order = in.order; memcpy(P.o.n, in.n, sizeof P.o.n); P.o.mu = in.mu;
        P.o.lambda_s = in.lambda_s; P.o.alpha = in.alpha; P.o.l3_max = in.l3_max; P.o.seed = in.seed;
        P.o.method = in.method; P.o.part_k = 0; P.o.part_n = 0;
        P.checkpoint = 0;
    } else {
        r = lce_tab_create(&t, &P.o);
        if (r != LCE_OK) { fprintf(stderr, "lce-relax: cannot create table: %s\n", lce_result_string(r)); return 1; }
    }
    snprintf(ckpath, sizeof ckpath, "%s.ckpt", P.out);
    if (P.checkpoint && P.o.method == LCE_TAB_FAST) {
        long n = ck_replay(ckpath, t, &P.o);
        ck_hdr h;
        if (n < 0) {
            fprintf(stderr, "lce-relax: %s: checkpoint of a different build (parameters differ); "
                            "remove it or use the same options\n", ckpath);
            lce_tab_free(t);
            return 1;
        }
        if (n > 0) fprintf(stderr, "lce-relax: resuming from %s (%ld records)\n", ckpath, n);
        pg.ckpt = fopen(ckpath, n > 0 ? "ab" : "wb");
        if (!pg.ckpt) { fprintf(stderr, "lce-relax: %s: cannot write checkpoint\n", ckpath); lce_tab_free(t); return 1; }
        if (n == 0) {
            ck_hdr_fill(&h, &P.o);
            if (fwrite(&h, sizeof h, 1, pg.ckpt) != 1) { fprintf(stderr, "lce-relax: %s: write failed\n", ckpath); return 1; }
            fflush(pg.ckpt);
        }
    }
    P.o.progress = progress_cb;
    P.o.point_done = point_cb;
    P.o.user = &pg;
    t0 = now_s();
    r = lce_tab_build(&t, &P.o, &st);
    if (pg.ckpt) fclose(pg.ckpt);
    if (r == LCE_ERR_INTERRUPTED) {
        fprintf(stderr, "\nlce-relax: interrupted; %s holds the finished points, rerun the same command to resume\n", ckpath);
        lce_tab_free(t);
        return 3;
    }
    if (r != LCE_OK) {
        fprintf(stderr, "lce-relax: build failed: %s\n", lce_result_string(r));
        lce_tab_free(t);
        return 1;
    }
    r = lce_tab_save(t, P.out);
    if (r != LCE_OK) { fprintf(stderr, "lce-relax: %s: cannot write: %s\n", P.out, lce_result_string(r)); lce_tab_free(t); return 1; }
    if (P.checkpoint) remove(ckpath);
    fprintf(stderr, "lce-relax: wrote %s: %ld points (%ld minimisations this run, %d sweeps, %ld improved "
                    "by propagation), orders none/rank-1/rank-2 = %d/%d/%d, %.1f s\n",
            P.out, st.points, st.computed, st.sweeps, st.improved, st.order_count[0], st.order_count[1],
            st.order_count[2], now_s() - t0);
    lce_tab_free(t);
    free((void *)inputs);
    return 0;
}
