/* Helpers for tests that run the drivers (bin/lce-*) as a user would: each command runs in a
   fresh temporary directory (mkdtemp) with its stdout and stderr captured there, under
   `timeout` when it exists (a hang is exit 124), with the sanitizers told to exit 99 so a leak
   or an error under make SAN=1 never passes as a documented exit code. */
#ifndef LCE_TEST_DRV_H
#define LCE_TEST_DRV_H
#define _POSIX_C_SOURCE 200809L
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

static char drv_dir[512];     /* the temporary directory */
static char drv_bin[1100];    /* absolute path of bin/ */
static char drv_root[1000];   /* absolute path of the repository */
static int drv_have_timeout = 0;

static int drv_setup(void)
{
    const char *tmp = getenv("TMPDIR");
    if (!getcwd(drv_root, sizeof drv_root - 8)) return -1;
    snprintf(drv_bin, sizeof drv_bin, "%s/bin", drv_root);
    snprintf(drv_dir, sizeof drv_dir, "%s/lce_drv_XXXXXX", tmp && *tmp ? tmp : "/tmp");
    if (!mkdtemp(drv_dir)) return -1;
    drv_have_timeout = system("command -v timeout > /dev/null 2>&1") == 0;
    setenv("ASAN_OPTIONS", "exitcode=99:detect_leaks=1", 1);
    setenv("UBSAN_OPTIONS", "halt_on_error=1:exitcode=98:print_stacktrace=1", 1);
    setenv("LSAN_OPTIONS", "exitcode=99", 1);
    return 0;
}

static void drv_cleanup(void)
{
    char cmd[700];
    if (!drv_dir[0]) return;
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", drv_dir);
    if (system(cmd) != 0) fprintf(stderr, "could not remove %s\n", drv_dir);
}

/* write a file in the temporary directory (n bytes; n < 0: strlen) */
static void drv_put(const char *name, const char *text, long n)
{
    char path[1024];
    FILE *fp;
    snprintf(path, sizeof path, "%s/%s", drv_dir, name);
    fp = fopen(path, "wb");
    if (!fp) { perror(path); return; }
    fwrite(text, 1, n < 0 ? strlen(text) : (size_t)n, fp);
    fclose(fp);
}

/* run a shell command in the temporary directory, "$B" naming bin/; returns the exit status
   (128 + signal if killed, 124 a timeout) */
static int drv_run(const char *fmt, ...)
{
    char cmd[8192], body[6000];
    va_list ap;
    int rc;
    va_start(ap, fmt);
    vsnprintf(body, sizeof body, fmt, ap);
    va_end(ap);
    snprintf(cmd, sizeof cmd, "cd '%s' && B='%s' && export B && %s sh -c '%s' > out.txt 2> err.txt", drv_dir, drv_bin,
             drv_have_timeout ? "timeout 60" : "", body);
    rc = system(cmd);
    if (rc == -1) return -1;
    if (WIFSIGNALED(rc)) return 128 + WTERMSIG(rc);
    return WEXITSTATUS(rc);
}

static long drv_read(const char *name, char *buf, long n)
{
    char path[1024];
    FILE *fp;
    long k;
    snprintf(path, sizeof path, "%s/%s", drv_dir, name);
    fp = fopen(path, "rb");
    buf[0] = 0;
    if (!fp) return -1;
    k = (long)fread(buf, 1, (size_t)n - 1, fp);
    buf[k] = 0;
    fclose(fp);
    return k;
}

static int drv_has(const char *name, const char *needle)
{
    static char buf[1 << 16];
    if (drv_read(name, buf, sizeof buf) < 0) return 0;
    return strstr(buf, needle) != NULL;
}

/* the value after `key` on the first line of file `name` that starts with `line` (a log's stage
   line): 1 and the word in out, else 0 */
#if defined(__GNUC__)
__attribute__((unused))
#endif
static int drv_field(const char *name, const char *line, const char *key, char *out, size_t n)
{
    static char buf[1 << 16];
    const char *p = buf, *k, *e;
    size_t ll = strlen(line), m;
    out[0] = 0;
    if (drv_read(name, buf, sizeof buf) < 0) return 0;
    while (*p && strncmp(p, line, ll)) { p = strchr(p, '\n'); if (!p) return 0; p++; }
    if (!*p) return 0;
    e = strchr(p, '\n'); if (!e) e = p + strlen(p);
    k = strstr(p, key);
    if (!k || k >= e) return 0;
    k += strlen(key);
    for (m = 0; k + m < e && k[m] != ' ' && m + 1 < n; m++) out[m] = k[m];
    out[m] = 0;
    return m > 0;
}

/* a sanitizer report in the last stderr */
static int drv_sanitizer(void)
{
    return drv_has("err.txt", "Sanitizer") || drv_has("err.txt", "runtime error:");
}

#if defined(__GNUC__)
__attribute__((unused))
#endif
static int drv_exists(const char *name)
{
    char path[1024];
    struct stat st;
    snprintf(path, sizeof path, "%s/%s", drv_dir, name);
    return stat(path, &st) == 0;
}
#endif
