/* lce_cli.h: what the four drivers share about their command lines (private to drivers/).
   One convention:
     exit status   0 done, 1 bad input (a file, a line of stdin, a value out of its range),
                   2 usage (unknown option, missing value or argument), 3 I/O or numerical
                   failure (a write failed, a result is not finite), 130 interrupted;
     messages      "PROGRAM: [FILE:LINE: ]message" on stderr, with strerror(errno) where a
                   system call failed;
     options       -h/--help the full list, no arguments a short usage; --threads N / -t N,
                   --quiet / -q; switches take no value (--exact, --no-exact), numbers are
                   parsed in full and range-checked, the error names the option. */
#ifndef LCE_CLI_H
#define LCE_CLI_H
#include "lce.h"
#include <errno.h>
#include <float.h>
#include <limits.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <signal.h>
#include <time.h>

#if defined(__GNUC__)
#define CLI_API static __attribute__((unused))
#else
#define CLI_API static
#endif

enum { CLI_OK = 0, CLI_INPUT = 1, CLI_USAGE = 2, CLI_FAIL = 3, CLI_INTERRUPTED = 130 };

CLI_API const char *cli_prog = "lce";

CLI_API void cli_err(const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 1, 2)))
#endif
    ;
CLI_API void cli_err(const char *fmt, ...)
{
    va_list ap;
    fprintf(stderr, "%s: ", cli_prog);
    va_start(ap, fmt);
    vfprintf(stderr, fmt, ap);
    va_end(ap);
    fputc('\n', stderr);
}

/* a finite double written in full (leading/trailing blanks allowed), within the double range:
   "abc", "1x", "", "nan", "inf", "1e999" and "1e-999" are all refused */
CLI_API int cli_num(const char *s, double *x)
{
    char *e;
    double v;
    if (!s) return 0;
    while (*s == ' ' || *s == '\t') s++;
    if (!*s) return 0;
    errno = 0;
    v = strtod(s, &e);
    if (e == s || errno == ERANGE || !(v - v == 0.0)) return 0;
    while (*e == ' ' || *e == '\t') e++;
    if (*e) return 0;
    *x = v;
    return 1;
}

/* an integer in [lo, hi] written in full in decimal: "1.9", "1e5", "-3" (for lo >= 0), "12abc"
   are refused */
CLI_API int cli_long(const char *s, long lo, long hi, long *x)
{
    char *e;
    long v;
    if (!s) return 0;
    while (*s == ' ' || *s == '\t') s++;
    if (!*s) return 0;
    errno = 0;
    v = strtol(s, &e, 10);
    if (e == s || errno == ERANGE) return 0;
    while (*e == ' ' || *e == '\t') e++;
    if (*e || v < lo || v > hi) return 0;
    *x = v;
    return 1;
}
CLI_API int cli_int(const char *s, int lo, int hi, int *x)
{
    long v;
    if (!cli_long(s, lo, hi, &v)) return 0;
    *x = (int)v;
    return 1;
}

/* an unsigned 64-bit integer in decimal (no sign, no exponent) */
CLI_API int cli_u64(const char *s, unsigned long long *x)
{
    char *e;
    unsigned long long v;
    if (!s) return 0;
    while (*s == ' ' || *s == '\t') s++;
    if (*s < '0' || *s > '9') return 0;
    errno = 0;
    v = strtoull(s, &e, 10);
    if (errno == ERANGE) return 0;
    while (*e == ' ' || *e == '\t') e++;
    if (*e) return 0;
    *x = v;
    return 1;
}

/* n numbers separated by commas and/or blanks, all finite; returns the count read (-1: a bad
   entry or more than nmax) */
CLI_API int cli_list(const char *s, double *v, int nmax)
{
    int n = 0;
    char buf[512], *p, *q;
    if (!s || strlen(s) >= sizeof buf) return -1;
    strcpy(buf, s);
    for (p = buf; *p; p++) if (*p == ',' || *p == '\t') *p = ' ';
    p = buf;
    for (;;) {
        while (*p == ' ') p++;
        if (!*p) break;
        q = p;
        while (*q && *q != ' ') q++;
        if (*q) *q++ = 0;
        if (n >= nmax || !cli_num(p, &v[n])) return -1;
        n++;
        p = q;
    }
    return n;
}

/* load a table; on failure err holds the loader's message, with the system's reason appended
   when the file could not be opened or read */
