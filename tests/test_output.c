/* Tests of section 10 (output): the deflate/zlib encoder against an independent inflater written
   here (RFC 1951 decoder that insists on complete Huffman codes, as strict inflaters do), PNG files
   decoded back to their pixels (chunk CRCs, zlib Adler-32, all five row filters), the annotated map
   writer, the SVG legend placement, the atomic file writers under real and injected failures, and
   the shared helpers (FNV-1a test vectors, little-endian layouts, the wall clock). */
#if !defined(_POSIX_C_SOURCE) && (defined(__unix__) || defined(__APPLE__))
#define _POSIX_C_SOURCE 200112L /* setrlimit, signal, opendir for the failure tests */
#endif
#define LCE_IMPLEMENTATION
#define LCE_TEST_FAULTS
#include "lce.h"
#include "harness.h"
#include <string.h>
#include <stdlib.h>
#if defined(__unix__) || defined(__APPLE__)
#include <signal.h>
#include <dirent.h>
#include <sys/resource.h>
#define T_POSIX 1
#endif

/* ---- an independent inflater ---- */
typedef struct { const unsigned char *p; size_t n, pos; uint32_t bb; int bc, err; } tin_t;
typedef struct { short count[16], sym[320]; } thuff_t;
typedef struct { unsigned char *p; size_t n, cap; int err; } tout_t;

static int tbits(tin_t *s, int k)
{
    int v;
    while (s->bc < k) {
        if (s->pos >= s->n) { s->err = 1; return 0; }
        s->bb |= (uint32_t)s->p[s->pos++] << s->bc;
        s->bc += 8;
    }
    v = (int)(s->bb & ((1u << k) - 1));
    s->bb >>= k; s->bc -= k;
    return v;
}
/* returns the number of unused code slots (0: complete), -1 if over-subscribed */
static int tbuild(thuff_t *h, const unsigned char *len, int n)
{
    short offs[16];
    int i, left = 1;
    memset(h->count, 0, sizeof h->count);
    for (i = 0; i < n; i++) h->count[len[i]]++;
    if (h->count[0] == n) return 1 << 15;
    for (i = 1; i < 16; i++) { left <<= 1; left -= h->count[i]; if (left < 0) return -1; }
    offs[1] = 0;
    for (i = 1; i < 15; i++) offs[i + 1] = (short)(offs[i] + h->count[i]);
    for (i = 0; i < n; i++)
        if (len[i]) h->sym[offs[len[i]]++] = (short)i;
    return left;
}
static int tdecode(tin_t *s, const thuff_t *h)
{
    int code = 0, first = 0, index = 0, len;
    for (len = 1; len < 16; len++) {
        int count = h->count[len];
        code |= tbits(s, 1);
        if (s->err) return -1;
        if (code - count < first) return h->sym[index + (code - first)];
        index += count; first += count; first <<= 1; code <<= 1;
    }
    return -1;
}
static void tput(tout_t *o, unsigned char c)
{
    if (o->n == o->cap) {
        size_t cap = o->cap ? 2 * o->cap : 65536;
        unsigned char *q = (unsigned char *)realloc(o->p, cap);
        if (!q) { o->err = 1; return; }
        o->p = q; o->cap = cap;
    }
    o->p[o->n++] = c;
}
static const short t_lbase[29] = {3, 4, 5, 6, 7, 8, 9, 10, 11, 13, 15, 17, 19, 23, 27, 31, 35, 43, 51, 59,
                                  67, 83, 99, 115, 131, 163, 195, 227, 258};
static const short t_lext[29] = {0, 0, 0, 0, 0, 0, 0, 0, 1, 1, 1, 1, 2, 2, 2, 2, 3, 3, 3, 3, 4, 4, 4, 4, 5, 5, 5, 5, 0};
static const short t_dbase[30] = {1, 2, 3, 4, 5, 7, 9, 13, 17, 25, 33, 49, 65, 97, 129, 193, 257, 385, 513, 769,
                                  1025, 1537, 2049, 3073, 4097, 6145, 8193, 12289, 16385, 24577};
static const short t_dext[30] = {0, 0, 0, 0, 1, 1, 2, 2, 3, 3, 4, 4, 5, 5, 6, 6, 7, 7, 8, 8, 9, 9, 10, 10, 11, 11, 12, 12, 13, 13};

