/* lce-frames: height-map frames and the dominant wave vectors over time, from a sequence of lce-fem
   checkpoints (or height maps) of one scene, e.g. the coarsening run of scenes/r2_coarsen10.scene.
   Usage: lce-frames [-h] [-o prefix] [--range R] [--first K] [--tile TX TY] scene-file input...
   Each input is an lce-fem checkpoint (<out>.ckpt, copied aside at intervals: see
   scripts/coarsen_frames.sh) or an lce-fem height map (*.csv, "x,y,z" rows). For frame K it writes
   <prefix>_K.png (height minus its mean, in units of the thickness t, colour range -R..R; row 0 at
   the top, +y up) and appends a row to <prefix>_waves.csv:
     frame,input,step,amplitude_over_t,rms_over_t,mx1,my1,wavelength1_over_t,angle1_deg,power1,
     mx2,my2,wavelength2_over_t,angle2_deg,power2,a1_over_t,a2_over_t,curvature_max_t,
     curvature_t2_t,curvature_t4_t,curvature_t8_t
   (the two strongest Fourier modes, k = 2 pi (mx/Lx, my/Ly), angle to n0; a1 = Lx/|mx1|,
   a2 = Ly/|my1|, the unit cell of a cross-hatch (mx1, +-my1), empty when mx1 or my1 is 0;
   the largest surface curvature times t, lce_fem_surface_curvature, for checkpoint inputs, and
   at the pattern's scale, lce_fem_surface_curvature_smooth with wavelengths > t/2, t/4, t/8).
   The PNG has axes in units of t, a colour bar of height/t and the director n0.
   --tile TX TY repeats the periodic height map TX x TY times in the PNG (e.g. an optimum unit cell
   shown over a larger area).
   Exit status: 0 ok, 1 bad input, 2 usage, 3 I/O. */
#define _POSIX_C_SOURCE 200809L
#ifndef LCE_LINKED /* make links one shared build of the implementation, build/lce.o */
#define LCE_IMPLEMENTATION
#endif
#include "lce.h"
#include "lce_cli.h"
#include "lce_scene.h"
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <math.h>
#include <errno.h>

static void usage(FILE *fp)
{
    fprintf(fp, "usage: lce-frames [-h] [-o prefix] [--range R] [--first K] [--tile TX TY] scene-file input...\n"
                "  inputs: lce-fem checkpoints of the scene's mesh, or its height maps (*.csv)\n"
                "  -o PREFIX   output prefix (default: the scene's out, + \"_frame\")\n"
                "  --range R   colour range -R..R of height/t (default 0: the range of the first input), > 0\n"
                "  --first K   number of the first frame (default 1), 0..99999999\n"
                "  --tile TX TY  repeat the periodic map TX x TY times in the PNG (default 1 1), 1..64\n"
                "  -h          this help\n"
                "Writes <prefix>_<K>.png per input and appends to <prefix>_waves.csv (header if new).\n"
                "Exit: 0 ok, 1 bad input, 2 usage, 3 I/O.\n");
}

static int parse_num(const char *s, double lo, double hi, double *out)
{
    char *end;
    double v;
    if (!s || !*s) return 0;
    errno = 0;
    v = strtod(s, &end);
    if (*end || errno == ERANGE || !(v >= lo && v <= hi)) return 0;
    *out = v;
    return 1;
}

/* height map of an lce-fem *_height.csv on the scene's grid; 0 ok, else an exit code */
static int read_height_csv(const char *path, double *h, int nx, int ny)
{
    FILE *fp = fopen(path, "r");
    char line[512];
    long n = 0, ln = 0;
    if (!fp) { fprintf(stderr, "lce-frames: cannot open %s\n", path); return 1; }
    while (fgets(line, sizeof line, fp)) {
        double x, y, z;
        ln++;
        if (line[0] == '#' || !strncmp(line, "x,y,z", 5) || line[0] == '\n') continue;
        if (sscanf(line, "%lf,%lf,%lf", &x, &y, &z) != 3 || !(z == z)) {
            fprintf(stderr, "lce-frames: %s:%ld: expected 'x,y,z'\n", path, ln); fclose(fp); return 1;
        }
        if (n >= (long)nx * ny) { fprintf(stderr, "lce-frames: %s: more than the scene's %d x %d points\n", path, nx, ny); fclose(fp); return 1; }
        h[n++] = z;
    }
    fclose(fp);
    if (n != (long)nx * ny) { fprintf(stderr, "lce-frames: %s: %ld points, the scene has %d x %d\n", path, n, nx, ny); return 1; }
    return 0;
}