CLI_API lce_result cli_tab_load(lce_table_t **t, const char *path, char *err, size_t n)
{
    lce_result r;
    errno = 0;
    r = lce_tab_load(t, path, err, n);
    if (r == LCE_ERR_IO && errno) {
        size_t k = strlen(err);
        if (k + 4 < n) snprintf(err + k, n - k, ": %s", strerror(errno));
    }
    if (r != LCE_OK && !err[0]) snprintf(err, n, "%s: %s", path, lce_result_string(r));
    return r;
}

/* option matching: argument a is option long_name or short_name (either may be NULL) */
CLI_API int cli_is(const char *a, const char *long_name, const char *short_name)
{
    return (long_name && !strcmp(a, long_name)) || (short_name && !strcmp(a, short_name));
}

/* the value of option argv[*i] (the next argument); NULL after a usage error message */
CLI_API const char *cli_value(int argc, char **argv, int *i)
{
    if (*i + 1 >= argc) {
        cli_err("option %s needs a value (-h lists the options)", argv[*i]);
        return NULL;
    }
    return argv[++*i];
}

CLI_API int cli_unknown(const char *a)
{
    cli_err("unknown option '%s' (-h lists the options)", a);
    return CLI_USAGE;
}

/* write failures: 0 if everything written to fp reached the file and it closed cleanly */
CLI_API int cli_close(FILE *fp)
{
    int bad = ferror(fp);
    if (fclose(fp) != 0) bad = 1;
    return bad ? -1 : 0;
}

/* write text files through path.tmp and rename on success, so a failed write never leaves a
   truncated file under the final name */
typedef struct cli_file { FILE *fp; char tmp[4200]; const char *path; } cli_file;
CLI_API int cli_file_open(cli_file *f, const char *path)
{
    f->path = path;
    f->fp = NULL;
    if (strlen(path) + 5 > sizeof f->tmp) { errno = ENAMETOOLONG; return -1; }
    snprintf(f->tmp, sizeof f->tmp, "%s.tmp", path);
    f->fp = fopen(f->tmp, "w");
    return f->fp ? 0 : -1;
}
/* 0 on success; -1 with errno set (the temporary file is removed) */
CLI_API int cli_file_commit(cli_file *f)
{
    int e;
    if (!f->fp) return -1;
    if (cli_close(f->fp) != 0) { e = errno ? errno : EIO; remove(f->tmp); f->fp = NULL; errno = e; return -1; }
    f->fp = NULL;
    if (rename(f->tmp, f->path) != 0) { e = errno; remove(f->tmp); errno = e; return -1; }
    return 0;
}
CLI_API void cli_file_abort(cli_file *f)
{
    if (f->fp) { fclose(f->fp); remove(f->tmp); f->fp = NULL; }
}

/* Interrupts: SIGINT and SIGTERM set *stop; the run stops at its next safe point, keeps its
   checkpoint and exits 130. sigaction, not signal(): under strict C99 with _POSIX_C_SOURCE,
   glibc's signal() has System V semantics (the handler is reset on delivery), and a sender that
   signals both the process and its process group delivers two (coreutils timeout does): the
   second then killed the run before it wrote its state. A repeat within a second of the first is
   taken as such a duplicate and ignored; a later one (a second Ctrl-C) kills at once. */
CLI_API volatile int *cli_stop_flag;
CLI_API volatile sig_atomic_t cli_stop_seen;
CLI_API volatile time_t cli_stop_time;
CLI_API void cli_on_interrupt(int sig)
{
    time_t now = time(NULL);
    if (cli_stop_seen && now - cli_stop_time > 1) {
        signal(sig, SIG_DFL);
        raise(sig);
        return;
    }
    if (!cli_stop_seen) cli_stop_time = now;
    cli_stop_seen = 1;
    if (cli_stop_flag) *cli_stop_flag = 1;
}
CLI_API void cli_catch_interrupts(volatile int *stop)
{
    cli_stop_flag = stop;
#if defined(__unix__) || defined(__APPLE__)
    {
        struct sigaction sa;
        memset(&sa, 0, sizeof sa);
        sa.sa_handler = cli_on_interrupt;
        sigemptyset(&sa.sa_mask);
#ifdef SA_RESTART
        sa.sa_flags = SA_RESTART; /* a write in progress is resumed, not failed with EINTR */
#endif
        sigaction(SIGINT, &sa, NULL);
        sigaction(SIGTERM, &sa, NULL);
    }
#else
    signal(SIGINT, cli_on_interrupt);
    signal(SIGTERM, cli_on_interrupt);
#endif
}

#endif