static int tcodes(tin_t *s, tout_t *o, const thuff_t *lh, const thuff_t *dh)
{
    for (;;) {
        int sym = tdecode(s, lh);
        if (sym < 0) return -1;
        if (sym < 256) tput(o, (unsigned char)sym);
        else if (sym == 256) return 0;
        else {
            int len, d;
            size_t dist, k;
            sym -= 257;
            if (sym >= 29) return -2;
            len = t_lbase[sym] + tbits(s, t_lext[sym]);
            d = tdecode(s, dh);
            if (d < 0 || d >= 30) return -3;
            dist = (size_t)(t_dbase[d] + tbits(s, t_dext[d]));
            if (s->err || dist > o->n || dist > 32768) return -4;
            for (k = 0; k < (size_t)len; k++) tput(o, o->p[o->n - dist]);
        }
        if (o->err || s->err) return -5;
    }
}
static int tblock_stats[3];
/* zlib stream -> bytes; 0 on success, negative on any format error (strict) */
static int tinflate(unsigned char **out, size_t *outn, const unsigned char *z, size_t zn)
{
    static const unsigned char ord[19] = {16, 17, 18, 0, 8, 7, 9, 6, 10, 5, 11, 4, 12, 3, 13, 2, 14, 1, 15};
    tin_t s;
    tout_t o = {NULL, 0, 0, 0};
    int last = 0, rc = 0;
    uint32_t a = 1, b = 0, want;
    size_t i;
    *out = NULL; *outn = 0;
    if (zn < 6 || (z[0] & 15) != 8 || (z[0] >> 4) > 7 || ((z[0] << 8) | z[1]) % 31 || (z[1] & 32)) return -10;
    s.p = z + 2; s.n = zn - 6; s.pos = 0; s.bb = 0; s.bc = 0; s.err = 0;
    while (!last && !rc) {
        int type;
        last = tbits(&s, 1);
        type = tbits(&s, 2);
        if (s.err) { rc = -11; break; }
        if (type == 3) { rc = -12; break; }
        tblock_stats[type]++;
        if (type == 0) {
            unsigned len, nlen;
            s.bb = 0; s.bc = 0;
            if (s.pos + 4 > s.n) { rc = -13; break; }
            len = s.p[s.pos] | (unsigned)s.p[s.pos + 1] << 8; nlen = s.p[s.pos + 2] | (unsigned)s.p[s.pos + 3] << 8;
            s.pos += 4;
            if (len != (~nlen & 0xffffu) || s.pos + len > s.n) { rc = -14; break; }
            for (i = 0; i < len; i++) tput(&o, s.p[s.pos + i]);
            s.pos += len;
        } else {
            thuff_t lh, dh;
            unsigned char ln[320];
            if (type == 1) {
                for (i = 0; i < 288; i++) ln[i] = (unsigned char)(i < 144 ? 8 : i < 256 ? 9 : i < 280 ? 7 : 8);
                for (i = 0; i < 30; i++) ln[288 + i] = 5;
                tbuild(&lh, ln, 288); tbuild(&dh, ln + 288, 30);
            } else {
                int nlen = tbits(&s, 5) + 257, ndist = tbits(&s, 5) + 1, ncode = tbits(&s, 4) + 4, k = 0;
                thuff_t ch;
                unsigned char cl[19];
                memset(cl, 0, sizeof cl);
                if (nlen > 286 || ndist > 30) { rc = -15; break; }
                for (i = 0; i < (size_t)ncode; i++) cl[ord[i]] = (unsigned char)tbits(&s, 3);
                if (tbuild(&ch, cl, 19) != 0) { rc = -16; break; } /* strict: complete */
                while (k < nlen + ndist) {
                    int sym = tdecode(&s, &ch), rep, v = 0;
                    if (sym < 0) { rc = -17; break; }
                    if (sym < 16) { ln[k++] = (unsigned char)sym; continue; }
                    if (sym == 16) { if (!k) { rc = -18; break; } v = ln[k - 1]; rep = 3 + tbits(&s, 2); }
                    else if (sym == 17) rep = 3 + tbits(&s, 3);
                    else rep = 11 + tbits(&s, 7);
                    if (k + rep > nlen + ndist) { rc = -19; break; }
                    while (rep--) ln[k++] = (unsigned char)v;
                }
                if (rc) break;
                if (ln[256] == 0) { rc = -20; break; }
                if (tbuild(&lh, ln, nlen) != 0 || tbuild(&dh, ln + nlen, ndist) != 0) { rc = -21; break; }
            }
            rc = tcodes(&s, &o, &lh, &dh);
        }
        if (s.err || o.err) rc = rc ? rc : -22;
    }
    if (!rc && s.pos != s.n) rc = -23; /* the Adler-32 must follow the last byte */
    if (!rc) {
        for (i = 0; i < o.n; i++) { a = (a + o.p[i]) % 65521u; b = (b + a) % 65521u; }
        want = (uint32_t)z[zn - 4] << 24 | (uint32_t)z[zn - 3] << 16 | (uint32_t)z[zn - 2] << 8 | z[zn - 1];
        if (want != ((b << 16) | a)) rc = -24;
    }
    if (rc) { free(o.p); return rc; }
    *out = o.p; *outn = o.n;
    return 0;
}