int main(int argc, char **argv)
{
    const char *scene = NULL, *prefix = NULL;
    char err[1400], pre[1100], path[1200];
    double range = 0, first = 1, tx = 1, ty = 1;
    int a, nin = 0, rc = 0, k;
    char **in = (char **)calloc((size_t)argc, sizeof(char *));
    scene_t sc;
    lce_fem_mesh_options_t mo;
    lce_fem_t fem;
    double *h, *img;
    FILE *csv;
    if (!in) return 3;
    for (a = 1; a < argc; a++) {
        if (!strcmp(argv[a], "-h") || !strcmp(argv[a], "--help")) { usage(stdout); free(in); return 0; }
        else if (!strcmp(argv[a], "-o") && a + 1 < argc) prefix = argv[++a];
        else if (!strcmp(argv[a], "--range") && a + 1 < argc) {
            if (!parse_num(argv[++a], 1e-12, 1e6, &range)) { fprintf(stderr, "lce-frames: --range '%s': a number > 0\n", argv[a]); free(in); return 2; }
        } else if (!strcmp(argv[a], "--first") && a + 1 < argc) {
            if (!parse_num(argv[++a], 0, 99999999, &first) || first != floor(first)) { fprintf(stderr, "lce-frames: --first '%s': an integer in 0..99999999\n", argv[a]); free(in); return 2; }
        } else if (!strcmp(argv[a], "--tile") && a + 2 < argc) {
            if (!parse_num(argv[a + 1], 1, 64, &tx) || !parse_num(argv[a + 2], 1, 64, &ty) || tx != floor(tx) || ty != floor(ty)) {
                fprintf(stderr, "lce-frames: --tile '%s' '%s': two integers in 1..64\n", argv[a + 1], argv[a + 2]); free(in); return 2;
            }
            a += 2;
        } else if (argv[a][0] == '-') { fprintf(stderr, "lce-frames: unknown option or missing value '%s' (-h for help)\n", argv[a]); free(in); return 2; }
        else if (!scene) scene = argv[a];
        else in[nin++] = argv[a];
    }
    if (!scene || nin == 0) { usage(stderr); free(in); return 2; }
    if (scene_load(&sc, scene, err, sizeof err) != CLI_OK) { fprintf(stderr, "lce-frames: %s\n", err); free(in); return 1; }
    mo = scene_mesh_options(&sc);
    snprintf(pre, sizeof pre, "%.1000s%s", prefix ? prefix : sc.out, prefix ? "" : "_frame");
    if (lce_fem_create(&fem, &mo) != LCE_OK) { fprintf(stderr, "lce-frames: cannot create the mesh\n"); free(in); return 3; }
    h = (double *)malloc((1 + (size_t)tx * (size_t)ty) * (size_t)fem.nx * fem.ny * sizeof(double));
    if (!h) { lce_fem_free(&fem); free(in); return 3; }
    img = h + (size_t)fem.nx * fem.ny;
    snprintf(path, sizeof path, "%s_waves.csv", pre);
    csv = fopen(path, "r");
    if (csv) { fclose(csv); csv = fopen(path, "a"); }
    else if ((csv = fopen(path, "w")) != NULL)
        fprintf(csv, "frame,input,step,amplitude_over_t,rms_over_t,mx1,my1,wavelength1_over_t,angle1_deg,power1,"
                     "mx2,my2,wavelength2_over_t,angle2_deg,power2,a1_over_t,a2_over_t,curvature_max_t,curvature_t2_t,curvature_t4_t,curvature_t8_t\n");
    if (!csv) { fprintf(stderr, "lce-frames: cannot write %s\n", path); free(h); lce_fem_free(&fem); free(in); return 3; }
    for (k = 0; k < nin && !rc; k++) {
        size_t len = strlen(in[k]);
        long step = -1, q, n = (long)fem.nx * fem.ny;
        double mean = 0, t = fem.L[2];
        lce_fem_pattern_t pat;
        int i, j, scale;
        if (len > 4 && !strcmp(in[k] + len - 4, ".csv")) rc = read_height_csv(in[k], h, fem.nx, fem.ny);
        else {
            double ex[8];
            int nex = 0;
            lce_result r = lce_fem_load(&fem, in[k], ex, 8, &nex);
            if (r != LCE_OK) {
                fprintf(stderr, "lce-frames: %s: %s (a checkpoint of this scene's mesh?)\n", in[k], lce_result_string(r));
                rc = r == LCE_ERR_IO ? 3 : 1; break;
            }
            step = fem.steps + (nex >= 4 ? (long)ex[3] : 0); /* this stage's steps + the earlier stages' */
            lce_fem_height(&fem, h);
        }
        if (rc) break;
        for (q = 0; q < n; q++) mean += h[q];
        mean /= n;
        lce_fem_pattern(&pat, h, fem.nx, fem.ny, fem.L[0], fem.L[1], sc.n0);
        if (range <= 0) range = pat.amplitude > 0 ? 0.5 * pat.amplitude / t * 1.2 : 1e-3;
        {
            int W = fem.nx * (int)tx, H = fem.ny * (int)ty;
            lce_image_map_t mp;
            char title[160];
            memset(&mp, 0, sizeof mp);
            for (j = 0; j < H; j++)   /* row 0 at the bottom (y up) */
                for (i = 0; i < W; i++) img[i + (long)W * j] = (h[i % fem.nx + (long)fem.nx * (j % fem.ny)] - mean) / t;
            scale = 600 / (W > H ? W : H);
            snprintf(path, sizeof path, "%s_%04d.png", pre, (int)first + k);
            if (tx * ty > 1) snprintf(title, sizeof title, "height, %dx%d cells of %.3gt x %.3gt", (int)tx, (int)ty, fem.L[0] / t, fem.L[1] / t);
            else if (step >= 0) snprintf(title, sizeof title, "height, step %ld", step);
            else snprintf(title, sizeof title, "height");
            mp.v = img; mp.nx = W; mp.ny = H;
            mp.x0 = 0; mp.x1 = tx * fem.L[0] / t; mp.y0 = 0; mp.y1 = ty * fem.L[1] / t;
            mp.vmin = -range; mp.vmax = range;
            mp.title = title; mp.xlabel = "x / t"; mp.ylabel = "y / t"; mp.vlabel = "height / t";
            mp.arrow[0] = sc.n0[0]; mp.arrow[1] = sc.n0[1]; mp.arrow_label = "director n0";
            mp.scale = scale < 1 ? 1 : scale;
            if (lce_png_write_map(path, &mp) != LCE_OK) {
                fprintf(stderr, "lce-frames: cannot write %s\n", path); rc = 3; break;
            }
        }
        fprintf(csv, "%d,%s,%ld,%.6f,%.6f", (int)first + k, in[k], step, pat.amplitude / t, pat.rms / t);
        for (i = 0; i < 2; i++)
            fprintf(csv, ",%d,%d,%.5f,%.2f,%.4e", pat.mode[i].mx, pat.mode[i].my,
                    pat.mode[i].power > 0 ? pat.mode[i].wavelength / t : 0.0, pat.mode[i].angle, pat.mode[i].power);
        if (pat.mode[0].mx && pat.mode[0].my)
            fprintf(csv, ",%.5f,%.5f", fem.L[0] / abs(pat.mode[0].mx) / t, fem.L[1] / abs(pat.mode[0].my) / t);
        else fprintf(csv, ",,");
        if (step >= 0) /* needs the full state */
            fprintf(csv, ",%.4f,%.4f,%.4f,%.4f\n", lce_fem_surface_curvature(&fem, NULL) * t, lce_fem_surface_curvature_smooth(&fem, t / 2, NULL) * t,
                    lce_fem_surface_curvature_smooth(&fem, t / 4, NULL) * t, lce_fem_surface_curvature_smooth(&fem, t / 8, NULL) * t);
        else fprintf(csv, ",,,,\n");
        printf("frame %d: %s step %ld amplitude/t %.4f mode (%d, %d) wavelength/t %.4f angle %.1f deg -> %s (colour -%g..%g t)\n", (int)first + k,
               in[k], step, pat.amplitude / t, pat.mode[0].mx, pat.mode[0].my, pat.mode[0].wavelength / t, pat.mode[0].angle, path, range, range);
    }
    if (fclose(csv) != 0 && !rc) { fprintf(stderr, "lce-frames: cannot write the waves file\n"); rc = 3; }
    free(h); lce_fem_free(&fem); free(in);
    return rc;
}