/* ---- an independent PNG reader (8-bit RGB or palette, no interlace) ---- */
static uint32_t tcrc(const unsigned char *p, size_t n)
{
    uint32_t c = 0xffffffffu;
    size_t i;
    int k;
    for (i = 0; i < n; i++) {
        c ^= p[i];
        for (k = 0; k < 8; k++) c = (c >> 1) ^ (0xedb88320u & (0u - (c & 1)));
    }
    return ~c;
}
static uint32_t tbe32(const unsigned char *p) { return (uint32_t)p[0] << 24 | (uint32_t)p[1] << 16 | (uint32_t)p[2] << 8 | p[3]; }
static unsigned char *tread_file(const char *path, size_t *n)
{
    FILE *fp = fopen(path, "rb");
    unsigned char *p = NULL;
    long sz;
    *n = 0;
    if (!fp) return NULL;
    if (fseek(fp, 0, SEEK_END) == 0 && (sz = ftell(fp)) >= 0 && fseek(fp, 0, SEEK_SET) == 0) {
        p = (unsigned char *)malloc((size_t)sz + 1);
        if (p && fread(p, 1, (size_t)sz, fp) == (size_t)sz) *n = (size_t)sz;
        else { free(p); p = NULL; }
    }
    fclose(fp);
    return p;
}
static int tfilters_seen[5];
/* returns the RGB pixels (malloc) or NULL; *fsize the file's size */
static unsigned char *tpng_read(const char *path, int *w, int *h, size_t *fsize)
{
    static const unsigned char sig[8] = {137, 80, 78, 71, 13, 10, 26, 10};
    size_t n, pos = 8, zn = 0, rn = 0, stride, y, x;
    unsigned char *f = tread_file(path, &n), *z = NULL, *raw = NULL, *img = NULL, pal[768];
    int seen_end = 0, ok = 1, bpp = 3, npal = 0;
    *w = *h = 0; *fsize = n;
    if (!f || n < 8 || memcmp(f, sig, 8)) { free(f); return NULL; }
    z = (unsigned char *)malloc(n);
    while (ok && !seen_end && pos + 12 <= n) {
        uint32_t len = tbe32(f + pos);
        const unsigned char *type = f + pos + 4, *data = f + pos + 8;
        if (pos + 12 + len > n || tcrc(type, len + 4) != tbe32(data + len)) { ok = 0; break; }
        if (!memcmp(type, "IHDR", 4)) {
            *w = (int)tbe32(data); *h = (int)tbe32(data + 4);
            ok = len == 13 && data[8] == 8 && (data[9] == 2 || data[9] == 3) && !data[10] && !data[11] && !data[12];
            bpp = data[9] == 2 ? 3 : 1;
        } else if (!memcmp(type, "PLTE", 4)) {
            ok = len % 3 == 0 && len >= 3 && len <= 768 && zn == 0;
            if (ok) { memcpy(pal, data, len); npal = (int)len / 3; }
        } else if (!memcmp(type, "IDAT", 4)) { memcpy(z + zn, data, len); zn += len; }
        else if (!memcmp(type, "IEND", 4)) seen_end = 1;
        pos += 12 + len;
    }
    ok = ok && seen_end && pos == n && *w > 0 && *h > 0 && tinflate(&raw, &rn, z, zn) == 0;
    stride = (size_t)bpp * (size_t)*w;
    ok = ok && rn == (size_t)*h * (stride + 1) && (bpp == 3 || npal > 0);
    if (ok) img = (unsigned char *)malloc(3 * (size_t)*w * (size_t)*h);
    for (y = 0; ok && img && y < (size_t)*h; y++) {
        const unsigned char *in = raw + y * (stride + 1) + 1;
        unsigned char *o = img + y * stride, *up = y ? o - stride : NULL;
        int ft = in[-1];
        if (ft > 4) { ok = 0; break; }
        tfilters_seen[ft]++;
        for (x = 0; x < stride; x++) {
            size_t B = (size_t)bpp;
            int a = x >= B ? o[x - B] : 0, b = up ? up[x] : 0, c = x >= B && up ? up[x - B] : 0, pr = 0;
            if (ft == 1) pr = a;
            else if (ft == 2) pr = b;
            else if (ft == 3) pr = (a + b) >> 1;
            else if (ft == 4) {
                int p = a + b - c, pa = abs(p - a), pb = abs(p - b), pc = abs(p - c);
                pr = pa <= pb && pa <= pc ? a : pb <= pc ? b : c;
            }
            o[x] = (unsigned char)(in[x] + pr);
        }
    }
    if (ok && bpp == 1) /* expand indices (unfiltered in place at the front) to RGB, from the end */
        for (x = (size_t)*w * (size_t)*h; x-- > 0;) {
            int idx = img[x];
            if (idx >= npal) { ok = 0; break; }
            memmove(img + 3 * x, pal + 3 * idx, 3);
        }
    free(f); free(z); free(raw);
    if (!ok) { free(img); return NULL; }
    return img;
}

/* ---- helpers ---- */
static uint64_t trng = 88172645463325252ull;
static unsigned trand(void) { trng ^= trng << 13; trng ^= trng >> 7; trng ^= trng << 17; return (unsigned)(trng >> 24); }

static int troundtrip(const unsigned char *in, size_t n, size_t *zsize)
{
    unsigned char *z = NULL, *back = NULL;
    size_t zn = 0, bn = 0;
    int ok;
    if (lce__zlib_compress(&z, &zn, in, n) != LCE_OK) return 0;
    ok = tinflate(&back, &bn, z, zn) == 0 && bn == n && (n == 0 || memcmp(back, in, n) == 0);
    if (zsize) *zsize = zn;
    free(back); LCE_FREE(z);
    return ok;
}

static int tfile_exists(const char *p) { FILE *f = fopen(p, "rb"); if (f) fclose(f); return f != NULL; }
/* number of directory entries whose name starts with `prefix` (temporaries left behind) */
static int tcount_prefix(const char *dir, const char *prefix)
{
#ifdef T_POSIX
    DIR *d = opendir(dir);
    struct dirent *e;
    int c = 0;
    if (!d) return -1;
    while ((e = readdir(d)) != NULL) c += strncmp(e->d_name, prefix, strlen(prefix)) == 0;
    closedir(d);
    return c;
#else
    (void)dir; (void)prefix;
    return 0;
#endif
}

/* a wrinkled top surface: a herringbone-like pattern whose amplitude grows with x (units of t) */
static void theight(double *v, int nx, int ny, double L)
{
    int i, j;
    for (j = 0; j < ny; j++)
        for (i = 0; i < nx; i++) {
            double x = L * (i + 0.5) / nx, y = L * (j + 0.5) / ny;
            v[j * nx + i] = 0.02 * (0.3 + x / L) * cos(2 * LCE__PI * (x / 2.6 + 0.4 * sin(2 * LCE__PI * y / 9.0)))
                            - 0.004 * x / L;
        }
}

static void test_helpers(void)
{
    unsigned char b[8];
    double xs[6];
    int i;
    double t0, t1;
    /* FNV-1a 64 reference vectors (Fowler/Noll/Vo test suite) */
    CHECK(lce_fnv1a(LCE_FNV1A_INIT, "", 0) == 0xcbf29ce484222325ull);
    CHECK(lce_fnv1a(LCE_FNV1A_INIT, "a", 1) == 0xaf63dc4c8601ec8cull);
    CHECK(lce_fnv1a(LCE_FNV1A_INIT, "foobar", 6) == 0x85944171f73967e8ull);
    CHECK(lce_fnv1a(lce_fnv1a(LCE_FNV1A_INIT, "foo", 3), "bar", 3) == 0x85944171f73967e8ull); /* chainable */
    lce__put_u32(b, 0x11223344u);
    CHECK(b[0] == 0x44 && b[1] == 0x33 && b[2] == 0x22 && b[3] == 0x11 && lce__get_u32(b) == 0x11223344u);
    lce__put_u64(b, 0x0102030405060708ull);
    CHECK(b[0] == 8 && b[7] == 1 && lce__get_u64(b) == 0x0102030405060708ull);
    lce__put_f64(b, 1.0); /* IEEE-754 1.0 = 0x3ff0000000000000, little-endian */
    CHECK(b[7] == 0x3f && b[6] == 0xf0 && b[0] == 0 && b[5] == 0);
    xs[0] = -0.0; xs[1] = 1e-310; xs[2] = HUGE_VAL; xs[3] = -HUGE_VAL; xs[4] = 0.1; xs[5] = -123456.789e200;
    for (i = 0; i < 6; i++) {
        double y;
        lce__put_f64(b, xs[i]);
        y = lce__get_f64(b);
        CHECK(memcmp(&y, &xs[i], 8) == 0);
    }
    { double nan = HUGE_VAL - HUGE_VAL, y; lce__put_f64(b, nan); y = lce__get_f64(b); CHECK(y != y); }
    t0 = lce_wall_seconds();
    t1 = lce_wall_seconds();
    CHECK(t1 >= t0 && t0 > 0);
#if defined(CLOCK_MONOTONIC)
    { /* sub-millisecond resolution on the POSIX path */
        int k = 0;
        double t2;
        do t2 = lce_wall_seconds(); while (t2 == t1 && ++k < 1000000);
        CHECK(t2 > t1 && t2 - t1 < 1e-3);
    }
    printf("wall clock: clock_gettime(CLOCK_MONOTONIC)\n");
#else
    printf("wall clock: fallback (no CLOCK_MONOTONIC in this build)\n");
#endif
}

static void test_deflate(void)
{
    size_t n = 300000, zs, i;
    unsigned char *buf = (unsigned char *)malloc(n);
    int k;
    if (!buf) { CHECK(0); return; }
    memset(tblock_stats, 0, sizeof tblock_stats);
    CHECK(troundtrip(buf, 0, &zs)); /* empty */
    CHECK(zs <= 11);
    buf[0] = 'x';
    CHECK(troundtrip(buf, 1, NULL));
    CHECK(troundtrip((const unsigned char *)"ab", 2, NULL));
    /* random: incompressible; stored blocks, at most 5 bytes per 64 KB + zlib's 6 + a block's slack */
    for (i = 0; i < n; i++) buf[i] = (unsigned char)trand();
    CHECK(troundtrip(buf, n, &zs));
    CHECK_MSG(zs <= n + 5 * (n / 32768 + 1) + 6, "random: %lu -> %lu", (unsigned long)n, (unsigned long)zs);
    CHECK(tblock_stats[0] > 0);
    /* constant: long matches at distance 1 */
    memset(buf, 7, n);
    CHECK(troundtrip(buf, n, &zs));
    CHECK_MSG(zs < n / 200, "constant: %lu -> %lu", (unsigned long)n, (unsigned long)zs);
    /* a random 32 KB block repeated: matches at exactly the window's distance 32768 */
    for (i = 0; i < 32768; i++) buf[i] = (unsigned char)trand();
    for (i = 32768; i < 3 * 32768; i++) buf[i] = buf[i - 32768];
    CHECK(troundtrip(buf, 3 * 32768, &zs));
    CHECK_MSG(zs < 32768 + 4000, "repeat-32K: %lu", (unsigned long)zs);
    /* skewed random text (dynamic Huffman pays) and mixed runs, at many lengths around block edges */
    for (i = 0; i < n; i++) { unsigned r = trand() % 100; buf[i] = (unsigned char)(r < 50 ? 'e' : r < 80 ? 't' : 'a' + r % 26); }
    CHECK(troundtrip(buf, n, &zs));
    CHECK(zs < n / 2);
    CHECK(tblock_stats[2] > 0);
    for (k = 0; k < 40; k++) {
        size_t m = (size_t)(trand() % 70000) + (k < 10 ? (size_t)k : 0);
        for (i = 0; i < m; i++) buf[i] = (unsigned char)((trand() % 7 == 0) ? trand() : (i > 300 ? buf[i - 1 - trand() % 300] : 'q'));
        CHECK(troundtrip(buf, m, NULL));
    }
    /* small alphabets: codes with one or two used symbols */
    for (i = 0; i < 5000; i++) buf[i] = (unsigned char)(i % 2 ? 0 : 255);
    CHECK(troundtrip(buf, 5000, NULL));
    for (i = 0; i < 1000; i++) buf[i] = (unsigned char)(trand() & 1);
    CHECK(troundtrip(buf, 1000, NULL));
    /* frequencies that force the 15-bit length limit: Fibonacci-like counts of 40 symbols */
    {
        size_t pos = 0, f1 = 1, f2 = 1;
        int s;
        for (s = 0; s < 26 && pos < n; s++) {
            size_t c = f1, j;
            for (j = 0; j < c && pos < n; j++) buf[pos++] = (unsigned char)s;
            f1 = f2; f2 += c;
        }
        for (i = pos; i > 1; i--) { size_t j = trand() % i; unsigned char t = buf[i - 1]; buf[i - 1] = buf[j]; buf[j] = t; }
        CHECK(troundtrip(buf, pos, NULL));
    }
    { /* the length limiter directly */
        uint32_t fr[30];
        unsigned char len[30];
        int s, maxl = 0;
        double kraft = 0;
        fr[0] = 1; fr[1] = 1;
        for (s = 2; s < 30; s++) fr[s] = fr[s - 1] + fr[s - 2];
        lce__huff_lengths(fr, 30, 15, len);
        for (s = 0; s < 30; s++) { maxl = len[s] > maxl ? len[s] : maxl; kraft += ldexp(1.0, -len[s]); }
        CHECK(maxl <= 15 && maxl > 0);
        CHECK_NEAR(kraft, 1.0, 0, 1e-12); /* complete code */
    }
    printf("deflate blocks seen: stored %d, fixed %d, dynamic %d\n", tblock_stats[0], tblock_stats[1], tblock_stats[2]);
    free(buf);
}

/* size of the previous writer's file (stored deflate blocks) for a W x H image */
static size_t told_png_size(int W, int H)
{
    size_t rawn = (size_t)H * (3 * (size_t)W + 1);
    return 8 + 25 + 12 + (2 + 5 * (rawn / 65535 + 1) + rawn + 4) + 12;
}

static void test_png(void)
{
    int w = 123, h = 77, x, y, rw, rh, k;
    size_t fs;
    unsigned char *img = (unsigned char *)malloc((size_t)3 * w * h), *back;
    if (!img) { CHECK(0); return; }
    for (k = 0; k < 3; k++) {
        for (y = 0; y < h; y++)
            for (x = 0; x < w; x++) {
                unsigned char *p = img + 3 * (y * w + x);
                if (k == 0) { p[0] = (unsigned char)trand(); p[1] = (unsigned char)trand(); p[2] = (unsigned char)trand(); }
                else if (k == 1) { p[0] = (unsigned char)(2 * x); p[1] = (unsigned char)(3 * y); p[2] = (unsigned char)(x + y); }
                else { p[0] = 40; p[1] = 80; p[2] = 120; }
            }
        CHECK(lce_png_write_rgb("build/test_output_rgb.png", w, h, img) == LCE_OK);
        back = tpng_read("build/test_output_rgb.png", &rw, &rh, &fs);
        CHECK(back && rw == w && rh == h && memcmp(back, img, (size_t)3 * w * h) == 0);
        if (k == 0) CHECK(fs <= told_png_size(w, h) + 64);
        if (k == 2) CHECK_MSG(fs < 300, "constant image %lu bytes", (unsigned long)fs);
        free(back);
    }
    CHECK(tfilters_seen[1] + tfilters_seen[2] + tfilters_seen[3] + tfilters_seen[4] > 0);
    CHECK(lce_png_write_rgb("build/test_output_rgb.png", 1, 1, img) == LCE_OK);
    back = tpng_read("build/test_output_rgb.png", &rw, &rh, &fs);
    CHECK(back && rw == 1 && rh == 1 && memcmp(back, img, 3) == 0);
    free(back);
    CHECK(lce_png_write_rgb("build/test_output_rgb.png", 0, 5, img) == LCE_ERR_ARGS);
    CHECK(lce_png_write_rgb("build/test_output_rgb.png", 5, 5, NULL) == LCE_ERR_ARGS);
    free(img);
}

static int tcount_color(const unsigned char *img, int w, int h, const unsigned char *c)
{
    int i, n = 0;
    for (i = 0; i < w * h; i++) n += img[3 * i] == c[0] && img[3 * i + 1] == c[1] && img[3 * i + 2] == c[2];
    return n;
}

static void test_map(void)
{
    int nx = 300, ny = 300, rw, rh, i;
    size_t fs, fs_field, fs_real;
    double *v = (double *)malloc(sizeof(double) * nx * ny);
    unsigned char *back, cmin[3], cmax[3], black[3] = {0, 0, 0};
    lce_image_map_t m;
    if (!v) { CHECK(0); return; }
    theight(v, nx, ny, 30.0);
    lce_colormap(0, cmin); lce_colormap(1, cmax);
    memset(&m, 0, sizeof m);
    m.v = v; m.nx = nx; m.ny = ny;
    m.x0 = 0; m.x1 = 30; m.y0 = 0; m.y1 = 30;
    m.title = "Top-surface height, lambda = 1.5 (wrinkles)";
    m.xlabel = "x / t"; m.ylabel = "y / t"; m.vlabel = "height / t";
    m.arrow[0] = 1; m.arrow[1] = 0.35; m.arrow_label = "director n0";
    CHECK(lce_png_write_map("build/test_output_map.png", &m) == LCE_OK);
    back = tpng_read("build/test_output_map.png", &rw, &rh, &fs_real);
    CHECK(back != NULL);
    CHECK(rw > 600 && rw < 1000 && rh > 600 && rh < 900); /* auto scale: 2 px per sample */
    if (back) {
        double lo = 1e300, hi = -1e300;
        for (i = 0; i < nx * ny; i++) { lo = v[i] < lo ? v[i] : lo; hi = v[i] > hi ? v[i] : hi; }
        CHECK(tcount_color(back, rw, rh, cmin) > 0 && tcount_color(back, rw, rh, cmax) > 0); /* bar ends */
        CHECK(tcount_color(back, rw, rh, black) > 2000);                                      /* text, frame */
        free(back);
    }
    /* compatibility wrapper at the driver's scale, and the previous writer's size for that image */
    CHECK(lce_png_write_field("build/test_output_field.png", nx, ny, v, 0, 0, 2) == LCE_OK);
    back = tpng_read("build/test_output_field.png", &rw, &rh, &fs_field);
    CHECK(back != NULL);
    free(back);
    printf("300x300 height map: previous writer %lu bytes (642x600, uncompressed); now field %lu bytes "
           "(%dx%d), annotated map %lu bytes\n", (unsigned long)told_png_size(642, 600),
           (unsigned long)fs_field, rw, rh, (unsigned long)fs_real);
    CHECK(fs_field < 100000 && fs_real < 100000);
    { /* orientation: the wrapper's row 0 is the top, the map's row 0 the bottom */
        double f[40 * 40];
        int first_lo = -1, first_hi = -1, x, y, pass;
        for (pass = 0; pass < 2; pass++) {
            for (y = 0; y < 40; y++)
                for (x = 0; x < 40; x++) f[y * 40 + x] = (y < 20) == (pass == 0) ? 0.0 : 1.0;
            if (pass == 0) CHECK(lce_png_write_field("build/test_output_map2.png", 40, 40, f, 0, 1, 4) == LCE_OK);
            else {
                lce_image_map_t mo;
                memset(&mo, 0, sizeof mo);
                mo.v = f; mo.nx = 40; mo.ny = 40; mo.scale = 4; mo.vmin = 0; mo.vmax = 1;
                CHECK(lce_png_write_map("build/test_output_map2.png", &mo) == LCE_OK);
            }
            back = tpng_read("build/test_output_map2.png", &rw, &rh, &fs);
            CHECK(back != NULL);
            first_lo = first_hi = -1;
            for (y = 0; back && y < rh; y++) /* the left half of the image is the data, the bar is right */
                for (x = 0; x < rw / 2; x++) {
                    const unsigned char *px = back + 3 * (y * rw + x);
                    if (first_lo < 0 && !memcmp(px, cmin, 3)) first_lo = y;
                    if (first_hi < 0 && !memcmp(px, cmax, 3)) first_hi = y;
                }
            CHECK(first_lo >= 0 && first_hi >= 0 && first_lo < first_hi); /* value 0 drawn on top */
            free(back);
        }
    }
    /* edge cases: constant, all-NaN, one sample, reversed axes, tiny scale, no text at all */
    for (i = 0; i < nx * ny; i++) v[i] = 0.25;
    m.nx = 40; m.ny = 20; m.scale = 3;
    CHECK(lce_png_write_map("build/test_output_map2.png", &m) == LCE_OK);
    for (i = 0; i < nx * ny; i++) v[i] = HUGE_VAL - HUGE_VAL;
    m.x0 = 5; m.x1 = -5; m.arrow[0] = 0; m.arrow[1] = 0;
    CHECK(lce_png_write_map("build/test_output_map2.png", &m) == LCE_OK);
    back = tpng_read("build/test_output_map2.png", &rw, &rh, &fs);
    CHECK(back != NULL);
    free(back);
    m.nx = 1; m.ny = 1; m.scale = 0; v[0] = 3;
    m.title = m.xlabel = m.ylabel = m.vlabel = m.arrow_label = NULL;
    CHECK(lce_png_write_map("build/test_output_map2.png", &m) == LCE_OK);
    m.nx = 7; m.ny = 3; m.scale = 1; m.arrow[1] = -1; m.title = "tiny \x01\x7f";
    for (i = 0; i < 21; i++) v[i] = i;
    CHECK(lce_png_write_map("build/test_output_map2.png", &m) == LCE_OK);
    back = tpng_read("build/test_output_map2.png", &rw, &rh, &fs);
    CHECK(back != NULL);
    free(back);
    for (i = 0; i < 21; i++) v[i] = 1e20 * (1 + 1e-13 * i); /* a range too narrow for tick numbers */
    m.x0 = 1e20; m.x1 = 1e20 * (1 + 1e-14);
    CHECK(lce_png_write_map("build/test_output_map2.png", &m) == LCE_OK);
    m.nx = 0;
    CHECK(lce_png_write_map("build/test_output_map2.png", &m) == LCE_ERR_ARGS);
    m.nx = 7; m.scale = -1;
    CHECK(lce_png_write_map("build/test_output_map2.png", &m) == LCE_ERR_ARGS);
    m.scale = 100000;
    CHECK(lce_png_write_map("build/test_output_map2.png", &m) == LCE_ERR_ARGS);
    CHECK(lce_png_write_map("build/test_output_map2.png", NULL) == LCE_ERR_ARGS);
    free(v);
}

/* reads back the legend box <rect x y width height ... stroke="#999"/> of an SVG file */
static int tsvg_legend(const char *path, double *x, double *y, double *w, double *h)
{
    size_t n;
    char *s = (char *)tread_file(path, &n), *p;
    int ok = 0;
    if (!s) return 0;
    s[n] = 0;
    p = strstr(s, "fill-opacity=\"0.9\" stroke=\"#999\"");
    while (p && p > s && strncmp(p, "<rect", 5)) p--;
    if (p) ok = sscanf(p, "<rect x=\"%lf\" y=\"%lf\" width=\"%lf\" height=\"%lf\"", x, y, w, h) == 4;
    free(s);
    return ok;
}
static int tcount_str(const char *path, const char *needle)
{
    size_t n;
    char *s = (char *)tread_file(path, &n), *p;
    int c = 0;
    if (!s) return -1;
    s[n] = 0;
    for (p = strstr(s, needle); p; p = strstr(p + 1, needle)) c++;
    free(s);
    return c;
}

static void test_svg(void)
{
    double x[200], y[200], y2[200], sx[400], sy[400], lx, ly, lw, lh;
    lce_svg_series_t se[3];
    lce_svg_band_t bd[5];
    lce_svg_plot_t pl;
    lce__svg_frame_t fr;
    int i;
    for (i = 0; i < 200; i++) { x[i] = i * 0.05; y[i] = x[i] * x[i]; y2[i] = 100 - 0.5 * x[i] * x[i]; }
    memset(se, 0, sizeof se); memset(bd, 0, sizeof bd); memset(&pl, 0, sizeof pl);
    se[0].x = x; se[0].y = y; se[0].n = 200; se[0].label = "rising x^2"; se[0].style = 0;
    se[1].x = x; se[1].y = y2; se[1].n = 100; se[1].label = "falling <&>"; se[1].style = 2;
    bd[0].x0 = 1; bd[0].x1 = 2; bd[0].color = "#ff0000"; bd[0].label = "order 1";
    bd[1].x0 = 3; bd[1].x1 = 4; bd[1].color = "#ff0000"; bd[1].label = "order 1"; /* shares the key */
    bd[2].x0 = 5; bd[2].x1 = 6; bd[2].color = "#0000ff"; bd[2].label = "order 2";
    bd[3].x0 = 7; bd[3].x1 = 8; bd[3].color = "#00ff00"; bd[3].label = NULL;
    pl.title = "legend placement"; pl.xlabel = "x"; pl.ylabel = "y";
    pl.series = se; pl.nseries = 2; pl.bands = bd; pl.nbands = 4;
    CHECK(lce_svg_plot_write("build/test_output_a.svg", &pl) == LCE_OK);
    CHECK(tsvg_legend("build/test_output_a.svg", &lx, &ly, &lw, &lh));
    /* rising x^2 takes the bottom-left and top-right corners, the falling curve (x < 5) the top left */
    fr.x0 = 0; /* recompute the writer's frame to test the legend box against the curves */
    {
        double X0 = 0, X1 = 9.95, Y0 = 0, Y1 = 100, mg = 0.04 * (Y1 - Y0);
        fr.x0 = X0; fr.x1 = X1; fr.y0 = Y0 - mg; fr.y1 = Y1 + mg;
        fr.W = 640; fr.H = 420; fr.L = 78; fr.R = 20; fr.T = 36; fr.B = 54;
        lce__svg_frame_set(&fr);
        CHECK(lce__svg_hits(&pl, &fr, lx, ly, lx + lw, ly + lh) == 0);
        CHECK(lx + lw <= fr.W - fr.R && ly + lh <= fr.H - fr.B && lx > fr.W / 2 && ly > fr.H / 2); /* bottom right */
    }
    CHECK(tcount_str("build/test_output_a.svg", "width=\"22\" height=\"10\"") == 2); /* two band keys */
    CHECK(tcount_str("build/test_output_a.svg", "&lt;&amp;&gt;") == 1);
    CHECK(tcount_str("build/test_output_a.svg", "<circle") == 100 + 1); /* markers + one legend key */
    /* a scatter filling the plot: every corner is busy, the legend goes outside on the right */
    for (i = 0; i < 400; i++) { sx[i] = (trand() % 1000) / 100.0; sy[i] = (trand() % 1000) / 100.0; }
    sx[0] = 0; sy[0] = 0; sx[1] = 10; sy[1] = 10;
    se[2].x = sx; se[2].y = sy; se[2].n = 400; se[2].label = "scatter"; se[2].style = 1;
    pl.series = se + 2; pl.nseries = 1; pl.nbands = 0;
    CHECK(lce_svg_plot_write("build/test_output_b.svg", &pl) == LCE_OK);
    CHECK(tsvg_legend("build/test_output_b.svg", &lx, &ly, &lw, &lh));
    CHECK(lx > 640 - 20 - lw - 40 && lx + lw <= 640);
    CHECK(tcount_str("build/test_output_b.svg", "<path") == 0); /* markers only, key included */
    pl.legend = -1;
    CHECK(lce_svg_plot_write("build/test_output_b.svg", &pl) == LCE_OK);
    CHECK(!tsvg_legend("build/test_output_b.svg", &lx, &ly, &lw, &lh));
    for (i = 0; i < 400; i++) sx[i] = 1e20 * (1 + 1e-14 * i);
    CHECK(lce_svg_plot_write("build/test_output_b.svg", &pl) == LCE_OK);
    pl.nseries = -1;
    CHECK(lce_svg_plot_write("build/test_output_b.svg", &pl) == LCE_ERR_ARGS);
    pl.nseries = 0; pl.legend = 0; /* empty plot is still a valid file */
    CHECK(lce_svg_plot_write("build/test_output_b.svg", &pl) == LCE_OK);
}

static void test_atomic(void)
{
    unsigned char img[3 * 64 * 64];
    size_t n0, n1;
    unsigned char *a, *b;
    int i;
    for (i = 0; i < 3 * 64 * 64; i++) img[i] = (unsigned char)trand();
    /* a good file, then a failing rewrite (injected close error) must leave it untouched */
    CHECK(lce_png_write_rgb("build/test_output_atomic.png", 64, 64, img) == LCE_OK);
    a = tread_file("build/test_output_atomic.png", &n0);
    img[0] ^= 1;
    lce__test_fault_commit = 1;
    CHECK(lce_png_write_rgb("build/test_output_atomic.png", 64, 64, img) == LCE_ERR_IO);
    b = tread_file("build/test_output_atomic.png", &n1);
    CHECK(a && b && n0 == n1 && memcmp(a, b, n0) == 0);
    free(b);
    CHECK(tcount_prefix("build", "test_output_atomic.png.tmp") == 0);
    /* the same for the SVG writer */
    {
        lce_svg_plot_t pl;
        memset(&pl, 0, sizeof pl);
        lce__test_fault_commit = 1;
        CHECK(lce_svg_plot_write("build/test_output_atomic.png", &pl) == LCE_ERR_IO);
        b = tread_file("build/test_output_atomic.png", &n1);
        CHECK(a && b && n0 == n1 && memcmp(a, b, n0) == 0);
        free(b);
    }
    /* paths that cannot be written: a directory, a missing directory, a device */
    CHECK(lce_png_write_rgb("build", 64, 64, img) == LCE_ERR_IO);
    CHECK(lce_png_write_rgb("build/no_such_dir/x.png", 64, 64, img) == LCE_ERR_IO);
    CHECK(lce_png_write_rgb("", 64, 64, img) == LCE_ERR_ARGS);
#ifdef T_POSIX
    CHECK(lce_png_write_rgb("/dev/null", 64, 64, img) == LCE_ERR_IO);
    CHECK(tcount_prefix("/dev", "null.tmp") == 0);
    {
        FILE *dn = fopen("/dev/null", "wb"); /* still the device */
        CHECK(dn != NULL);
        if (dn) fclose(dn);
    }
    { /* a real write failure: the file-size limit makes writes fail (EFBIG), as a full disk would */
        struct rlimit old, lim;
        if (getrlimit(RLIMIT_FSIZE, &old) == 0) {
            void (*prev)(int) = signal(SIGXFSZ, SIG_IGN);
            lim = old; lim.rlim_cur = 4096;
            if (setrlimit(RLIMIT_FSIZE, &lim) == 0) {
                lce_result r = lce_png_write_rgb("build/test_output_atomic.png", 64, 64, img); /* ~12 KB */
                setrlimit(RLIMIT_FSIZE, &old);
                CHECK(r == LCE_ERR_IO);
                b = tread_file("build/test_output_atomic.png", &n1);
                CHECK(a && b && n0 == n1 && memcmp(a, b, n0) == 0);
                free(b);
                CHECK(tcount_prefix("build", "test_output_atomic.png.tmp") == 0);
                printf("real write failure (RLIMIT_FSIZE 4096): LCE_ERR_IO, old file kept, no temporary left\n");
            }
            signal(SIGXFSZ, prev);
        }
    }
#endif
    free(a);
    remove("build/test_output_atomic.png");
    CHECK(!tfile_exists("build/test_output_atomic.png"));
    { /* the helpers directly: abort leaves nothing, commit after a failed write reports it */
        lce__file_t f;
        CHECK(lce__file_begin(&f, "build/test_output_raw.txt", "w") == LCE_OK);
        fputs("partial", f.fp);
        lce__file_abort(&f);
        CHECK(!tfile_exists("build/test_output_raw.txt"));
        CHECK(tcount_prefix("build", "test_output_raw.txt.tmp") == 0);
        CHECK(lce__file_begin(&f, "build/test_output_raw.txt", "w") == LCE_OK);
        fputs("complete\n", f.fp);
        CHECK(lce__file_commit(&f) == LCE_OK);
        CHECK(tfile_exists("build/test_output_raw.txt"));
        remove("build/test_output_raw.txt");
    }
}

int main(void)
{
    test_helpers();
    test_deflate();
    test_png();
    test_map();
    test_svg();
    test_atomic();
    return TEST_REPORT();
}
