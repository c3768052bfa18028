/* lce.h - v0.12.0 - liquid crystal elastomer mechanics in one file - MIT or public domain (see end)

   Energies and stresses of neo-Hookean and nematic (liquid crystal) elastomers, their
   microstructural relaxation by rank-1 and rank-2 laminates, explicit tetrahedral finite
   elements for a clamped slab, and the linear (Biot-type) stability of a half-space.
   The method is that of Barnes, Feng & Biggins, "Surface instability in a nematic elastomer"
   (main text and Supplement, cited below as "SI"). Equation references such as "SI (S9)" point
   at that Supplement's equations in order of appearance.

   USAGE
     In exactly one C or C++ file:
         #define LCE_IMPLEMENTATION
         #include "lce.h"
     Everywhere else just #include "lce.h". Link with -lm. Compile with -fopenmp to run the
     finite-element assembly and the table builder in parallel (optional).

   TABLE OF CONTENTS (sections in this order, declarations first, then implementation; each
   routine's contract sits at its declaration, its method and tolerances at its implementation)
     1. Config, results, utilities       lce_result_string, lce_rng_seed/u64/uniform/normal/split,
                                         lce_wall_seconds, lce_fnv1a
     2. 3x3 algebra                      lce_m3_mul/mul_tn/mul_nt/det/inv/cof/outer/rot_axis/spont, lce_v3_dot ...
     3. Eigen-solvers                    lce_eig3_sym (robust), lce_eig3_sym_fast, lce_svd3, lce_polar;
                                         (private) complex Schur form and LU of the stability pencil
     4. Energies and stresses            lce_material_t, lce_law_energy, lce_law_pk1, lce_law_cauchy,
                                         lce_nh_eval, lce_nh_spont_eval, lce_ideal_eval, lce_ni_eval
     5. Optimisers                       lce_cg_minimize (PR+ CG, strong Wolfe, box bounds),
                                         lce_sa_minimize (seeded annealing), lce_newton_polish
     6. Laminates                        lce_lam1_energy, lce_lam2_energy (analytic gradients),
                                         lce_lam_dirs, lce_lam2_variants, lce_lam2_order; the minimisers
     7. Invariants and tables            7.1 lce_inv_decompose; 7.2-7.3 lce_tab_eval (interpolated),
                                         lce_tab_exact (re-minimised), lce_tab_material; 7.4
                                         lce_tab_build/merge; 7.5 lce_tab_save/load; 7.6 the smooth,
                                         variational evaluator lce_tab_smooth_fit/eval/material
     8. Finite elements                  8.1 lce_fem_create, lce_fem_interpolate (mesh
                                         sequencing); 8.2 lce_fem_forces; 8.3 lce_fem_relax
                                         (damped dynamics, FIRE, static: lce_fem_minimize;
                                         is it a minimum: lce_fem_lowest_mode); 8.4
                                         lce_fem_height, lce_fem_pattern; 8.5 lce_fem_write_vtk,
                                         lce_fem_save/load, lce_fem_checkpoint_mesh
     9. Linear stability                 lce_stab_base_state, lce_stab_moduli, lce_stab_relaxed_moduli,
                                         lce_stab_eval, lce_stab_impedance, lce_stab_sweep, lce_stab_find
    10. Output                           lce_svg_plot_write, lce_png_write_rgb, lce_png_write_map,
                                         lce_png_write_field, lce_colormap

   COMPILE-TIME OPTIONS
     #define LCE_STATIC          make every function static (private to one translation unit)
     #define LCE_MALLOC(sz)      \
     #define LCE_REALLOC(p,sz)    > override all three or none (default: malloc, realloc, free)
     #define LCE_FREE(p)         /
     #define LCE_ASSERT(x)       default: assert(x)

   CONVENTIONS OF THE API
     Reals are double. A 3x3 tensor is double[9], row-major: A[3*i+j] = A_ij. Vectors double[3].
     Argument order: the algebra kernels (lce_m3_*, lce_v3_*) and routines whose one job is to fill
     a result (lce_*_create/load, lce_stab_*, lce_fem_pattern, lce_law_cauchy) take the output
     first; evaluations on a subject (a material, table, mesh, matrix) take the subject first, then
     its inputs, then the outputs (lce_law_pk1(m, F, &W, P, n), lce_fem_forces(fem, m, u, f, &E));
     save takes the object then the path, file writers the path first. Inputs are const; kernels
     allow out to alias inputs. Objects live from lce_X_create to lce_X_free; options structs
     come from lce_X_options_default(); error buffers are (char *err, size_t errsize).
     Deformation gradient F (the paper writes Lambda), PK1 stress P_ij = dW/dF_ij, Cauchy stress
     sigma = J^-1 P F^T. (a (x) b)_ij = a_i b_j. Functions that can fail return lce_result
     (LCE_OK = 0); the library never prints and never exits.

   NUMERICAL NOTES
     - Eigen-solver: lce_eig3_sym is cyclic Jacobi on the deviator (shifted by tr/3 and scaled),
       so equal and nearly equal eigenvalues, the identity and any scale are handled without loss:
       residual |A v - l v| <= 1e-15 |A| and orthonormality <= 1e-15 measured on the hard cases
       (stated bound 8 eps); eigenvalue splitting of C = F^T F at F = I + 1e-5 R accurate to
       1e-11 of the spread. lce_eig3_sym_fast is the analytic (trigonometric) solution on the
       deviator with eigenvectors from cross products; its vectors lose accuracy as eps/gap, so it
       falls back to Jacobi when a relative eigenvalue gap is below 1e-2. Same bounds as Jacobi.
     - Near-incompressible wrapper: W(F J^-1/3) + B/2 (J-1)^2 is defined for J > 0 only. J <= 0
       (an inverted element) returns LCE_ERR_INVERTED; the energy is never extended to J <= 0.
       The FEM applies the bulk term per node (section 8) to avoid volumetric locking.
     - Director laws (W_I, W_NI): the director is the extreme eigenvector of a symmetric matrix; at
       an eigenvalue crossing the energy has a kink, the stress returned is the one-sided limit for
       the eigenvector the solver picked (finite, never NaN).
     - Tables (section 7): the L1 coordinate is t = log(L1 L3^2) / (1.5 log L3) in [0, 1] (the
       admissible L1 lies in [L3^-2, L3^-1/2]). Evaluation: LCE_TAB_SMOOTH when a fitted spline
       sits beside the table (a C1 spline of W over smooth invariants of the isochoric C with n0,
       no eigen-solve; its stress is exactly dW/dF, continuous everywhere; out of range its C1
       continuation, counted), else cubic (stress interpolated separately from the variants'
       volume-average stress, not the derivative of the energy) or linear; outside a table's
       range the cubic and linear routes re-minimise exactly by default, counted by
       lce_tab_out_of_range.
     - Explicit time step (section 8): dt = c h sqrt(rho / (B + 4 mu_eff / 3)), h the smallest
       mesh spacing, mu_eff = mu max(lambda_s, lambda_s^-2) the stiffest shear modulus of the
       laws here, c = 0.5 by default (the undamped integrator is stable to c = 1.0 on this mesh).
     - Static solver (section 8.3b): L-BFGS on the energy, preconditioned by the homogeneous
       slab's linearised stiffness (FFT in x, y, banded Cholesky in z), or by the exact tangent
       (forward differences, step 1e-7 h; in 3D on the y-invariant fields, or on the first
       tangent_modes y-Fourier modes); an inverted trial is
       a rejected step; converged on the same force residual as the dynamics.
     - Stability of an equilibrium (section 8.3b, lce_fem_lowest_mode): LOBPCG on K x = lambda M x,
       K v by central differences of the forces (step 1e-5 h); its Rayleigh quotient bounds the
       lowest eigenvalue from above, so lambda < 0 proves a saddle; stopped when the residual
       bound is below tol max(|lambda|, 1e-3 mu/t^2).
     - Stability (section 9): moduli by central differences of the stress (step h, error ~h^2);
       stability from the surface impedance built on an orthonormal basis of the decaying
       invariant subspace (no eigenvectors, so repeated roots are safe). Moduli below 1e-10 count
       as zero; roots with |q| > 1e5 as infinite. Index convention F_ij = delta_ij + du_i/dX_j.
     - -ffast-math voids every tolerance stated here.

   VERSION HISTORY
     0.12.0 The measured Fourier blocks kept across calls (fourier_keep, fourier_material: the
            blocks of a nearby material serve; a resumed state measures them again uncounted).
     0.11.0 The static solver tests its start before it builds a preconditioner: a converged
            start costs one evaluation (a stage presolved on a thinner slab, lce-fem's
            presolve = y-mean).
     0.10.1 The static solver per iteration: Bluestein's FFTs without bit reversal, two radix-2
            stages per pass; the L-BFGS two-loop in parallel (fixed chunks, bitwise
            thread-independent); a stalled residual's time left is unknown, not zero.
     0.10.0 The Fourier preconditioner's blocks measured (fourier_measured: the flat slab's
            stiffness stencil by force differences; exact on the Kuhn split).
     0.9.0  Stability of an equilibrium: lce_fem_lowest_mode (LOBPCG on K x = lambda M x, K v by
            force differences): a saddle that a static solve converged onto is seen.
     0.8.0  Mesh sequencing: lce_fem_interpolate (a state carried to another mesh of the slab),
            lce_fem_checkpoint_mesh.
     0.7.0  The smooth law's fit samples the soft valley (extra_soft) and no longer depends on a
            fit beside the table; data/r2_ls2_a0.05.lces refitted.
     0.6.0  The tangent preconditioner on the y-Fourier modes (tangent_modes; complex band
            Cholesky per mode); its default (one mode) as in 0.5.0.
     0.5.0  The static solver's exact tangent preconditioner (precond = 5; in 3D on the
            y-invariant fields with the Fourier one on the rest).
     0.4.0  Self-contact of the free top surface (8.2b); the smooth relaxed law's one-pass bulk
            wrapper.
     0.3.2  lce_fem_surface_curvature_smooth (the surface's curvature at the pattern's scale).
     0.3.1  lce_fem_perturb_wave (seeded surface waves); the Fourier preconditioner transforms
            half the spectrum and batches its FFTs (same results, ~1.35x cheaper).
     0.3.0  vol_element: a fraction of the bulk term per element (the element-volume modes of
            the nodal term with relaxed laws, 8.2); etol, the static solver's energy test;
            lce_fem_surface_curvature.
     0.2.0  lce.h is the only source; API block of short contracts; smooth variational relaxed
            law (7.6); static solver (8.3b); compressed, annotated PNG; atomic writers;
            little-endian files; the scene moves to the lce-fem driver (see README changelog).
     0.1.0  first release: core, relaxation tables, finite elements, stability.
*/
/* Feature macros, before any system header. Under strict -std=c99 glibc and the BSDs hide POSIX (clock_gettime, stat) unless a feature macro is
   set before the first system header; in GNU/default modes they are visible already, and defining
   _POSIX_C_SOURCE there would hide extensions the user's own code may rely on (M_PI), so the macro is
   set only under __STRICT_ANSI__ and only in the translation unit that compiles the implementation.
   If the user includes a system header before lce.h, the macro comes too late: the code below then
   detects what is missing (CLOCK_MONOTONIC, S_ISREG) and falls back, it never fails to compile. */
#if defined(LCE_IMPLEMENTATION) && defined(__STRICT_ANSI__) && !defined(_POSIX_C_SOURCE) && \
    !defined(_XOPEN_SOURCE) && !defined(_GNU_SOURCE) && (defined(__unix__) || defined(__APPLE__))
#define _POSIX_C_SOURCE 200112L
#endif
#ifndef LCE_H
#define LCE_H

#define LCE_VERSION_MAJOR 0
#define LCE_VERSION_MINOR 12
#define LCE_VERSION_PATCH 0
#define LCE_VERSION_STRING "0.12.0"

#include <stddef.h>
#include <stdint.h>

#ifdef LCE_STATIC
#if defined(__GNUC__) || defined(__clang__)
#define LCEDEF static __attribute__((unused)) /* a program need not call every function */
#else
#define LCEDEF static
#endif
#else
#ifdef __cplusplus
#define LCEDEF extern "C"
#else
#define LCEDEF extern
#endif
#endif

/* ======================================================================================
   1. CONFIG, RESULTS, RANDOM NUMBERS
   ====================================================================================== */

typedef enum lce_result {
    LCE_OK = 0,
    LCE_ERR_ARGS,      /* an argument is out of its documented domain (NaN, negative size, ...) */
    LCE_ERR_NOMEM,     /* allocation failed */
    LCE_ERR_NOCONV,    /* an iteration did not reach its tolerance (result is the last iterate) */
    LCE_ERR_INVERTED,  /* det F <= 0 where the law needs J > 0 */
    LCE_ERR_RANGE,     /* a value is outside a table or a law's range */
    LCE_ERR_IO,        /* file could not be opened, read or written */
    LCE_ERR_FORMAT,    /* file content is malformed, truncated, corrupt or mismatched */
    LCE_ERR_NAN,       /* a non-finite number appeared */
    LCE_ERR_INTERRUPTED /* stopped on request (signal); state is consistent */
} lce_result;

LCEDEF const char *lce_result_string(lce_result r);

/* xoshiro256** seeded by splitmix64: the same seed gives the same stream on every machine. */
typedef struct lce_rng { uint64_t s[4]; } lce_rng_t;
LCEDEF void     lce_rng_seed(lce_rng_t *r, uint64_t seed);
LCEDEF uint64_t lce_rng_u64(lce_rng_t *r);
LCEDEF double   lce_rng_uniform(lce_rng_t *r);          /* in [0, 1) with 53 random bits */
LCEDEF double   lce_rng_normal(lce_rng_t *r);           /* standard normal (Box-Muller) */
/* lce_rng_split: an independent stream for parallel work item k (a fresh seed mixed with k). */
LCEDEF void     lce_rng_split(lce_rng_t *out, uint64_t seed, uint64_t k);

/* Small utilities shared by the library and its drivers. */
LCEDEF double   lce_wall_seconds(void);     /* monotonic wall clock [s] (see implementation) */
#define LCE_FNV1A_INIT 0xCBF29CE484222325ull
LCEDEF uint64_t lce_fnv1a(uint64_t h, const void *data, size_t n);  /* 64-bit FNV-1a */

/* ======================================================================================
   2. 3x3 ALGEBRA
   Row-major double[9]; out may alias any input (results go through a temporary).
   ====================================================================================== */
LCEDEF void   lce_m3_identity(double out[9]);
LCEDEF void   lce_m3_copy(double out[9], const double a[9]);
LCEDEF void   lce_m3_transpose(double out[9], const double a[9]);
LCEDEF void   lce_m3_mul(double out[9], const double a[9], const double b[9]);    /* a b     */
LCEDEF void   lce_m3_mul_tn(double out[9], const double a[9], const double b[9]); /* a^T b   */
LCEDEF void   lce_m3_mul_nt(double out[9], const double a[9], const double b[9]); /* a b^T   */
LCEDEF void   lce_m3_add(double out[9], const double a[9], const double b[9]);
LCEDEF void   lce_m3_sub(double out[9], const double a[9], const double b[9]);
LCEDEF void   lce_m3_scale(double out[9], const double a[9], double s);
LCEDEF void   lce_m3_axpy(double y[9], double s, const double x[9]);               /* y += s x */
LCEDEF double lce_m3_det(const double a[9]);
LCEDEF double lce_m3_trace(const double a[9]);
LCEDEF double lce_m3_ddot(const double a[9], const double b[9]);                  /* a_ij b_ij */
LCEDEF double lce_m3_norm(const double a[9]);                                    /* Frobenius */
LCEDEF void   lce_m3_cof(double out[9], const double a[9]);     /* cofactor = det(a) a^-T, any a */
/* inverse; returns det(a). If det == 0, out is left unchanged and 0 is returned. */
LCEDEF double lce_m3_inv(double out[9], const double a[9]);
LCEDEF void   lce_m3_outer(double out[9], const double a[3], const double b[3]); /* a (x) b */
LCEDEF void   lce_m3_mv(double out[3], const double a[9], const double v[3]);    /* a v     */
LCEDEF void   lce_m3_mtv(double out[3], const double a[9], const double v[3]);   /* a^T v   */
/* rotation by angle (radians, right-handed) about the unit axis (Rodrigues) */
LCEDEF void   lce_m3_rot_axis(double out[9], const double axis[3], double angle);
/* uniformly distributed random rotation (Haar measure, from a random unit quaternion) */
LCEDEF void   lce_m3_rot_random(double out[9], lce_rng_t *rng);
/* Ls(n) = l n(x)n + l^-1/2 (I - n(x)n): the spontaneous elongation along unit n (paper eq. 1) */
LCEDEF void   lce_m3_spont(double out[9], const double n[3], double l);
LCEDEF double lce_v3_dot(const double a[3], const double b[3]);
LCEDEF void   lce_v3_cross(double out[3], const double a[3], const double b[3]);
LCEDEF double lce_v3_norm(const double a[3]);
LCEDEF double lce_v3_normalize(double v[3]);                 /* returns the old norm */
/* lce_m3_isfinite: 1 if all nine entries are finite */
LCEDEF int    lce_m3_isfinite(const double a[9]);


/* ======================================================================================
   3. SYMMETRIC EIGEN-SOLVER, SVD, POLAR DECOMPOSITION
   ====================================================================================== */
/* lce_eig3_sym: A = V diag(w) V^T for symmetric A (upper triangle read), w ascending, V a rotation
   (column k the eigenvector of w[k]). Robust (cyclic Jacobi on the scaled deviator): residual and
   orthonormality <= 8 eps, equal eigenvalues and any scale safe. LCE_ERR_NAN for non-finite A. */
LCEDEF lce_result lce_eig3_sym(const double A[9], double w[3], double V[9]);
/* lce_eig3_sym_fast: same contract and accuracy, analytic roots; falls back to lce_eig3_sym when
   an eigenvalue gap is below 1e-2 |dev A| (*fallback = 1; fallback may be NULL). */
LCEDEF lce_result lce_eig3_sym_fast(const double A[9], double w[3], double V[9], int *fallback);
/* lce_svd3: F = U diag(s) V^T with s ascending in magnitude, U, V rotations (det +1). For
     det F < 0, s[0] is negative (the reflection is carried by the smallest stretch). The smallest
     stretch is computed as det F / (s1 s2), keeping its relative accuracy at large anisotropy. */
LCEDEF lce_result lce_svd3(const double F[9], double U[9], double s[3], double V[9]);
/* lce_polar: F = R U with R a rotation, U symmetric positive definite (requires det F > 0). */
LCEDEF lce_result lce_polar(const double F[9], double R[9], double Ustretch[9]);


/* ======================================================================================
   4. ENERGIES AND STRESSES
   Shear modulus mu; lambda_s the spontaneous elongation; alpha the non-ideality (imprinting).
   Laws are written for incompressible F (det F = 1, the paper's form); a material with
   bulk > 0 wraps any of them as W(F J^-1/3) + B/2 (J-1)^2, SI (S3), the FEM form.
   ====================================================================================== */
typedef enum lce_law_kind {
    LCE_LAW_NH = 0,      /* W_NH = mu/2 tr(F F^T) (no -3mu/2 offset; the paper's FEM form subtracts it) */
    LCE_LAW_NH_SPONT,    /* W_NH(F Ls^-1(n0)) = mu/2 tr(F Ls^-2 F^T): rubber elongating along fixed n0 */
    LCE_LAW_IDEAL,       /* W_I = min_n W_NH(Ls^-1(n) F) = mu/2 (ls L1^2 + ls L2^2 + L3^2/ls^2)  (eq. 2) */
    LCE_LAW_NI,          /* W_NI = mu ls/2 (tr F F^T + m1(M)), SI (S9)                                   */
    LCE_LAW_R1,          /* rank-1 relaxed W_NI, tabulated (section 7), via material.relaxed           */
    LCE_LAW_R2,          /* rank-2 relaxed W_NI, tabulated (section 7), via material.relaxed           */
    LCE_LAW_USER         /* any energy given by material.relaxed                                       */
} lce_law_kind;

/* Evaluator of a plugged-in law (relaxed tables, user laws) on an isochoric F: writes W, and P
   (PK1, dW/dF) and n (a director, if meaningful) when non-NULL. Must be thread-safe. */
typedef lce_result (*lce_law_eval_fn)(const void *ctx, const double F[9], double *W, double P[9],
                                      double n[3]);

typedef struct lce_material {
    lce_law_kind law;
    double mu;          /* shear modulus [stress], default 1 */
    double bulk;        /* bulk modulus B [stress]; 0 = no wrapper, law evaluated as written, default 0 */
    double lambda_s;    /* spontaneous elongation, > 0, default 2 */
    double alpha;       /* non-ideality of W_NI (and the tables), >= 0, default 0.05 */
    double f;           /* mixture f W_LCE + (1-f) W_NH for IDEAL/NI/R1/R2/USER, in [0,1], default 1 */
    double n0[3];       /* imprinted director (reference frame), unit, default (1,0,0) */
    lce_law_eval_fn relaxed;  /* for R1/R2/USER: the evaluator, e.g. from lce_tab_material() */
    const void *relaxed_ctx;  /* its context (a table) */
} lce_material_t;

LCEDEF lce_material_t lce_material_default(lce_law_kind law);
/* lce_material_check: LCE_OK, or LCE_ERR_ARGS with *what (may be NULL) naming the bad field */
LCEDEF lce_result lce_material_check(const lce_material_t *m, const char **what);
LCEDEF const char *lce_law_name(lce_law_kind law);                 /* "nh", "nh-spont", ... */
LCEDEF lce_result  lce_law_from_name(const char *name, lce_law_kind *law);
LCEDEF int         lce_law_has_director(const lce_material_t *m);  /* IDEAL, NI (and mixtures) */

/* Energy density only (cheapest). LCE_ERR_INVERTED if bulk > 0 and det F <= 0; LCE_ERR_NAN
   for non-finite F. */
LCEDEF lce_result lce_law_energy(const lce_material_t *m, const double F[9], double *W);
/* Energy, PK1 stress P = dW/dF, and (if n != NULL and the law has one) the director in the
   current frame. P may be NULL (then it is lce_law_energy plus the director). */
LCEDEF lce_result lce_law_pk1(const lce_material_t *m, const double F[9], double *W, double P[9],
                              double n[3]);
/* Cauchy stress sigma = J^-1 P F^T (SI (S6)) */
LCEDEF void lce_law_cauchy(double sigma[9], const double P[9], const double F[9]);

/* Building blocks, incompressible forms as written (no wrapper, no mixture). P, n may be NULL. */
LCEDEF double lce_nh_eval(double mu, const double F[9], double P[9]);
LCEDEF double lce_nh_spont_eval(double mu, double ls, const double n0[3], const double F[9], double P[9]);
/* ideal by director minimisation (n = top eigenvector of F F^T) */
LCEDEF double lce_ideal_eval(double mu, double ls, const double F[9], double P[9], double n[3]);
/* ideal closed form in the principal stretches (any order; sorted inside), eq. (2) */
LCEDEF double lce_ideal_stretches(double mu, double ls, const double stretch[3]);
/* non-ideal, SI (S9): M = (ls^-3 - 1) F F^T + alpha F (I - n0 n0) F^T, n = lowest eigenvector,
   W = mu ls/2 (tr F F^T + m1), P = mu ls (F + (ls^-3-1) n (x) F^T n + alpha n (x) (I-n0n0) F^T n) */
LCEDEF double lce_ni_eval(double mu, double ls, double alpha, const double n0[3], const double F[9],
                          double P[9], double n[3]);


/* ======================================================================================
   5. OPTIMISERS: simulated annealing (global, bounded) and nonlinear conjugate gradients
   Generic: an objective is a function of n reals with an optional analytic gradient.
   Used by the laminate relaxation (sections 6-7) and available to FEM and stability code.
   ====================================================================================== */

/* An objective: returns f(x); writes grad (n values, df/dx_i) when grad != NULL.
   Must not keep x or grad. A non-finite return value is treated as +infinity (rejected). */
typedef double (*lce_objective_fn)(void *ctx, const double *x, double *grad);

/* Statistics of one optimiser run. */
typedef struct lce_opt_stats {
    int iterations;   /* CG: line-search steps taken; SA: temperature levels */
    int evaluations;  /* objective calls (each with gradient for CG, without for SA) */
    int restarts;     /* CG: steepest-descent restarts (bound hit, no descent, failed search) */
    int accepted;     /* SA: accepted moves */
    double f;         /* final (best) objective value */
    double gnorm;     /* CG: inf-norm of the projected gradient at the result; SA: 0 */
    int converged;    /* CG: 1 if gnorm <= gtol or the relative decrease stalled (see ftol) */
} lce_opt_stats_t;

/* ---- nonlinear conjugate gradients ---------------------------------------------------- */
typedef struct lce_cg_options {
    int max_iter;          /* maximum line searches, default 1000 */
    int max_eval;          /* maximum objective+gradient evaluations, default 20000 */
    double gtol;           /* stop when |projected gradient|_inf <= gtol [units of f / x], default 1e-10 */
    double ftol;           /* stop when f decreased by <= ftol (|f| + 1e-300) over 3 successive
                              iterations, default 1e-15 (i.e. at round-off) */
    double c1, c2;         /* strong Wolfe constants (sufficient decrease, curvature), default 1e-4, 0.1 */
    double step0;          /* first trial step as a distance in x (inf-norm), default 0.1 */
    int restart_every;     /* restart with steepest descent every k iterations, 0 = n (default 0) */
    const double *lower;   /* n lower bounds or NULL (unbounded); entries may be -HUGE_VAL */
    const double *upper;   /* n upper bounds or NULL; entries may be +HUGE_VAL */
} lce_cg_options_t;
LCEDEF lce_cg_options_t lce_cg_options_default(void);

/* lce_cg_minimize: local minimum of fn from x (in: start, out: best point), Polak-Ribiere+ CG with
   a strong-Wolfe line search, box bounds by projection. LCE_OK (converged), LCE_ERR_NOCONV (limits
   reached: x is the best iterate), LCE_ERR_NAN (f(start) not finite), LCE_ERR_ARGS, LCE_ERR_NOMEM. */
LCEDEF lce_result lce_cg_minimize(lce_objective_fn fn, void *ctx, int n, double *x,
                                  const lce_cg_options_t *opt, lce_opt_stats_t *stats);

/* ---- simulated annealing ---------------------------------------------------------------- */
typedef struct lce_sa_options {
    int max_eval;          /* objective evaluations (no gradients), default 20000 */
    double t0;             /* initial temperature [units of f]; <= 0: automatic, the standard
                              deviation of f over 10 n random points of the box (default 0) */
    double t_final_ratio;  /* final temperature / t0 (geometric cooling), default 1e-5 */
    int moves_per_temp;    /* moves per temperature level, 0 = 10 n (default 0) */
    double step0;          /* initial move size as a fraction of each box width, default 0.25 */
    const double *lower;   /* n lower bounds, REQUIRED (finite) */
    const double *upper;   /* n upper bounds, REQUIRED (finite) */
    const int *periodic;   /* n flags or NULL: 1 = coordinate wraps (an angle), 0 = reflects */
    uint64_t seed;         /* random seed, default 1; the same seed gives the same run */
} lce_sa_options_t;
LCEDEF lce_sa_options_t lce_sa_options_default(void);

/* lce_sa_minimize: seeded simulated annealing over the box [lower, upper] from x (start_given) or
   a random point; x gets the best point visited. Deterministic, thread-safe if fn is.
   LCE_OK, LCE_ERR_ARGS (no box, n < 1), LCE_ERR_NOMEM. */
LCEDEF lce_result lce_sa_minimize(lce_objective_fn fn, void *ctx, int n, double *x, int start_given,
                                  const lce_sa_options_t *opt, lce_opt_stats_t *stats);


/* ---- Newton polish -------------------------------------------------------------------------- */
/* lce_newton_polish: refine a local minimiser by Newton steps on a finite-difference Hessian of
   the analytic gradient (flat or negative directions left alone); n <= 64. LCE_OK when
   |projected gradient|_inf <= gtol (0 = 1e-13), else LCE_ERR_NOCONV (x the best iterate). */
LCEDEF lce_result lce_newton_polish(lce_objective_fn fn, void *ctx, int n, double *x, const double *lower,
                                    const double *upper, double h, double gtol, int max_iter,
                                    lce_opt_stats_t *stats);


/* ======================================================================================
   6. LAMINATES: first-order (rank-1) and second-order (rank-2) twins, SI "Relaxation"
   Rank-1 and rank-2 laminates of an average deformation L: parameters l, variants, energies
   with exact gradients, and the volume-average stress. Method: implementation section 6.
   ====================================================================================== */

/* parameters of W_NI for lce_lam_ni_fn (ctx) */
typedef struct lce_lam_ni {
    double mu, lambda_s, alpha;  /* as in lce_material_t */
    double n0[3];                /* imprinted director, unit */
} lce_lam_ni_t;
LCEDEF lce_lam_ni_t lce_lam_ni_make(double mu, double lambda_s, double alpha, const double n0[3]);
/* lce_law_eval_fn adapter: W_NI of lce_ni_eval (ctx: const lce_lam_ni_t *) */
LCEDEF lce_result lce_lam_ni_fn(const void *ctx, const double F[9], double *W, double P[9], double n[3]);

/* Directions of l (5 values): m, a^ (unit) and their derivatives (may be NULL):
   dm[0..2] = dm/dn_theta, dm[3..5] = dm/dn_phi; da[0..2], da[3..5], da[6..8] = da^/d(n_theta,
   n_phi, m_phi). */
LCEDEF void lce_lam_dirs(const double l[5], double m[3], double a[3], double dm[6], double da[9]);
/* Inverse map: from a normal m (any length > 0) and shear vector g (its component along m is
   dropped) to l[1..4] = (n_theta, n_phi, m_phi, s) with n_theta in [0, pi], s >= 0;
   l[0] (f) is not touched. At m = +-x (pole) n_phi := 0. */
LCEDEF void lce_lam_from_vectors(double l[5], const double m[3], const double g[3]);
/* S(g, m) = I + c s a^ (x) m for the laminate l (c = 1-f for variant 1, -f for variant 2) */
LCEDEF void lce_lam_shear(double S[9], const double l[5], double c);

/* lce_lam1_energy: rank-1 laminate energy E(L, l) = f W(L1) + (1-f) W(L2).
   grad (5, may be NULL): dE/dl. P (may be NULL): volume-average PK1 f P(L1) + (1-f) P(L2).
   dEdL (may be NULL): dE/dL at fixed l. Returns E, or HUGE_VAL if the inner law fails. */
LCEDEF double lce_lam1_energy(lce_law_eval_fn W, const void *ctx, const double L[9], const double l[5],
                              double grad[5], double P[9], double dEdL[9]);
/* lce_lam2_energy: rank-2 twin energy (15 parameters l2|l11|l12), same outputs (grad: 15). */
LCEDEF double lce_lam2_energy(lce_law_eval_fn W, const void *ctx, const double L[9], const double l[15],
                              double grad[15], double P[9], double dEdL[9]);
/* The four variants of a rank-2 twin: deformations Lv[4*9] (L11, L12, L21, L22) and their volume
   fractions vf[4] (f2 f11, f2 (1-f11), (1-f2) f12, (1-f2)(1-f12)). */
LCEDEF void lce_lam2_variants(double Lv[36], double vf[4], const double L[9], const double l[15]);
/* Order of a rank-2 twin: the number of distinct variants (|Li - Lj|_F > tol, weights > wtol)
   mapped to 0 (one variant: homogeneous), 1 (two: a simple laminate), 2 (three or four). */
LCEDEF int lce_lam2_order(const double L[9], const double l[15], double tol, double wtol);


/* ======================================================================================
   7. INVARIANTS AND TABLES (SI "Relaxation", "Computation of the stress")
   The relaxed energies W_R1, W_R2 tabulated over the invariants (t, L3, theta, phi) of an
   isochoric F: build, save/load, interpolated and exactly re-minimised evaluation. Method,
   grid, interpolation and out-of-range policy: implementation section 7.
   ====================================================================================== */

/* ---- invariants ------------------------------------------------------------------------ */
LCEDEF double lce_inv_t_from_l1(double L1, double L3);
LCEDEF double lce_inv_l1_from_t(double t, double L3);
/* SI test deformation Lt(L1, L3, theta, phi) (n0 = x); L2 = 1/(L1 L3) */
LCEDEF void lce_inv_test_deformation(double Lt[9], double L1, double L3, double theta, double phi);
/* lce_inv_decompose: inv = (t, L3, theta, phi), L = (L1, L2, L3), rotations with
   F Q = R1 Lt R2 where Q x = n0 (n0 = NULL or x: Q = I), i.e. F = R1 Lt R2', R2' = R2 Q^T.
   R1, R2 may be NULL; R2 is returned as R2' (maps n0 to +-x). F must have det > 0 (it is not
   normalised: pass an isochoric F). Returns LCE_ERR_INVERTED for det <= 0, LCE_ERR_NAN. */
LCEDEF lce_result lce_inv_decompose(const double F[9], const double n0[3], double inv[4], double L[3],
                                    double R1[9], double R2[9]);

/* ---- tables ---------------------------------------------------------------------------- */
typedef struct lce_table lce_table_t;

enum { LCE_TAB_FAST = 0,   /* multi-start 15- (or 5-) parameter CG + neighbour propagation */
       LCE_TAB_PAPER = 1 }; /* SI pipeline: SA + CG(+30 starts) + propagation for W_R1, the same
                               for W_R2 on the interpolated W_R1, final 15-parameter CG */
enum { LCE_TAB_OOR_EXACT = 0, LCE_TAB_OOR_NI = 1, LCE_TAB_OOR_CLAMP = 2 };

/* progress: stage 1 = independent per-point minimisation, 1 + k = propagation sweep k
   (paper route: 11.. for its R1 sub-build). Return nonzero to interrupt (LCE_ERR_INTERRUPTED). */
typedef int (*lce_tab_progress_fn)(void *user, int stage, long done, long total);
/* called (serialised, inside a critical section) after each grid point finished a stage */
typedef void (*lce_tab_point_fn)(void *user, const lce_table_t *t, long index, int stage);

typedef struct lce_tab_options {
    int order;           /* 1 (W_R1) or 2 (W_R2), default 2 */
    int n[4];            /* grid over (t, L3, theta, phi), default 11, 31, 11, 11 (each >= 2) */
    double l3_max;       /* largest L3, default 4 */
    double mu, lambda_s, alpha;  /* W_NI parameters, default 1, 2, 0.05 */
    int method;          /* LCE_TAB_FAST (default) or LCE_TAB_PAPER */
    int starts;          /* FAST: random 15-parameter CG starts per point, default 8 */
    int starts1;         /* FAST: random 5-parameter (rank-1) starts per point, default 8 */
    int paper_starts;    /* PAPER: spread CG starts per point besides the SA result, default 30 */
    int sa_evals;        /* PAPER: simulated-annealing evaluations per point, default 20000 */
    int cg_max_iter;     /* CG iterations per start, default 500 */
    double s_max;        /* largest shear amplitude of random starts and SA, default 1.5 */
    int max_sweeps;      /* propagation sweeps (until nothing improves), default 30; 0 = none */
    uint64_t seed;       /* default 1; point i uses lce_rng_split(seed, i) (thread-count free) */
    int threads;         /* OpenMP threads, 0 = default */
    int part_k, part_n;  /* part_n > 1: stage 1 only for points i with i % part_n == part_k,
                            no propagation (join with lce_tab_merge then lce_tab_build). default 0,0 */
    const lce_table_t *seed_table; /* optional order-1 table on the same grid: its microstructure
                            is embedded as an extra start (guarantees W_R2 <= that W_R1) */
    lce_tab_progress_fn progress; /* may be NULL */
    lce_tab_point_fn point_done;  /* may be NULL */
    void *user;
} lce_tab_options_t;
LCEDEF lce_tab_options_t lce_tab_options_default(void);

typedef struct lce_tab_stats {
    long points;         /* grid points */
    long computed;       /* point minimisations run in this call (all stages) */
    int sweeps;          /* propagation sweeps run */
    long improved;       /* points improved by propagation */
    long cg_evals;       /* objective evaluations */
    int order_count[3];  /* points of order 0, 1, 2 at the end */
} lce_tab_stats_t;

/* lce_tab_create: an empty table (no point done) for the options' grid and parameters. */
LCEDEF lce_result lce_tab_create(lce_table_t **out, const lce_tab_options_t *opt);
/* lce_tab_build: build (*t == NULL: create) or continue a table (points done at a stage are not
   redone). Thread-count independent. LCE_OK, LCE_ERR_INTERRUPTED (table valid, partly done),
   LCE_ERR_ARGS (parameters differ from *t's), LCE_ERR_NOMEM. */
LCEDEF lce_result lce_tab_build(lce_table_t **t, const lce_tab_options_t *opt, lce_tab_stats_t *stats);
/* merge b into a (same grid and parameters; points done in b and not in a are copied) */
LCEDEF lce_result lce_tab_merge(lce_table_t *a, const lce_table_t *b, char *err, size_t errsize);
LCEDEF void lce_tab_free(lce_table_t *t);
/* File: magic "\x89LCET\r\n\x1a", version, header (parameters, grid, seed, part) with its own
   FNV-1a checksum, the point arrays, and an FNV-1a checksum of everything. Little-endian
   machines only (the endianness tag is checked). Load errors name the cause in err. */
LCEDEF lce_result lce_tab_save(const lce_table_t *t, const char *path);
LCEDEF lce_result lce_tab_load(lce_table_t **out, const char *path, char *err, size_t errsize);

/* ---- queries --------------------------------------------------------------------------- */
typedef struct lce_tab_info {
    int order, n[4], method, part_k, part_n, complete;  /* complete: every point done */
    double mu, lambda_s, alpha, l3_max;
    double build_seconds; /* wall time of the builds that made it (summed over resumes/parts) */
    uint64_t seed;
    long points, done;   /* points, points with stage >= 1 */
    int stage_max;       /* highest stage reached by every point */
} lce_tab_info_t;
LCEDEF void lce_tab_get_info(const lce_table_t *t, lce_tab_info_t *info);
/* grid point access: index i = i0 + n0 (i1 + n1 (i2 + n2 i3)), axes (t, L3, theta, phi) */
typedef struct lce_tab_point {
    double W, P[9], l[15];  /* energy, PK1 at Lt, microstructure (frame of Lt) */
    int order, stage;       /* order 0/1/2; stage 0 = not done, 1 = minimised, 1 + k = sweep k */
    uint32_t improved;      /* bit k-1: improved in sweep k */
} lce_tab_point_t;
LCEDEF lce_result lce_tab_get_point(const lce_table_t *t, long i, lce_tab_point_t *p);
LCEDEF lce_result lce_tab_set_point(lce_table_t *t, long i, const lce_tab_point_t *p);
/* coordinates (t, L3, theta, phi) of grid point i, and its Lt */
LCEDEF void lce_tab_point_coords(const lce_table_t *t, long i, double inv[4], double Lt[9]);

/* Micro-structure reported by evaluations, in the frame of F (current configuration) */
typedef struct lce_tab_micro {
    int order;          /* 0, 1, 2 */
    double l[15];       /* l2 | l11 | l12 (order 1: l[0..4], rest f = 1, s = 0) */
    double vf[4];       /* volume fractions of the four variants */
    double Lv[36];      /* the four variant deformations (frame of F) */
    int out_of_range;   /* 1 if the out-of-range policy was applied */
} lce_tab_micro_t;

/* lce_tab_eval: interpolated W and P at an isochoric F (n0 NULL = x). micro may be NULL.
   Thread-safe. Interpolation per lce_tab_set_interp (default cubic). */
LCEDEF lce_result lce_tab_eval(const lce_table_t *t, const double n0[3], const double F[9], double *W,
                               double P[9], lce_tab_micro_t *micro);
/* lce_tab_exact: W, P (volume-average stress = dW/dF at the minimiser) of the laminate re-minimised
   at F itself; seed == NULL: multi-start from the table's neighbours, seed (15 values in F's frame):
   one CG from it (finite differences stay on one branch). Thread-safe. micro, st may be NULL. */
LCEDEF lce_result lce_tab_exact(const lce_table_t *t, const double n0[3], const double F[9],
                                const double *seed, double *W, double P[9], lce_tab_micro_t *micro,
                                lce_opt_stats_t *st);
/* lce_tab_exact_ctx_t + lce_tab_exact_law: the exact evaluator as a plug-in law with a fixed seed
   (m.relaxed = lce_tab_exact_law, m.relaxed_ctx = &ctx), e.g. for finite-difference moduli through
   the core's bulk wrapper and mixture on one minimisation branch. n0, seed may be NULL. */
typedef struct lce_tab_exact_ctx {
    const lce_table_t *table;
    const double *n0;     /* imprinted director (NULL: x) */
    const double *seed;   /* 15 values in the frame of F, or NULL */
} lce_tab_exact_ctx_t;
LCEDEF lce_result lce_tab_exact_law(const void *ctx, const double F[9], double *W, double P[9], double n[3]);
/* interpolation of lce_tab_eval and lce_tab_material: LCE_TAB_SMOOTH (the default when a fitted
   spline X.lces sits beside the table X.lcet: variational, stress = dW/dF), LCE_TAB_CUBIC (the
   default otherwise; stress interpolated separately), LCE_TAB_LINEAR */
enum { LCE_TAB_LINEAR = 0, LCE_TAB_CUBIC = 1, LCE_TAB_SMOOTH = 2 };
LCEDEF void lce_tab_set_interp(lce_table_t *t, int mode);  /* SMOOTH without a spline: CUBIC */
LCEDEF int  lce_tab_get_interp(const lce_table_t *t);
LCEDEF void lce_tab_set_oor_policy(lce_table_t *t, int policy); /* LCE_TAB_OOR_* */
LCEDEF long lce_tab_out_of_range(const lce_table_t *t);        /* counter since load/reset */
LCEDEF void lce_tab_reset_out_of_range(const lce_table_t *t);

/* lce_tab_material: plug a table into m (law R1/R2, lambda_s, alpha, relaxed, relaxed_ctx; mu and
   n0 are m's, set n0 first). exact = 1: every evaluation re-minimises. The core applies the bulk
   wrapper and the mixture f. Not concurrently with evaluations. */
LCEDEF lce_result lce_tab_material(lce_material_t *m, const lce_table_t *t, int exact);

/* ---- smooth evaluation: a C2 spline of W over smooth invariants ------------------------------ */
typedef struct lce_tab_smooth lce_tab_smooth_t;

typedef struct lce_tab_smooth_options {
    int n[4];            /* spline intervals along the coordinates x1..x4, default 48, 16, 18, 12 */
    double delta;        /* scale of the invariants' coordinates near F = I, default 1e-3 */
    int degree;          /* 2 (quadratic, C1: 3^4 coefficients per evaluation) or 3 (cubic, C2: 4^4),
                            default 2 */
    int xmap;            /* x1 = (u + delta)^1/4 - delta^1/4 (1, default) or ln(1 + u/delta) (0) */
    double grad_weight;  /* weight of the stress data against the energy data, default 0.5 */
    double reg;          /* weight of the second-difference regulariser along x2..x4, default 1e-4 */
    double reg1;         /* the same along x1 (< 0: reg), default -1 */
    int max_iter;        /* CGLS iterations of the fit, default 500 */
    int extra;           /* extra exactly re-minimised samples (lce_tab_smooth_samples), default 80000 */
    int extra_angles;    /* and samples uniform in the SI angles (kind 1: n0 near the stretch axes
                            and the planes of two of them, the box's edges), default 40000 */
    int extra_soft;      /* and samples on the soft valley (kind 2: the ground state stretched
                            perpendicular to n0, where the stripes' plateau and its two kinks lie),
                            default 60000 */
    double extra_l3;     /* largest L3 of the extra samples, default (0) the table's l3_max */
    uint64_t seed;       /* of the extra samples, default 1 */
    const double *samples; /* or: nsamples given samples (19 doubles each: F[9], W, P[9], e.g. from
                            lce_tab_smooth_samples), used instead of generating `extra`; default NULL */
    long nsamples;
    int threads;         /* OpenMP threads, 0 = default */
    lce_tab_progress_fn progress; /* stage 1: samples done (once, at the end), stage 2: CGLS
                            iteration k of max_iter; nonzero return stops (LCE_ERR_INTERRUPTED,
                            nothing returned). May be NULL (default) */
    void *user;
} lce_tab_smooth_options_t;
LCEDEF lce_tab_smooth_options_t lce_tab_smooth_options_default(void);

typedef struct lce_tab_smooth_stats {
    long samples;        /* data points used (table nodes + extra samples) */
    long coefficients;   /* spline coefficients */
    int iterations;      /* CGLS iterations run */
    double rms_W;        /* rms relative energy residual at the samples */
    double max_W;        /* largest relative energy residual at the samples */
    double rms_P;        /* rms deviatoric stress residual at the samples, relative to |P| */
    double seconds;      /* wall time of the fit */
} lce_tab_smooth_stats_t;

/* lce_tab_smooth_samples: n exactly re-minimised samples (19 doubles each: F[9], W, P[9]) at
   random isochoric F (half with L3 uniform in [1, l3max], half with L3 - 1 log-uniform down to
   1e-4 (l3max - 1); t uniform; kind 0: random rotations on both sides, kind 1: the SI test
   deformation with theta, phi uniform in [0, pi/2], a random rotation on the left; kind 2: the
   soft valley, F = R (I + G) D(lambda, l) Ls with Ls the ground state along n0 = x, D a stretch
   lambda along a random direction perpendicular to n0 (a third of the samples lambda in
   [1, 1.12], a third in [1, 1.15 ls^3/2], a third within 12 % of the plateau's end ls^3/2),
   l = lambda^-1/2 e^(+-0.2) on the third axis, G normal of size 0.02 on half of them, R random);
   one CG from the table's nearest microstructure, the seedless search when that lands above the
   cubic table value (kind 2: always, the lower wins; kind 2 with L3 > l3max: W = HUGE_VAL,
   skipped by the fit). Deterministic (point k from lce_rng_split(seed, k)); independent of a fit
   beside the table. */
LCEDEF lce_result lce_tab_smooth_samples(double *out, long n, const lce_table_t *t, uint64_t seed,
                                         double l3max, int kind, int threads);
/* lce_tab_smooth_fit: fit the spline to a complete table's energies and stresses (and to
   opt->extra exact samples). Deterministic (any thread count). Cost: the samples' exact
   re-minimisations dominate (minutes; lce-smooth reports the time).
   Returns LCE_OK, LCE_ERR_ARGS (incomplete table), LCE_ERR_NOMEM. */
LCEDEF lce_result lce_tab_smooth_fit(lce_tab_smooth_t **out, const lce_table_t *t,
                                     const lce_tab_smooth_options_t *opt, lce_tab_smooth_stats_t *st);
LCEDEF void lce_tab_smooth_free(lce_tab_smooth_t *s);
/* File: magic "\x89LCES\r\n\x1a", header, coefficients, FNV-1a checksum (little-endian only).
   load checks the checksum and, if t != NULL, that the parameters match the table's. */
LCEDEF lce_result lce_tab_smooth_save(const lce_tab_smooth_t *s, const char *path);
LCEDEF lce_result lce_tab_smooth_load(lce_tab_smooth_t **out, const char *path, const lce_table_t *t,
                                      char *err, size_t errsize);

/* lce_tab_smooth_eval: W and P = dW/dF (exactly: P is the derivative of the W returned) at any
   F with det F > 0 (n0 NULL = x). W(s F) = s^2 W(F) off det F = 1, as the table's stresses.
   P may be NULL. Thread-safe, no allocation, no eigen-solve (cost: make bench). Out of the table's range (largest
   stretch of the isochoric F above l3_max): the policy of lce_tab_smooth_set_oor.
   Returns LCE_OK, LCE_ERR_INVERTED (det F <= 0), LCE_ERR_NAN, LCE_ERR_ARGS. */
LCEDEF lce_result lce_tab_smooth_eval(const lce_tab_smooth_t *s, const double n0[3], const double F[9],
                                      double *W, double P[9]);
/* LCE_TAB_OOR_CLAMP (default here): the spline's C1 continuation (continuous W and P);
   LCE_TAB_OOR_EXACT: lce_tab_exact on the table given (not continuous at the edge);
   LCE_TAB_OOR_NI: W_NI (not continuous). Each occurrence counts in lce_tab_smooth_out_of_range. */
LCEDEF void lce_tab_smooth_set_oor(lce_tab_smooth_t *s, int policy, const lce_table_t *t);
LCEDEF long lce_tab_smooth_out_of_range(const lce_tab_smooth_t *s);
LCEDEF void lce_tab_smooth_reset_out_of_range(const lce_tab_smooth_t *s);

/* lce_tab_smooth_material: as lce_tab_material, with the smooth evaluator: m->law = R1/R2,
   m->lambda_s, m->alpha from the table, m->relaxed(_ctx); m->n0 and m->mu are read at this call.
   The director (n != NULL) comes from the table's nearest microstructure (lce_tab_eval).
   t may be NULL (then no director: n = the top eigenvector of F F^T). The context lives in s. */
LCEDEF lce_result lce_tab_smooth_material(lce_material_t *m, const lce_tab_smooth_t *s, const lce_table_t *t);

/* the invariant coordinates x[4] of F with n0 (unit), and dx/dF (4 x 9, may be NULL) */
LCEDEF void lce_tab_smooth_coords(const lce_tab_smooth_t *s, const double n0[3], const double F[9],
                                  double x[4], double dxdF[36]);


/* ======================================================================================
   8. FINITE ELEMENTS (SI "Finite element minimization")
   A periodic slab of constant-strain tetrahedra, clamped below, free (or clamped) above:
   mesh, energy and forces, self-contact of the free surface, damped dynamics and FIRE, surface
   analysis, VTK and checkpoints.
   Mesh layout, kernels, volumetric term, time step and solvers: implementation section 8.
   ====================================================================================== */

typedef enum lce_fem_split { LCE_FEM_SPLIT_MIRRORED = 0, LCE_FEM_SPLIT_KUHN = 1 } lce_fem_split;
/* LCE_FEM_STATIC: minimise the energy with the forces as its gradient (lce_fem_minimize) */
typedef enum lce_fem_method { LCE_FEM_FIRE = 0, LCE_FEM_DAMPED = 1, LCE_FEM_STATIC = 2 } lce_fem_method;
/* where the bulk term B/2 (J-1)^2 of the wrapper is evaluated: on nodal-averaged volume changes
   (default, as in the paper's code; no volumetric locking) or per element (locks: constant-strain
   tets with B = 100 mu are far too stiff for surface modes) */
typedef enum lce_fem_volumetric { LCE_FEM_VOL_NODAL = 0, LCE_FEM_VOL_ELEMENT = 1 } lce_fem_volumetric;

typedef struct lce_fem_mesh_options {
    double L[3];     /* Lx, Ly, Lz [length], > 0; default 0.5 0.5 0.1 */
    int n[3];        /* nodes nx, ny >= 1 (per period), nz >= 2 (through the thickness); default 51 51 11 */
    int clamp_top;   /* 1: the top face z = 0 is clamped too; default 0 (free) */
    int split;       /* lce_fem_split; default LCE_FEM_SPLIT_MIRRORED */
    int volumetric;  /* lce_fem_volumetric; default LCE_FEM_VOL_NODAL */
    double vol_element; /* nodal mode: fraction beta of the bulk term evaluated per element, the rest
                           on nodal volumes, in [0, 1]; default 0 (the paper's). Suppresses the
                           element-volume modes nodal averaging leaves free (section 8.2) */
    double contact;     /* self-contact of the free top surface: penalty factor kappa >= 0 of
                           k = kappa (B + 4 mu_eff/3) hx hy / hz; 0 = none (default, the paper's);
                           0.5 keeps the explicit step stable (section 8.2b) */
} lce_fem_mesh_options_t;

typedef struct lce_fem_failure {
    lce_result why;  /* LCE_OK (none), LCE_ERR_INVERTED or LCE_ERR_NAN */
    long tet;        /* lowest failing tetrahedron index (6 cell + p), -1 if none */
    int cell[3];     /* its cuboid i, j, k */
    int node[4];     /* its four node indices */
    double J;        /* det F there (NaN if non-finite) */
} lce_fem_failure_t;

typedef struct lce_fem {
    int nx, ny, nz;          /* nodes per direction */
    double L[3], h[3];       /* slab size, node spacing */
    int clamp_top, split, volumetric;
    double vol_element;      /* beta of lce_fem_mesh_options_t */
    double contact;          /* kappa of lce_fem_mesh_options_t (0: no self-contact) */
    long ncontact;           /* top nodes in contact at the last force evaluation */
    double contact_depth;    /* their largest penetration there [length] */
    long nnodes, ncells, ntets;
    double Fbar[9];          /* macroscopic deformation, x = Fbar X + u; default I */
    double *u, *v, *f;       /* 3 nnodes each: displacement, velocity, last force */
    double *mass;            /* nnodes: lumped volume V0_n = sum V0/4 (mass / rho) */
    double *Jn;              /* nnodes: nodal volume change of the last force evaluation */
    /* solver state (saved in checkpoints) */
    long steps;              /* steps taken since lce_fem_solver_reset */
    double fire_dt;          /* FIRE step as a multiple of the stable dt */
    double fire_alpha;       /* FIRE mixing */
    long fire_npos;          /* FIRE steps since the power was last negative */
    double last_dt;          /* the last step taken (to undo it on failure) */
    lce_fem_failure_t fail;  /* set when a force evaluation fails */
    struct lce_fem_static *static_state; /* LCE_FEM_STATIC's iteration state (created on first use) */
    /* private */
    int *rows;               /* (j, k) pairs of cuboid rows, in colour order */
    int nrows, colour_start[7], ncolours;
    double *row_E;
    long *row_bad;
    double *row_badJ;
    int *row_badr;
    double *cbuf; int *cibuf; long ncibuf; /* self-contact scratch (section 8.2b) */
} lce_fem_t;

LCEDEF lce_fem_mesh_options_t lce_fem_mesh_options_default(void);
/* lce_fem_create: allocate the mesh, u = v = 0, Fbar = I. LCE_ERR_ARGS for sizes <= 0, nx or
   ny < 1, nz < 2, vol_element outside [0, 1], contact < 0; LCE_ERR_NOMEM. */
LCEDEF lce_result lce_fem_create(lce_fem_t *fem, const lce_fem_mesh_options_t *opts);
LCEDEF void lce_fem_free(lce_fem_t *fem);
LCEDEF long lce_fem_node(const lce_fem_t *fem, int i, int j, int k);  /* indices wrap in i, j */
LCEDEF int  lce_fem_node_fixed(const lce_fem_t *fem, long node);     /* 1 if clamped */
/* nodes of tetrahedron t (in path order) */
LCEDEF void lce_fem_tet_nodes(const lce_fem_t *fem, long t, int node[4]);
/* reference position (unwrapped for t's own cuboid when t >= 0; plain grid when t < 0) */
LCEDEF void lce_fem_node_ref(const lce_fem_t *fem, long node, double X[3]);

/* lce_fem_forces: total energy E = sum V0 W(F) at displacement u (3 nnodes) and, if f != NULL, the
   forces f = -dE/du (zero on clamped nodes). LCE_ERR_INVERTED / LCE_ERR_NAN name the element in
   fem->fail; a law's error (e.g. a table's LCE_ERR_RANGE) is passed on. */
LCEDEF lce_result lce_fem_forces(lce_fem_t *fem, const lce_material_t *m, const double *u,
                                 double *f, double *E);
/* per-tet J, energy density W and director (3 per tet, current frame; zeros if the law has
   none); any output may be NULL. */
LCEDEF lce_result lce_fem_element_fields(lce_fem_t *fem, const lce_material_t *m, double *J,
                                         double *W, double *dir);
/* stable explicit step dt = c h sqrt(rho/(B + 4 mu_eff/3)), see the section comment */
LCEDEF double lce_fem_dt_stable(const lce_fem_t *fem, const lce_material_t *m, double rho, double c);
/* add uniform noise in [-amp, amp] (length units) to every component of every free node */
LCEDEF void lce_fem_perturb(lce_fem_t *fem, double amp, lce_rng_t *rng);
/* add a surface wave to the vertical displacement of the free nodes: amp (length units) times
   cos(2 pi (i X/Lx + j Y/Ly)), fading linearly from the top (z = 0) to the clamped bottom. Two waves
   (1, 1) and (-1, 1) seed the cross-hatch 2 cos(2 pi X/Lx) cos(2 pi Y/Ly); one seeds a stripe. */
LCEDEF void lce_fem_perturb_wave(lce_fem_t *fem, double amp, int i, int j);
/* Mesh sequencing (solve on a coarse mesh, carry the state over, finish on the fine one; or start
   a unit cell from its neighbour's equilibrium): set fem's displacement from `from`, a state of
   a slab of the same thickness on any other mesh (nx, ny, nz). The deformation is carried over
   in fractional coordinates: with S = diag(Lx/Lx', Ly/Ly', 1) (primes: `from`; S = I when the
   boxes agree), x(X) = S x'(S^-1 X), x' interpolated trilinearly from the node grid of `from`
   (periodic in x, y). Exact at nodes the two grids share and for fields linear in z; a smooth
   field is carried with an O(h'^2) error; a crease is smeared over h'. v = 0, the solver reset,
   clamped nodes keep u = 0. LCE_ERR_ARGS: the thicknesses differ (by more than 1e-12
   relative) or one slab's top is clamped and the other's free. */
LCEDEF lce_result lce_fem_interpolate(lce_fem_t *fem, const lce_fem_t *from);

typedef struct lce_fem_stats {
    long steps;        /* steps since the solver reset */
    double energy;     /* total elastic energy at the current u */
    double kinetic;    /* kinetic energy (rho-weighted) */
    double fres;       /* max |f_a| / (mu hbar^2) over free nodes */
    double keres;      /* kinetic / (mu V) */
    double dt;         /* the step used last */
    int converged;     /* 1 if fres < ftol and keres < ketol; 2: the static solver stopped on etol */
    long evals;        /* force evaluations of the call (line-search trials included) */
} lce_fem_stats_t;

typedef struct lce_fem_solve_options {
    lce_fem_method method;   /* LCE_FEM_DAMPED (default, the paper's) or LCE_FEM_FIRE */
    double rho;              /* density [mass/length^3], default 1 */
    double dt_factor;        /* c of dt = c h sqrt(rho/(B+4mu_eff/3)), default 0.5 */
    double damping;          /* gamma [1/time] for DAMPED; < 0: auto 2 omega_1 (default -1) */
    double ftol;             /* stop when max|f|/(mu hbar^2) < ftol, default 1e-6 */
    double ketol;            /* ... and kinetic/(mu V) < ketol, default 1e-14 */
    long max_steps;          /* per call (counted from fem->steps at entry), default 200000 */
    double fire_dtmax;       /* FIRE largest step, multiple of dt, default 1.6 */
    double etol;             /* LCE_FEM_STATIC only: also stop (converged = 2, LCE_OK) when the energy fell
                                by less than etol |E| over the last ewindow evaluations; 0 = off (default).
                                For laws with flat directions (relaxed laws at f = 1), where the residual
                                creeps while the energy no longer moves */
    long ewindow;            /* evaluations of that window, default 500 */
    int fourier_measured;    /* LCE_FEM_STATIC only: lce_fem_static_options_t fourier_measured; default 0 */
    int fourier_keep;        /* LCE_FEM_STATIC only: lce_fem_static_options_t fourier_keep; default 0 */
    const lce_material_t *fourier_material; /* ... and fourier_material; default NULL */
    int tangent;             /* LCE_FEM_STATIC only: precondition by the exact tangent stiffness
                                (lce_fem_static_options_t precond = 5; not with contact) on the
                                y-Fourier modes q < tangent (1: the y-invariant fields), -1: on all
                                of them; 0 = the default (Fourier) */
    volatile int *stop;      /* non-NULL and *stop != 0: return LCE_ERR_INTERRUPTED at a step
                                boundary (state consistent, resumable); for SIGINT handlers */
    /* monitor: called every monitor_every steps (default 100) before the update; a nonzero
       return stops with LCE_ERR_INTERRUPTED. NULL = none. */
    int (*monitor)(void *ctx, lce_fem_t *fem, const lce_fem_stats_t *st);
    void *monitor_ctx;
    long monitor_every;
} lce_fem_solve_options_t;

LCEDEF lce_fem_solve_options_t lce_fem_solve_options_default(void);
/* zero the velocities and the step count, reset FIRE (call at the start of each stage) */
LCEDEF void lce_fem_solver_reset(lce_fem_t *fem);
/* lce_fem_relax: step from the current state until converged (LCE_OK), max_steps (LCE_ERR_NOCONV),
   a stop request (LCE_ERR_INTERRUPTED) or a failed element (LCE_ERR_INVERTED / LCE_ERR_NAN: u back at
   the last good state, fem->fail set). Deterministic, so save/load resume equals an unbroken run. */
LCEDEF lce_result lce_fem_relax(lce_fem_t *fem, const lce_material_t *m,
                                const lce_fem_solve_options_t *opts, lce_fem_stats_t *stats);

typedef enum lce_fem_static_method {
    LCE_FEM_STATIC_LBFGS = 0,   /* L-BFGS, preconditioned (precond), line search (default) */
    LCE_FEM_STATIC_CG = 1,      /* nonlinear CG (Polak-Ribiere+), same preconditioner and line search */
    LCE_FEM_STATIC_FIRE2 = 2,   /* FIRE 2.0 (Guenole et al. 2020) on the lumped masses */
    LCE_FEM_STATIC_NEWTON = 3   /* truncated Newton: PCG on H d = -g, H v by force differences */
} lce_fem_static_method;

typedef struct lce_fem_static_options {
    int method;           /* lce_fem_static_method; default LCE_FEM_STATIC_LBFGS */
    int memory;           /* L-BFGS pairs kept, >= 1; default 20 */
    int precond;          /* 2: Fourier-z-band solve of the linearised slab (default), 1: lumped nodal
                             stiffness diagonal, 0: identity; experimental: 3 Fourier with a local 3x3
                             block correction K_cur^-1/2 K_ref^1/2, 4 block Jacobi K_cur^-1 (measured on
                             the crease stage: 4705 and 2113 evaluations against 2778 for 2);
                             5: the exact tangent stiffness, by coloured force differences, band
                             Cholesky (plane strain; in 3D on the y-invariant fields, Fourier on
                             the rest; no contact: then 2) */
    double max_step;      /* largest nodal displacement of one step, multiple of min(h); default 0.5 */
    int energy;           /* line search: 1 trust the energy (Wolfe), 0 forces only (secant on f.d),
                             -1 auto (default): energy first, forces only once the energy is seen to
                             contradict the forces (a law whose stress is not dE/dF) */
    double energy_slack;  /* relative slack of the energy test near round-off (approximate Wolfe,
                             Hager-Zhang); default 1e-11 */
    int max_trials;       /* force evaluations per line search before a restart; default 20 */
    double fire_dtmax;    /* FIRE2: largest step, multiple of the stable dt at c = 1; default 0.8 (1.0 is
                             the measured stability edge) */
    int tangent_modes;    /* precond 5 in 3D: the tangent on the y-Fourier modes q < tangent_modes
                             (1, default: the y-invariant fields; <= 0: all ny/2 + 1, no Fourier
                             part), the Fourier preconditioner on the rest (lce.h 8.3b) */
    int fourier_measured; /* precond 2, 3, 5: the Fourier blocks from the stiffness stencil of the
                             flat state measured by force differences (1; exact on the Kuhn split,
                             the mean over node parities on the mirrored one; 16 or 61 force
                             evaluations per call, counted) or from the analytic model (0, default) */
    int fourier_keep;     /* fourier_measured: 0 (default) measures the blocks at every call. 1 keeps
                             the blocks an earlier call on this state measured, at no evaluations,
                             while they are for the same material (fourier_material, else the
                             call's) and the same Fbar; else measures them (counted). After
                             lce_fem_static_unpack the blocks the packed state had are measured
                             again uncounted, so a resumed run counts as an uninterrupted one */
    const lce_material_t *fourier_material; /* the material whose flat-state stiffness the measured
                             blocks take (NULL: the call's). A preconditioner only sets the speed:
                             the blocks of a nearby material (lambda_s a few steps earlier) converge
                             to the same equilibrium, in evaluations measured in docs/VALIDATION.md */
} lce_fem_static_options_t;

/* The state of one stage; everything the next iteration reads, so packing it into a checkpoint
   and unpacking it gives a resumed run equal (bitwise) to an uninterrupted one. */
typedef struct lce_fem_static {
    long n3;              /* 3 nnodes of the fem it was made for */
    int memory, method;
    long npairs, head;    /* L-BFGS pairs stored, ring position of the next */
    long iter;            /* iterations (line searches) since the reset */
    int have_g;           /* 1: g, E hold the gradient and energy at fem->u */
    int force_mode;       /* 1: line searches on forces only (energy contradicted the forces) */
    double E, gamma;      /* energy at fem->u; L-BFGS scaling s.y / y.Dinv y */
    double last_a;        /* the last accepted step length */
    double fire_dt, fire_alpha; long fire_npos;
    long evals;           /* force evaluations since the reset (line-search trials included) */
    long rejected;        /* trials rejected for an inverted / non-finite element */
    long restarts;        /* memory restarts (no descent, failed line search) */
    double eta_evals;     /* estimated evaluations to ftol (-1 unknown), for progress lines */
    int nsamp; long samp_stride;
    double samp_e[64], samp_l[64];  /* (evals, log10 best fres) samples for eta */
    double best_fres;
    double e_mark; long ev_mark;    /* energy and evaluation count at the start of the etol window (-1: none) */
    double *g, *d, *S, *Y, *rho;    /* gradient -f, direction (or FIRE velocity), memory */
    double *dinv, *xt, *gt, *work;  /* preconditioner (not saved: rebuilt), work */
    double *part;                   /* the two-loop's partial dots, 2 per LCE__FST_CHUNK entries */
    /* Fourier preconditioner (rebuilt at each call, but the measured stencil that fourier_keep
       keeps; not saved, the stencil's identity is) */
    int fourier;                    /* 1 when in use */
    double C[81];                   /* tangent dP/dF of the preconditioner's law, PSD-projected */
    double *stencil;                /* fourier_measured: the measured stencil (else NULL); kept
                                       between calls with fourier_keep */
    lce_material_t stencil_mat;     /* the preconditioner's law it was measured for */
    double stencil_Fbar[9];         /* ... and the Fbar */
    int stencil_had;                /* 1: measured (or, unpacked, the packed state had it: a
                                       measurement for stencil_mat and stencil_Fbar is not counted) */
    int sbw;                        /* band width of a mode's real embedding: 11 (model), 17 (measured) */
    int sdx[5], sdy[5], nsdx, nsdy; /* the stencil's offsets along x, y (on the periodic ring) */
    int fourier_resume;             /* unpacked: the next call's measured stencil is not counted */
    double *twx, *twy;              /* roots of unity: twx[2 e] = cos(2 pi e / nx), [2 e + 1] = sin */
    double *line;                   /* FFT line buffers, linesz doubles per thread */
    long linesz; int nthr;          /* per-thread buffer size, threads it was made for */
    double *blue[2];                /* Bluestein tables for x, y when that length has a prime
                                       factor > 64 (else NULL) */
    double *hre, *him, *band, *rhs; /* spectra, band factor and right-hand side of one mode */
    double *T;                      /* 9 per node: local correction K_cur^-1/2 K_ref^1/2 (or NULL) */
    /* tangent preconditioner (precond = 5; built at each call and when stale; the state it was
       built at is packed, the factor is rebuilt from it) */
    long ntan, tanbw;               /* free dofs, band width of their tangent (0: not in use) */
    long *tanpos;                   /* dof -> row (-1: fixed), 3 nnodes */
    double *tanL;                   /* band Cholesky factors of the modes */
    double *tanx, *tanw;            /* work, (2 ntan + 4) ntanq and n3 */
    double *tantw;                  /* cos, sin (2 pi j / ny), j < ny */
    int ntanq;                      /* y-Fourier modes q = 0 .. ntanq - 1 in the tangent */
    int tanq_max;                   /* at most this many (<= 0: all); from tangent_modes */
    double *tanu;                   /* the state the tangent was built at (n3) */
    double tanshift0;               /* the shift its Cholesky search started from */
    int tan_resume;                 /* unpacked: rebuild from tanu, tanshift0 (not counted) */
    double tanshift;                /* diagonal shift that made it positive definite (0 if none) */
    double *factors;                /* band factors of all modes (or NULL: factored per application) */
    int blocks;                     /* 1: T in use (Fourier) or K_cur^-1 (block Jacobi, no Fourier) */
} lce_fem_static_t;

LCEDEF lce_fem_static_options_t lce_fem_static_options_default(void);
/* allocate the state for fem (any material); LCE_ERR_ARGS, LCE_ERR_NOMEM. Reset included. */
LCEDEF lce_result lce_fem_static_create(lce_fem_static_t *st, const lce_fem_t *fem, const lce_fem_static_options_t *sopts);
LCEDEF void lce_fem_static_free(lce_fem_static_t *st);
/* forget memory, gradient and counters: the next lce_fem_minimize starts afresh (new stage) */
LCEDEF void lce_fem_static_reset(lce_fem_static_t *st);
/* lce_fem_minimize: move fem->u to a static equilibrium max|f|/(mu hbar^2) < opts->ftol using
   force evaluations only (opts->max_steps bounds the evaluations of this call; fem->steps counts
   them). Returns as lce_fem_relax (LCE_OK, LCE_ERR_NOCONV, LCE_ERR_INTERRUPTED); inverted trials are
   rejected steps, never a failure. st may be NULL (a temporary state). *evals (may be NULL) gets
   the evaluations of this call. opts->monitor is called every monitor_every iterations (st->eta_evals
   then holds the evaluations still expected). A start that is converged already costs one
   evaluation: the preconditioner (measured blocks, tangent) is built only when the start is not.
   Deterministic and thread-count independent. */
LCEDEF lce_result lce_fem_minimize(lce_fem_t *fem, const lce_material_t *m, const lce_fem_solve_options_t *opts,
                                   const lce_fem_static_options_t *sopts, lce_fem_static_t *st,
                                   lce_fem_stats_t *stats, long *evals);
/* Stability of an equilibrium (lce.h 8.3b, STABILITY). The lowest eigenpair of the stiffness K
   (the Hessian of the energy over the free dofs) against the lumped volumes M:
   K x = lambda M x, so lambda is the lowest squared frequency omega^2 rho. A static solver
   stops at any point where the forces vanish, a flat state past its instability included (a
   saddle: its unstable mode grows by a factor 1 + |lambda|/k per iteration, k the
   preconditioner's stiffness, so a weak instability is converged onto); lambda < 0 says so. */
typedef struct lce_fem_stability {
    double lambda;     /* Rayleigh quotient x.Kx / x.Mx of the mode, in units of mu / Lz^2. It is
                          an upper bound of the lowest eigenvalue (up to the difference
                          quotients' error), so lambda < 0 proves a saddle */
    double bound;      /* |K x - lambda M x|_M^-1 / |x|_M (same units): some eigenvalue lies within
                          bound of lambda; stopped when bound <= tol max(|lambda|, 1e-3) */
    long evals;        /* force evaluations used (two per product K v) */
    int iters;         /* LOBPCG iterations */
    int converged;     /* 1 if the bound met the tolerance */
} lce_fem_stability_t;
/* lce_fem_lowest_mode: LOBPCG (Knyazev 2001) with one vector, preconditioned by the static
   solver's preconditioner (sopts->precond 0, 1 or 2; 5 uses 2; NULL: the default), K v by central
   differences of lce_fem_forces (the largest nodal step 1e-5 min(h)). mode (3 nnodes, may be
   NULL): on entry a start if it is nonzero on a free dof (a neighbouring state's mode), else a
   deterministic random start; on exit the mode, largest nodal component 1, zero on clamped
   nodes. tol <= 0: 1e-2; max_iter <= 0: 300. fem->u is left as it was. LCE_OK (out->converged
   says whether the bound met tol), LCE_ERR_ARGS, LCE_ERR_NOMEM, or the forces' error
   (LCE_ERR_INVERTED with fem->fail: the state is at the edge of inversion). */
LCEDEF lce_result lce_fem_lowest_mode(lce_fem_t *fem, const lce_material_t *m, const lce_fem_static_options_t *sopts,
                                      double tol, int max_iter, double *mode, lce_fem_stability_t *out);
/* number of doubles of the packed state (with memory = 1, else only the scalars: a resumed run
   then restarts its memory, equal to an uninterrupted run only at a restart) */
LCEDEF long lce_fem_static_pack_size(const lce_fem_static_t *st, int memory);
LCEDEF void lce_fem_static_pack(const lce_fem_static_t *st, int memory, double *buf);
/* LCE_ERR_FORMAT if buf does not fit st (other mesh, memory or method) */
LCEDEF lce_result lce_fem_static_unpack(lce_fem_static_t *st, const double *buf, long n);

/* ---- surface analysis ---------------------------------------------------------------- */
/* current height z of the top nodes, hgt[j nx + i] (reference z = 0) */
LCEDEF void lce_fem_height(const lce_fem_t *fem, double *hgt);
typedef struct lce_fem_mode {
    int mx, my;             /* wave numbers: k = 2 pi (mx/Lx, my/Ly) */
    double power;           /* |H(k)|^2 / (nx ny)^2 */
    double wavelength;      /* 2 pi / |k| [length] */
    double angle;           /* angle between k and the in-plane part of n0, degrees in [0, 90] */
} lce_fem_mode_t;
typedef struct lce_fem_pattern {
    double amplitude;       /* max - min height */
    double rms;             /* rms of height - mean */
    lce_fem_mode_t mode[2]; /* the two strongest Fourier modes (k and -k counted once) */
} lce_fem_pattern_t;
/* largest principal curvature |kappa| of the deformed top surface (1/length; central differences
   of the top nodes' positions, periodic) and the top node (i, j) where it is; for ny <= 2 the x-z
   profile's curvature. A smooth pattern's value converges under refinement; a crease (a fold of
   the surface onto itself) gives values of order 1/h and above, and so does a one-node zig-zag
   riding on a smooth surface (lce_fem_surface_curvature_smooth tells them apart). ij may be NULL. */
LCEDEF double lce_fem_surface_curvature(const lce_fem_t *fem, int ij[2]);
/* the same curvature at the pattern's scale: the top nodes' displacements low-passed to their
   Fourier modes of wavelength > lmin (|k| < kc = 2 pi / lmin, periodic cell), each weighted by
   the Hann window cos^2(pi/2 |k|/kc) (0.92 at |k| = kc/4, 0.5 at kc/2), the surface's principal
   curvatures evaluated from that series on a grid twice as fine as the nodes. A
   mesh-scale oscillation (a zig-zag of one node, which a relaxed law's flat directions allow)
   inflates lce_fem_surface_curvature like 1/h; this value ignores it and converges under mesh
   refinement at a fixed lmin. Two cut-offs tell the shapes apart: a smooth surface gives about
   the same value once lmin is below its finest feature, a fold's value keeps growing as lmin
   shrinks. at (may be NULL) gets the reference (X, Y) of the maximum. Allocates; returns -1 if
   it cannot (lmin <= 0, no memory). */
LCEDEF double lce_fem_surface_curvature_smooth(const lce_fem_t *fem, double lmin, double at[2]);
/* 2D DFT (O(nx ny (nx + ny)), allocates) of h[j nx + i] on a periodic Lx x Ly grid */
LCEDEF lce_result lce_fem_pattern(lce_fem_pattern_t *out, const double *hgt, int nx, int ny,
                                  double Lx, double Ly, const double n0[3]);

/* ---- files ------------------------------------------------------------------------- */
/* Legacy binary VTK unstructured grid of the deformed mesh (ParaView). The periodic seams are
   unwrapped: (nx+1)(ny+1)nz points. Point data: displacement. Cell data: J, energy density W,
   and the director when lce_law_has_director(m). */
LCEDEF lce_result lce_fem_write_vtk(const char *path, lce_fem_t *fem, const lce_material_t *m);
/* Checkpoint: mesh sizes, Fbar, u, v, solver state and nextra caller doubles (protocol state),
   little-endian binary with an FNV-1a checksum, written to path.tmp then renamed. lce_fem_load
   needs a fem created with the same mesh (else LCE_ERR_FORMAT, as for truncation or a bad
   checksum); extra may be NULL; *nextra gets the stored count (at most maxextra copied). */
LCEDEF lce_result lce_fem_save(const lce_fem_t *fem, const char *path, const double *extra, int nextra);
LCEDEF lce_result lce_fem_load(lce_fem_t *fem, const char *path, double *extra, int maxextra, int *nextra);
/* the mesh a checkpoint was written for (n, L, clamp_top, split, volumetric, vol_element; contact
   is not stored and comes back 0): create a fem with it to lce_fem_load the file, e.g. for
   lce_fem_interpolate. LCE_ERR_IO (cannot open), LCE_ERR_FORMAT (not a checkpoint); the
   checksum is verified by lce_fem_load, not here. */
LCEDEF lce_result lce_fem_checkpoint_mesh(const char *path, lce_fem_mesh_options_t *o);



/* ======================================================================================
   9. LINEAR STABILITY OF THE HALF-SPACE (Biot-type surface instability), SI "Linear stability"
   Base state, incremental moduli, and the surface impedance of the decaying modes of a
   half-space at an oblique wave vector; sweeps and threshold searches. Derivation, index
   reading of the Supplement and tolerances: implementation section 9.
   ====================================================================================== */

typedef enum lce_stab_norm {
    LCE_STAB_NORM_IMPEDANCE = 0, /* eigenvalues of the surface impedance (invariant, units of A) */
    LCE_STAB_NORM_PAPER = 1      /* the Supplement's Hessian over z-normalised modes (k = 1)      */
} lce_stab_norm;

/* What one evaluation at an angle found. */
typedef struct lce_stab_info {
    int ndecay;          /* finite roots with Re q > 0 used (the dimension m of the form, <= 3)    */
    int nmarginal;       /* finite roots with |Re q| <= 1e-6 max(1,|q|): loss of ellipticity or q=0 */
    int elliptic;        /* 0 if a marginal root has |q| > 1e-5: a real bulk wave (strong ellipticity
                            fails for a direction in the (x', z) plane, the bulk is unstable and the
                            surface analysis does not apply at this angle)                        */
    int ninfinite;       /* roots with |q| > 1e5 (vanishing moduli; boundary layers), removed       */
    double q_re[3], q_im[3]; /* the decaying roots, in Schur order                                  */
    double eig[3];       /* eigenvalues of the form (requested normalisation), ascending           */
    double herm_err;     /* |X^H Y - (X^H Y)^H| / |X^H Y|: how far from an exact invariant subspace */
    double rcond;        /* pivot ratio of the shifted pencil C - s B (tiny: nearly singular pencil) */
    double regularized;  /* 0, or the relative isotropic stiffness delta added to regularise a
                            singular pencil (see lce_stab_eval)                                   */
    double cond_x;       /* condition number of the surface displacements X (large: near a mode
                            with zero surface displacement)                                         */
    int degenerate;      /* paper form only: 1 if modes were nearly parallel (repeated root) or a
                            mode had no z-component (normalised to unit length instead)            */
    double mode_ch[3], mode_cg[3]; /* paper form: real parts of the x', y' components (z -> 1)     */
    int schur_iters;     /* QR iterations of the 6x6 Schur reduction                               */
} lce_stab_info_t;

/* Base-state solve statistics. */
typedef struct lce_stab_base_stats {
    int iterations;      /* Newton/bisection iterations                                            */
    int bisections;      /* how many of them fell back to bisection                                 */
    double residual;     /* |P(F0) z| at the returned gamma [stress]                               */
} lce_stab_base_stats_t;

/* Any PK1 evaluator (for custom laws, or a relaxed law with a frozen microstructure seed). */
typedef lce_result (*lce_stab_pk1_fn)(void *ctx, const double F[9], double P[9]);

/* lce_stab_base_state: gamma with P_33(I + gamma z (x) z) = 0 (free top) by safeguarded Newton in a
   sign-change bracket, |gamma| <= 0.5, to |P_33| <= 1e-12 (|P| + B). Needs bulk > 0 (else
   LCE_ERR_ARGS). LCE_ERR_NOCONV if no sign change. st may be NULL. */
LCEDEF lce_result lce_stab_base_state(const lce_material_t *m, double *gamma, lce_stab_base_stats_t *st);
LCEDEF lce_result lce_stab_base_state_fn(lce_stab_pk1_fn fn, void *ctx, double bulk_hint, double *gamma,
                                         lce_stab_base_stats_t *st);

typedef struct lce_stab_fd_options {
    double h;            /* central-difference step on each F_kl, default 1e-4. Truncation error is
                            h^2/6 |d3P/dF3| (~1e-9 relative for the analytic laws at h = 1e-4),
                            rounding error eps |P| / h; for a relaxed (re-minimised) law use a step
                            above its minimisation noise, ~1e-4..1e-3.                               */
    int richardson;      /* 1: return (4 A_h - A_2h)/3 (error O(h^4)), default 0                     */
    double zero_tol;     /* moduli with |A| <= zero_tol [stress] are set to exactly 0, default 0 (off);
                            the paper's "vanishing moduli come out as zeros"                        */
    int symmetrize;      /* 1: return (A_ijkl + A_klij)/2 (major symmetry), default 1                */
    int reflect;         /* 1: impose the reflection symmetries of a diagonal F0 with n0 along an
                            axis (W(D F D) = W(F), D = diag(+-1,+-1,+-1)): every A_ijkl in which an
                            index value occurs an odd number of times is set to 0 (the paper's "zero
                            via uniaxial material symmetry"); applied only if F0 is diagonal (and, in
                            lce_stab_moduli, n0 is a coordinate axis). Removes FD noise couplings
                            that would otherwise split the vanishing moduli's structure. Default 1 */
} lce_stab_fd_options_t;

typedef struct lce_stab_fd_stats {
    double err_est;      /* max |A_h - A_2h| / 3: estimated error of the returned A_h [stress]      */
    double asym;         /* max |A_ijkl - A_klij| before symmetrisation [stress]                    */
    int nzeroed;         /* entries snapped to zero by zero_tol                                     */
    int nevals;          /* PK1 evaluations used                                                    */
    int reflected;       /* 1 if the reflection symmetries were imposed                             */
    double sym_removed;  /* largest |A| removed by them [stress] (noise of the FD, or asymmetry)     */
} lce_stab_fd_stats_t;

LCEDEF lce_stab_fd_options_t lce_stab_fd_options_default(void);
/* lce_stab_moduli: A_ijkl at F0 by central differences of lce_law_pk1 (the analytic PK1 of m, or of
     its relaxed evaluator). o, st may be NULL. Cost 36 PK1 evaluations (18 without the error
     estimate is not offered: the estimate is always made). Returns LCE_OK or the law's error. */
LCEDEF lce_result lce_stab_moduli(double A[81], const lce_material_t *m, const double F0[9],
                                  const lce_stab_fd_options_t *o, lce_stab_fd_stats_t *st);
LCEDEF lce_result lce_stab_moduli_fn(double A[81], lce_stab_pk1_fn fn, void *ctx, const double F0[9],
                                     const lce_stab_fd_options_t *o, lce_stab_fd_stats_t *st);

/* lce_stab_relaxed_moduli: moduli of f W_R (table, scaled by mu) + (1-f) W_NH with bulk B at the free-
   top base state, every finite-difference point re-minimised by ONE CG seeded from the base
   microstructure (the paper's route). gamma, bs, st may be NULL. LCE_OK or the first law error. */
typedef struct lce_stab_seeded {
    const lce_table_t *tab;
    double seed[15];     /* microstructure (frame of F) every evaluation starts from */
    int have_seed;       /* 0: unseeded (lce_tab_exact with seed NULL) */
    double mu;           /* multiplies the table's energy and stress (table mu = 1) */
} lce_stab_seeded_t;
/* an lce_law_eval_fn: lce_tab_exact seeded from ctx (an lce_stab_seeded_t) */
LCEDEF lce_result lce_stab_seeded_eval(const void *ctx, const double F[9], double *W, double P[9], double n[3]);
LCEDEF lce_result lce_stab_relaxed_moduli(double A[81], double *gamma, const lce_table_t *t, double mu,
                                          double bulk, double f, const lce_stab_fd_options_t *o,
                                          lce_stab_fd_stats_t *st, lce_stab_base_stats_t *bs);

/* lce_stab_moduli_paper: the Supplement's listed moduli (LCE_STAB_PAPER_LCE: pure relaxed LCE,
   LCE_STAB_PAPER_FC: the mixture at f_c) and base-state gamma; transpose = 1 is the reading its
   equations EL(1)-(3) use (A_ijkl = W^{ji,lk}). LCE_ERR_ARGS for an unknown `which`. */
enum { LCE_STAB_PAPER_LCE = 0, LCE_STAB_PAPER_FC = 1 };
LCEDEF lce_result lce_stab_moduli_paper(double A[81], int which, int transpose, double *gamma);

/* lce_stab_eval: smallest eigenvalue of the energy form of the decaying modes at wave-vector angle
   theta [rad] from x (negative: unstable). LCE_ERR_RANGE if no decaying root (*min_eig = 0),
   LCE_ERR_NAN for non-finite moduli, LCE_ERR_NOCONV (Schur QR). info may be NULL. */
LCEDEF lce_result lce_stab_eval(double *min_eig, const double A[81], double theta, lce_stab_norm norm,
                                lce_stab_info_t *info);
/* lce_stab_impedance: the 3x3 Hermitian impedance Z (t0 = Z U0, row-major, real and imaginary parts)
     when three finite decaying roots exist (LCE_ERR_RANGE otherwise). */
LCEDEF lce_result lce_stab_impedance(double Zre[9], double Zim[9], const double A[81], double theta);
/* lce_stab_energy_k: a check, not a solver: energy per area of a decaying field by the volume
   integral (*E_vol) and by the surface form (*E_surf); both are proportional to k. c_reim: m complex
   amplitudes (m = the number of decaying roots, distinct roots assumed). */
LCEDEF lce_result lce_stab_energy_k(double *E_vol, double *E_surf, const double A[81], double theta, double k,
                                    const double *c_reim, int m);

/* Sweep and threshold search. */
typedef struct lce_stab_sweep_options {
    int steps;           /* theta grid 0 .. pi/2 in `steps` intervals, default 50                   */
    lce_stab_norm norm;  /* default LCE_STAB_NORM_IMPEDANCE                                         */
    int refine;          /* 1: golden-section refinement of the grid minimum to 1e-7 rad, default 1 */
    double theta_max;    /* default pi/2                                                            */
} lce_stab_sweep_options_t;
LCEDEF lce_stab_sweep_options_t lce_stab_sweep_options_default(void);

typedef struct lce_stab_sweep_stats {
    int evaluations;     /* lce_stab_eval calls                                                     */
    int nonelliptic;     /* grid angles where strong ellipticity fails (info.elliptic = 0)          */
    int degenerate;      /* grid angles where the paper form is ill-posed (info.degenerate)         */
    int regularized;     /* grid angles where a singular pencil was regularised                     */
    int norange;         /* grid angles without any decaying solution (counted as 0)               */
} lce_stab_sweep_stats_t;
/* lce_stab_sweep: curve[s] = min eigenvalue at theta = s theta_max / steps (s = 0..steps; curve may
     be NULL), and the minimum over theta (*theta_min, *eig_min). Angles where no decaying root exists
     count as 0 (marginal). st may be NULL. Returns LCE_OK or the first error of lce_stab_eval other
     than RANGE. */
LCEDEF lce_result lce_stab_sweep(double *theta_min, double *eig_min, double *curve, const double A[81],
                                 const lce_stab_sweep_options_t *o, lce_stab_sweep_stats_t *st);

/* Moduli as a function of a scalar parameter p (lambda_s, f, ...): fill A at p. */
typedef lce_result (*lce_stab_moduli_at_fn)(void *ctx, double p, double A[81]);

typedef struct lce_stab_find_stats {
    int iterations;      /* parameter evaluations (each a full sweep)                               */
    double bracket;      /* final bracket width in p                                                */
    double g_lo, g_hi;   /* min eigenvalue at the bracket ends                                       */
} lce_stab_find_stats_t;
/* lce_stab_find: the threshold p_c where g(p) = min_theta min_eig changes sign, between p_a and p_b
     (g(p_a) and g(p_b) must differ in sign), by Illinois regula falsi safeguarded with bisection, to
     |bracket| <= ptol (default 1e-7 if <= 0). *theta_c: the most unstable angle at the unstable end
     of the final bracket. Returns LCE_OK, LCE_ERR_ARGS (no sign change), or an evaluation error. */
LCEDEF lce_result lce_stab_find(double *p_c, double *theta_c, lce_stab_moduli_at_fn fn, void *ctx,
                                double p_a, double p_b, double ptol, const lce_stab_sweep_options_t *o,
                                lce_stab_find_stats_t *st);


/* ======================================================================================
   10. OUTPUT: SVG plots, PNG images and annotated maps (our own small encoders, no dependencies)
   ======================================================================================
   Every writer is atomic: it writes a temporary file in the destination's directory and renames
   it over `path` only when everything was written and closed; on any failure (open, write, ENOSPC,
   close, rename) the temporary is removed, an existing `path` is left as it was, and the result is
   LCE_ERR_IO. A path naming an existing non-regular file (a device such as /dev/null, a directory)
   is refused with LCE_ERR_IO before anything is created. */
typedef struct lce_svg_series {
    const double *x, *y;   /* n points; non-finite points are skipped (a line breaks there) */
    int n;
    const char *label;     /* legend text, NULL = none */
    const char *color;     /* CSS colour, NULL = automatic palette */
    int style;             /* 0 line, 1 markers (a scatter plot), 2 line and markers */
} lce_svg_series_t;

typedef struct lce_svg_band {  /* a shaded x-interval behind the curves, e.g. a microstructure order */
    double x0, x1;
    const char *color;         /* CSS colour, drawn with 25% opacity; NULL = grey */
    const char *label;         /* legend key; bands with equal label and colour share one key.
                                  NULL = no key (so give every band a label) */
} lce_svg_band_t;

typedef struct lce_svg_plot {
    const char *title, *xlabel, *ylabel;  /* may be NULL */
    int width, height;                    /* pixels; 0 = 640 x 420 */
    const lce_svg_series_t *series; int nseries;
    const lce_svg_band_t *bands; int nbands;
    int y_zero_line;                      /* 1: draw the line y = 0 */
    int legend;                           /* 0 (default): inside the first corner (top right, top left,
                                             bottom right, bottom left) that covers no point or line of
                                             any curve, else outside on the right; 1: always outside on
                                             the right; -1: no legend */
} lce_svg_plot_t;

/* Line/scatter plot with "nice" ticks fitted to the data, bands behind the curves, a legend that
   never covers a curve (keys drawn in each series' style, one swatch per band label). */
LCEDEF lce_result lce_svg_plot_write(const char *path, const lce_svg_plot_t *plot);
/* 8-bit RGB PNG of rgb[3 (y w + x) + c], row y = 0 at the top. Deflate-compressed (LZ77 + Huffman,
   per-row filter chosen by minimum sum of absolute differences); incompressible data costs at most
   5 bytes per 32 KB more than raw. LCE_ERR_ARGS on w, h <= 0 or w*h > 2^28; LCE_ERR_NOMEM; LCE_ERR_IO. */
LCEDEF lce_result lce_png_write_rgb(const char *path, int w, int h, const unsigned char *rgb);
/* Perceptual colour map (viridis anchors, linear between), t in [0,1] clamped, NaN -> t = 0. */
LCEDEF void lce_colormap(double t, unsigned char rgb[3]);

/* An annotated scalar-field map (zero fields take the defaults stated). */
typedef struct lce_image_map {
    const double *v; int nx, ny;  /* v[j*nx + i]: i along x, j along y, row j = 0 at the BOTTOM (y up) */
    double x0, x1, y0, y1;        /* axis ranges spanned by the image's outer edges (sample i covers
                                     [x0 + i dx, x0 + (i+1) dx]); x0 == x1: 0..nx, y0 == y1: 0..ny */
    double vmin, vmax;            /* colour range; !(vmax > vmin): the finite data range */
    const char *title, *xlabel, *ylabel, *vlabel;  /* NULL = none; printable ASCII (others print '?') */
    double arrow[2];              /* in-plane direction in axis units (e.g. the director n0), drawn in
                                     a box under the colour bar; (0,0) = none */
    const char *arrow_label;      /* text under the arrow, NULL = none */
    int scale;                    /* pixels per sample; 0 = auto (longer side about 600 px) */
} lce_image_map_t;

/* Writes `map` as a PNG: the field through lce_colormap (non-finite samples light grey), framed, with
   axis ticks and numbers, axis labels, a title, a numbered colour bar with its label, and the arrow.
   Text in a built-in 5x7 bitmap font, doubled when the plot is 400 px or more. LCE_ERR_ARGS on a
   NULL/empty field, scale < 0 or an image over 2^28 pixels; LCE_ERR_NOMEM; LCE_ERR_IO. */
LCEDEF lce_result lce_png_write_map(const char *path, const lce_image_map_t *map);
/* Compatibility wrapper: v[j*w + i] with row j = 0 at the TOP, `scale` pixels per sample (< 1: 1),
   axes in sample indices, numbered colour bar. vmin == vmax: the data range. */
LCEDEF lce_result lce_png_write_field(const char *path, int w, int h, const double *v, double vmin,
                                      double vmax, int scale);

#endif /* LCE_H */

/* ======================================================================================
   IMPLEMENTATION
   ====================================================================================== */
#ifdef LCE_IMPLEMENTATION
#ifndef LCE__IMPLEMENTATION_DONE
#define LCE__IMPLEMENTATION_DONE

/* ======================================================================================
   1. CONFIG, RESULTS, RANDOM NUMBERS
   ====================================================================================== */
#include <math.h>
#include <string.h>
#include <stdlib.h>
#include <stdio.h>
#include <float.h>
#include <time.h>
#ifdef _OPENMP
#include <omp.h>
#endif

#if defined(LCE_MALLOC) && defined(LCE_FREE) && defined(LCE_REALLOC)
/* all three overridden */
#elif !defined(LCE_MALLOC) && !defined(LCE_FREE) && !defined(LCE_REALLOC)
#define LCE_MALLOC(sz) malloc(sz)
#define LCE_REALLOC(p, sz) realloc(p, sz)
#define LCE_FREE(p) free(p)
#else
#error "lce.h: define all of LCE_MALLOC, LCE_REALLOC and LCE_FREE, or none of them"
#endif
#ifndef LCE_ASSERT
#include <assert.h>
#define LCE_ASSERT(x) assert(x)
#endif

#define LCE__PI 3.14159265358979323846

LCEDEF const char *lce_result_string(lce_result r)
{
    switch (r) {
    case LCE_OK: return "ok";
    case LCE_ERR_ARGS: return "invalid argument";
    case LCE_ERR_NOMEM: return "out of memory";
    case LCE_ERR_NOCONV: return "no convergence";
    case LCE_ERR_INVERTED: return "inverted element (det F <= 0)";
    case LCE_ERR_RANGE: return "value out of range";
    case LCE_ERR_IO: return "input/output error";
    case LCE_ERR_FORMAT: return "malformed, truncated or corrupt data";
    case LCE_ERR_NAN: return "non-finite number";
    case LCE_ERR_INTERRUPTED: return "interrupted";
    }
    return "unknown error";
}

static uint64_t lce__splitmix64(uint64_t *x)
{
    uint64_t z = (*x += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}

LCEDEF void lce_rng_seed(lce_rng_t *r, uint64_t seed)
{
    uint64_t x = seed;
    int i;
    for (i = 0; i < 4; i++) r->s[i] = lce__splitmix64(&x);
}

static uint64_t lce__rotl(uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }

LCEDEF uint64_t lce_rng_u64(lce_rng_t *r)
{
    uint64_t *s = r->s;
    uint64_t result = lce__rotl(s[1] * 5, 7) * 9;
    uint64_t t = s[1] << 17;
    s[2] ^= s[0]; s[3] ^= s[1]; s[1] ^= s[2]; s[0] ^= s[3];
    s[2] ^= t;
    s[3] = lce__rotl(s[3], 45);
    return result;
}

LCEDEF double lce_rng_uniform(lce_rng_t *r)
{
    return (double)(lce_rng_u64(r) >> 11) * (1.0 / 9007199254740992.0);
}

LCEDEF double lce_rng_normal(lce_rng_t *r)
{
    double u1 = 1.0 - lce_rng_uniform(r); /* (0, 1] so log is finite */
    double u2 = lce_rng_uniform(r);
    return sqrt(-2.0 * log(u1)) * cos(2.0 * LCE__PI * u2);
}

LCEDEF void lce_rng_split(lce_rng_t *out, uint64_t seed, uint64_t k)
{
    uint64_t x = seed ^ (0xD1B54A32D192ED03ull * (k + 1));
    lce_rng_seed(out, lce__splitmix64(&x));
}

/* ---- shared private helpers: wall clock, FNV-1a, little-endian files, temporary-then-rename -- */
/* Monotonic wall clock in seconds: omp_get_wtime with OpenMP, else POSIX clock_gettime (made
   visible under strict C99 by the feature macro at the top of this file), else C11 timespec_get
   (real time), else time() (1 s resolution). */
LCEDEF double lce_wall_seconds(void)
{
#if defined(_OPENMP)
    return omp_get_wtime();
#else
#if defined(CLOCK_MONOTONIC)
    struct timespec ts;
    if (clock_gettime(CLOCK_MONOTONIC, &ts) == 0) return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
#elif defined(TIME_UTC)
    struct timespec ts;
    if (timespec_get(&ts, TIME_UTC) == TIME_UTC) return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
#endif
    return (double)time(NULL);
#endif
}

/* 64-bit FNV-1a: h = (h ^ byte) * 0x100000001B3, from LCE_FNV1A_INIT. Checksums of files. */
LCEDEF uint64_t lce_fnv1a(uint64_t h, const void *data, size_t n)
{
    const unsigned char *p = (const unsigned char *)data;
    size_t i;
    for (i = 0; i < n; i++) { h ^= p[i]; h *= 0x100000001B3ull; }
    return h;
}

/* Files are little-endian on every host: items of `width` bytes are byte-reversed in place on a
   big-endian host (a no-op on little-endian ones) before writing and after reading. */
static int lce__host_big_endian(void) { const uint16_t one = 1; return *(const unsigned char *)&one == 0; }
static void lce__le_swap(void *p, size_t width, size_t count)
{
    unsigned char *b = (unsigned char *)p, t;
    size_t i, k;
    if (width < 2 || !lce__host_big_endian()) return;
    for (i = 0; i < count; i++, b += width)
        for (k = 0; k < width / 2; k++) { t = b[k]; b[k] = b[width - 1 - k]; b[width - 1 - k] = t; }
}
/* write count items of width bytes as little-endian, hashing the bytes written (hash may be NULL) */
static int lce__le_write(FILE *f, const void *p, size_t width, size_t count, uint64_t *hash)
{
    unsigned char buf[4096];
    const unsigned char *b = (const unsigned char *)p;
    size_t per = sizeof buf / (width ? width : 1), done = 0, n;
    if (!lce__host_big_endian()) {
        if (hash) *hash = lce_fnv1a(*hash, p, width * count);
        return fwrite(p, 1, width * count, f) == width * count;
    }
    while (done < count) {
        n = count - done < per ? count - done : per;
        memcpy(buf, b + done * width, n * width);
        lce__le_swap(buf, width, n);
        if (hash) *hash = lce_fnv1a(*hash, buf, n * width);
        if (fwrite(buf, 1, n * width, f) != n * width) return 0;
        done += n;
    }
    return 1;
}
/* read count little-endian items of width bytes, hashing the bytes read (hash may be NULL) */
static int lce__le_read(FILE *f, void *p, size_t width, size_t count, uint64_t *hash)
{
    if (fread(p, 1, width * count, f) != width * count) return 0;
    if (hash) *hash = lce_fnv1a(*hash, p, width * count);
    lce__le_swap(p, width, count);
    return 1;
}

#if defined(__unix__) || defined(__APPLE__)
#include <sys/types.h>
#include <sys/stat.h>
#endif

/* ---- shared helpers: hash, clock, little-endian ---- */
#if defined(__GNUC__) || defined(__clang__)
#define LCE__MAYBE_UNUSED __attribute__((unused)) /* shared helpers some programs never call */
#else
#define LCE__MAYBE_UNUSED
#endif
LCE__MAYBE_UNUSED static void lce__put_u32(unsigned char *p, uint32_t v)
{
    p[0] = (unsigned char)v; p[1] = (unsigned char)(v >> 8);
    p[2] = (unsigned char)(v >> 16); p[3] = (unsigned char)(v >> 24);
}
LCE__MAYBE_UNUSED static uint32_t lce__get_u32(const unsigned char *p)
{
    return (uint32_t)p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16 | (uint32_t)p[3] << 24;
}
LCE__MAYBE_UNUSED static void lce__put_u64(unsigned char *p, uint64_t v)
{
    lce__put_u32(p, (uint32_t)v); lce__put_u32(p + 4, (uint32_t)(v >> 32));
}
LCE__MAYBE_UNUSED static uint64_t lce__get_u64(const unsigned char *p)
{
    return (uint64_t)lce__get_u32(p) | (uint64_t)lce__get_u32(p + 4) << 32;
}
LCE__MAYBE_UNUSED static void lce__put_f64(unsigned char *p, double x)
{
    uint64_t u;
    memcpy(&u, &x, 8);
    lce__put_u64(p, u);
}
LCE__MAYBE_UNUSED static double lce__get_f64(const unsigned char *p)
{
    uint64_t u = lce__get_u64(p);
    double x;
    memcpy(&x, &u, 8);
    return x;
}
static void lce__put_be32(unsigned char *p, uint32_t v) /* PNG is big-endian */
{
    p[0] = (unsigned char)(v >> 24); p[1] = (unsigned char)(v >> 16);
    p[2] = (unsigned char)(v >> 8); p[3] = (unsigned char)v;
}

/* ---- shared helpers: atomic file writes ---- */
typedef struct lce__file {
    FILE *fp;    /* write through this (fwrite, fprintf); errors are collected by ferror at commit */
    char *tmp;   /* temporary name, then the destination's copy after its terminating 0 */
    char *path;
} lce__file_t;

#ifdef LCE_TEST_FAULTS
static int lce__test_fault_commit = 0; /* tests: 1 makes the next commit fail as a full disk would */
#define LCE__FAULT_COMMIT() (lce__test_fault_commit ? (lce__test_fault_commit = 0, 1) : 0)
#else
#define LCE__FAULT_COMMIT() 0
#endif

/* Opens a new temporary file next to `path` (mode "wb" or "w"). LCE_ERR_ARGS on an empty path,
   LCE_ERR_IO (nothing created) if path is an existing non-regular file or the directory refuses. */
static lce_result lce__file_begin(lce__file_t *f, const char *path, const char *mode)
{
    static unsigned long serial = 0;
    size_t n;
    int k;
    char m[4];
    f->fp = NULL; f->tmp = f->path = NULL;
    if (!path || !*path || !mode || strlen(mode) > 2) return LCE_ERR_ARGS;
#if defined(S_ISREG)
    {
        struct stat st;
        if (stat(path, &st) == 0 && !S_ISREG(st.st_mode)) return LCE_ERR_IO;
    }
#endif
    strcpy(m, mode);
#if defined(__STDC_VERSION__) && __STDC_VERSION__ >= 201112L
    strcat(m, "x"); /* C11 exclusive create: a name taken meanwhile is never overwritten */
#endif
    n = strlen(path);
    f->tmp = (char *)LCE_MALLOC(2 * n + 32);
    if (!f->tmp) return LCE_ERR_NOMEM;
    f->path = f->tmp + n + 24;
    memcpy(f->path, path, n + 1);
    for (k = 0; k < 64; k++) {
        /* a name unlikely to be shared by another writer: counter, clock and a stack address */
        uint64_t h = LCE_FNV1A_INIT;
        double t = lce_wall_seconds();
        FILE *probe;
        void *here = &probe;
        serial++;
        h = lce_fnv1a(h, &serial, sizeof serial);
        h = lce_fnv1a(h, &t, sizeof t);
        h = lce_fnv1a(h, &here, sizeof here);
        sprintf(f->tmp, "%s.tmp%08lx", path, (unsigned long)(h & 0xfffffffful));
        probe = fopen(f->tmp, "rb");
        if (probe) { fclose(probe); continue; } /* taken: draw another name */
        f->fp = fopen(f->tmp, m);
        if (f->fp) return LCE_OK;
        break; /* the directory refuses (missing, read-only, not a directory) */
    }
    LCE_FREE(f->tmp);
    f->tmp = f->path = NULL;
    return LCE_ERR_IO;
}

/* Discards the temporary file (closed and removed); f may be already committed or aborted. */
LCE__MAYBE_UNUSED static void lce__file_abort(lce__file_t *f)
{
    if (f->fp) fclose(f->fp);
    if (f->tmp) { remove(f->tmp); LCE_FREE(f->tmp); }
    f->fp = NULL; f->tmp = f->path = NULL;
}

/* Closes the temporary and renames it over the destination; LCE_ERR_IO (temporary removed, the
   destination untouched) if any write failed, the close failed or the rename failed. */
static lce_result lce__file_commit(lce__file_t *f)
{
    int ok;
    if (!f->fp || !f->tmp) { lce__file_abort(f); return LCE_ERR_IO; }
    ok = !ferror(f->fp) && !LCE__FAULT_COMMIT();
    ok = (fclose(f->fp) == 0) && ok; /* fclose flushes: a full disk shows here */
    f->fp = NULL;
    if (ok && rename(f->tmp, f->path) != 0) {
#ifdef _WIN32
        /* Windows rename does not replace: remove, then rename (not atomic there) */
        ok = remove(f->path) == 0 && rename(f->tmp, f->path) == 0;
#else
        ok = 0;
#endif
    }
    if (!ok) remove(f->tmp);
    LCE_FREE(f->tmp);
    f->tmp = f->path = NULL;
    return ok ? LCE_OK : LCE_ERR_IO;
}

/* Event counters shared by threads (tables' out-of-range evaluations): atomic under OpenMP. */
static long lce__count_read(long *c)
{
    long v;
#ifdef _OPENMP
#pragma omp atomic read
    v = *c;
#else
    v = *c;
#endif
    return v;
}
static void lce__count_reset(long *c)
{
#ifdef _OPENMP
#pragma omp atomic write
    *c = 0;
#else
    *c = 0;
#endif
}
static void lce__count_add(long *c)
{
#ifdef _OPENMP
#pragma omp atomic
    (*c)++;
#else
    (*c)++;
#endif
}

/* ======================================================================================
   2. 3x3 ALGEBRA
   ====================================================================================== */
LCEDEF void lce_m3_identity(double o[9])
{
    int i;
    for (i = 0; i < 9; i++) o[i] = (i % 4 == 0) ? 1.0 : 0.0;
}
LCEDEF void lce_m3_copy(double o[9], const double a[9]) { memmove(o, a, 9 * sizeof(double)); }
LCEDEF void lce_m3_transpose(double o[9], const double a[9])
{
    double t[9];
    int i, j;
    for (i = 0; i < 3; i++) for (j = 0; j < 3; j++) t[3 * j + i] = a[3 * i + j];
    memcpy(o, t, sizeof t);
}
LCEDEF void lce_m3_mul(double o[9], const double a[9], const double b[9])
{
    double t[9];
    int i, j;
    for (i = 0; i < 3; i++)
        for (j = 0; j < 3; j++)
            t[3 * i + j] = a[3 * i] * b[j] + a[3 * i + 1] * b[3 + j] + a[3 * i + 2] * b[6 + j];
    memcpy(o, t, sizeof t);
}
LCEDEF void lce_m3_mul_tn(double o[9], const double a[9], const double b[9])
{
    double t[9];
    int i, j;
    for (i = 0; i < 3; i++)
        for (j = 0; j < 3; j++)
            t[3 * i + j] = a[i] * b[j] + a[3 + i] * b[3 + j] + a[6 + i] * b[6 + j];
    memcpy(o, t, sizeof t);
}
LCEDEF void lce_m3_mul_nt(double o[9], const double a[9], const double b[9])
{
    double t[9];
    int i, j;
    for (i = 0; i < 3; i++)
        for (j = 0; j < 3; j++)
            t[3 * i + j] = a[3 * i] * b[3 * j] + a[3 * i + 1] * b[3 * j + 1] + a[3 * i + 2] * b[3 * j + 2];
    memcpy(o, t, sizeof t);
}
LCEDEF void lce_m3_add(double o[9], const double a[9], const double b[9])
{
    int i;
    for (i = 0; i < 9; i++) o[i] = a[i] + b[i];
}
LCEDEF void lce_m3_sub(double o[9], const double a[9], const double b[9])
{
    int i;
    for (i = 0; i < 9; i++) o[i] = a[i] - b[i];
}
LCEDEF void lce_m3_scale(double o[9], const double a[9], double s)
{
    int i;
    for (i = 0; i < 9; i++) o[i] = a[i] * s;
}
LCEDEF void lce_m3_axpy(double y[9], double s, const double x[9])
{
    int i;
    for (i = 0; i < 9; i++) y[i] += s * x[i];
}
LCEDEF double lce_m3_det(const double a[9])
{
    return a[0] * (a[4] * a[8] - a[5] * a[7]) - a[1] * (a[3] * a[8] - a[5] * a[6]) +
           a[2] * (a[3] * a[7] - a[4] * a[6]);
}
LCEDEF double lce_m3_trace(const double a[9]) { return a[0] + a[4] + a[8]; }
LCEDEF double lce_m3_ddot(const double a[9], const double b[9])
{
    double s = 0;
    int i;
    for (i = 0; i < 9; i++) s += a[i] * b[i];
    return s;
}
LCEDEF double lce_m3_norm(const double a[9]) { return sqrt(lce_m3_ddot(a, a)); }
LCEDEF void lce_m3_cof(double o[9], const double a[9])
{
    double t[9];
    t[0] = a[4] * a[8] - a[5] * a[7];
    t[1] = a[5] * a[6] - a[3] * a[8];
    t[2] = a[3] * a[7] - a[4] * a[6];
    t[3] = a[2] * a[7] - a[1] * a[8];
    t[4] = a[0] * a[8] - a[2] * a[6];
    t[5] = a[1] * a[6] - a[0] * a[7];
    t[6] = a[1] * a[5] - a[2] * a[4];
    t[7] = a[2] * a[3] - a[0] * a[5];
    t[8] = a[0] * a[4] - a[1] * a[3];
    memcpy(o, t, sizeof t);
}
LCEDEF double lce_m3_inv(double o[9], const double a[9])
{
    double c[9], d;
    lce_m3_cof(c, a);
    d = a[0] * c[0] + a[1] * c[1] + a[2] * c[2];
    if (d == 0.0) return 0.0;
    lce_m3_transpose(c, c);
    lce_m3_scale(o, c, 1.0 / d);
    return d;
}
LCEDEF void lce_m3_outer(double o[9], const double a[3], const double b[3])
{
    double t[9];
    int i, j;
    for (i = 0; i < 3; i++) for (j = 0; j < 3; j++) t[3 * i + j] = a[i] * b[j];
    memcpy(o, t, sizeof t);
}
LCEDEF void lce_m3_mv(double o[3], const double a[9], const double v[3])
{
    double t[3];
    t[0] = a[0] * v[0] + a[1] * v[1] + a[2] * v[2];
    t[1] = a[3] * v[0] + a[4] * v[1] + a[5] * v[2];
    t[2] = a[6] * v[0] + a[7] * v[1] + a[8] * v[2];
    memcpy(o, t, sizeof t);
}
LCEDEF void lce_m3_mtv(double o[3], const double a[9], const double v[3])
{
    double t[3];
    t[0] = a[0] * v[0] + a[3] * v[1] + a[6] * v[2];
    t[1] = a[1] * v[0] + a[4] * v[1] + a[7] * v[2];
    t[2] = a[2] * v[0] + a[5] * v[1] + a[8] * v[2];
    memcpy(o, t, sizeof t);
}
LCEDEF void lce_m3_rot_axis(double o[9], const double axis[3], double ang)
{
    double n[3], c = cos(ang), s = sin(ang), C;
    memcpy(n, axis, sizeof n);
    lce_v3_normalize(n);
    C = 1.0 - c;
    o[0] = c + n[0] * n[0] * C;        o[1] = n[0] * n[1] * C - n[2] * s; o[2] = n[0] * n[2] * C + n[1] * s;
    o[3] = n[1] * n[0] * C + n[2] * s; o[4] = c + n[1] * n[1] * C;        o[5] = n[1] * n[2] * C - n[0] * s;
    o[6] = n[2] * n[0] * C - n[1] * s; o[7] = n[2] * n[1] * C + n[0] * s; o[8] = c + n[2] * n[2] * C;
}
LCEDEF void lce_m3_rot_random(double o[9], lce_rng_t *rng)
{
    double q[4], nn = 0;
    int i;
    do {
        nn = 0;
        for (i = 0; i < 4; i++) { q[i] = lce_rng_normal(rng); nn += q[i] * q[i]; }
    } while (nn < 1e-12);
    nn = 1.0 / sqrt(nn);
    for (i = 0; i < 4; i++) q[i] *= nn;
    {
        double w = q[0], x = q[1], y = q[2], z = q[3];
        o[0] = 1 - 2 * (y * y + z * z); o[1] = 2 * (x * y - w * z);     o[2] = 2 * (x * z + w * y);
        o[3] = 2 * (x * y + w * z);     o[4] = 1 - 2 * (x * x + z * z); o[5] = 2 * (y * z - w * x);
        o[6] = 2 * (x * z - w * y);     o[7] = 2 * (y * z + w * x);     o[8] = 1 - 2 * (x * x + y * y);
    }
}
LCEDEF void lce_m3_spont(double o[9], const double n[3], double l)
{
    double p = 1.0 / sqrt(l);
    int i, j;
    for (i = 0; i < 3; i++)
        for (j = 0; j < 3; j++) o[3 * i + j] = (l - p) * n[i] * n[j] + (i == j ? p : 0.0);
}
LCEDEF double lce_v3_dot(const double a[3], const double b[3]) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
LCEDEF void lce_v3_cross(double o[3], const double a[3], const double b[3])
{
    double t[3];
    t[0] = a[1] * b[2] - a[2] * b[1];
    t[1] = a[2] * b[0] - a[0] * b[2];
    t[2] = a[0] * b[1] - a[1] * b[0];
    memcpy(o, t, sizeof t);
}
LCEDEF double lce_v3_norm(const double a[3]) { return sqrt(lce_v3_dot(a, a)); }
LCEDEF double lce_v3_normalize(double v[3])
{
    double n = lce_v3_norm(v);
    if (n > 0) { v[0] /= n; v[1] /= n; v[2] /= n; }
    return n;
}
LCEDEF int lce_m3_isfinite(const double a[9])
{
    int i;
    for (i = 0; i < 9; i++) if (!(a[i] - a[i] == 0.0)) return 0;
    return 1;
}

/* ======================================================================================
   3. EIGEN-SOLVERS: symmetric 3x3 (Jacobi, analytic), SVD and polar; complex Schur and LU
   ====================================================================================== */

/* ---- symmetric 3x3 ------------------------------------------------------------------------ */

/* Sort eigenpairs ascending and make V a rotation (det +1). */
static void lce__eig_sort(double w[3], double V[9])
{
    int i, j, k;
    for (i = 0; i < 2; i++) {
        k = i;
        for (j = i + 1; j < 3; j++) if (w[j] < w[k]) k = j;
        if (k != i) {
            double t = w[i]; w[i] = w[k]; w[k] = t;
            for (j = 0; j < 3; j++) { t = V[3 * j + i]; V[3 * j + i] = V[3 * j + k]; V[3 * j + k] = t; }
        }
    }
    if (lce_m3_det(V) < 0) for (j = 0; j < 3; j++) V[3 * j + 2] = -V[3 * j + 2];
}

/* Read the upper triangle, shift by the mean eigenvalue m = tr/3 and scale by s = max |entry| of
   the deviator, so the iteration always works on numbers of order one: d = (A - m I) / s. */
static int lce__eig_deviator(const double A[9], double d[9], double *m, double *s)
{
    double a00 = A[0], a01 = A[1], a02 = A[2], a11 = A[4], a12 = A[5], a22 = A[8], mx, inv, sum;
    int i;
    *m = (a00 + a11 + a22) * (1.0 / 3.0);
    d[0] = a00 - *m; d[4] = a11 - *m; d[8] = a22 - *m;
    d[1] = d[3] = a01; d[2] = d[6] = a02; d[5] = d[7] = a12;
    mx = fabs(d[0]);
    sum = d[0] + d[1] + d[2] + d[4] + d[5] + d[8] + *m; /* NaN/Inf anywhere poisons the sum */
    if (!(sum - sum == 0.0)) return 0;
    for (i = 1; i < 9; i++) mx = fabs(d[i]) > mx ? fabs(d[i]) : mx;
    *s = mx;
    if (mx > 0) {
        inv = 1.0 / mx;
        if (inv - inv == 0.0) for (i = 0; i < 9; i++) d[i] *= inv;
        else for (i = 0; i < 9; i++) d[i] /= mx; /* subnormal mx: 1/mx overflows */
    }
    return 1;
}

/* Same without the scaling, for the analytic paths when every entry is within [1e-60, 1e60]
   of one (then p^3 and the determinant cannot over- or underflow): *s = 1. Returns 0 for
   non-finite input, 2 when the caller must use the scaled version. */
static int lce__eig_deviator_unscaled(const double A[9], double d[9], double *m, double *s)
{
    double mx, sum;
    *m = (A[0] + A[4] + A[8]) * (1.0 / 3.0);
    d[0] = A[0] - *m; d[4] = A[4] - *m; d[8] = A[8] - *m;
    d[1] = d[3] = A[1]; d[2] = d[6] = A[2]; d[5] = d[7] = A[5];
    sum = d[0] + d[1] + d[2] + d[4] + d[5] + d[8] + *m;
    if (!(sum - sum == 0.0)) return 0;
    mx = d[0] * d[0] + d[4] * d[4] + d[8] * d[8] + d[1] * d[1] + d[2] * d[2] + d[5] * d[5];
    *s = mx > 0 ? 1.0 : 0.0;
    if (mx > 1e120 || (mx < 1e-120 && mx > 0)) return lce__eig_deviator(A, d, m, s) ? 2 : 0;
    return 1;
}

/* Cyclic Jacobi on a symmetric, O(1)-scaled matrix d (full storage). Rotations annihilate d_pq
   with the stable small-angle formula t = sgn(theta) / (|theta| + sqrt(theta^2 + 1)). Stops when
   every off-diagonal entry is below 1e-19 |d| (then eigenvalue errors are below eps^2-level
   and the eigenvectors are accurate to round-off), at most 50 sweeps. */
static int lce__jacobi3(double d[9], double V[9])
{
    static const int P[3] = {0, 0, 1}, Q[3] = {1, 2, 2};
    int sweep, r;
    double tol = 1e-19 * lce_m3_norm(d); /* relative: callers may pass an unscaled deviator */
    lce_m3_identity(V);
    for (sweep = 0; sweep < 50; sweep++) {
        double off = fabs(d[1]) + fabs(d[2]) + fabs(d[5]);
        if (off <= tol) return 1;
        for (r = 0; r < 3; r++) {
            int p = P[r], q = Q[r], k;
            double apq = d[3 * p + q], th, t, c, s, tau;
            if (fabs(apq) < 1e-300) continue;
            th = (d[3 * q + q] - d[3 * p + p]) / (2.0 * apq);
            t = 1.0 / (fabs(th) + sqrt(th * th + 1.0));
            if (th < 0) t = -t;
            if (fabs(th) > 1e150) t = 0.5 / th; /* th^2 would overflow */
            c = 1.0 / sqrt(t * t + 1.0);
            s = t * c;
            tau = s / (1.0 + c);
            d[3 * p + p] -= t * apq;
            d[3 * q + q] += t * apq;
            d[3 * p + q] = d[3 * q + p] = 0.0;
            for (k = 0; k < 3; k++) {
                if (k != p && k != q) {
                    double dkp = d[3 * k + p], dkq = d[3 * k + q];
                    d[3 * k + p] = d[3 * p + k] = dkp - s * (dkq + tau * dkp);
                    d[3 * k + q] = d[3 * q + k] = dkq + s * (dkp - tau * dkq);
                }
                {
                    double vkp = V[3 * k + p], vkq = V[3 * k + q];
                    V[3 * k + p] = vkp - s * (vkq + tau * vkp);
                    V[3 * k + q] = vkq + s * (vkp - tau * vkq);
                }
            }
        }
    }
    return 0;
}

/* lce_eig3_sym: eigen-decomposition of a symmetric 3x3 matrix (only the upper triangle is read).
     w[0] <= w[1] <= w[2] ascending; V column k (V[3*i+k], i = 0..2) is the unit eigenvector of
     w[k]; V is orthonormal with det V = +1.
   Method: cyclic Jacobi on the deviator A - tr(A)/3 I scaled to unit size. Shifting first keeps
     the eigenvalue splitting of nearly isotropic matrices (C = F^T F at strains of 1e-3 or 1e-8)
     instead of losing it against the trace. Scaling makes any magnitude (1e-150..1e150) safe.
   Accuracy: residual |A v_k - w_k v_k| <= 8 eps |A|_F, |V^T V - I| <= 8 eps, eigenvalue errors
     <= 8 eps |A - tr(A)/3 I|_F (absolute, so the splitting of a near-multiple of I is accurate).
   Cost: ~ 4 sweeps of 3 rotations. Returns LCE_OK, or LCE_ERR_NAN for a
     non-finite input (outputs then NaN), LCE_ERR_NOCONV if 50 sweeps did not converge (never
     observed; result is the last iterate). */
LCEDEF lce_result lce_eig3_sym(const double A[9], double w[3], double V[9])
{
    double d[9], m, s;
    int ok;
    if (!lce__eig_deviator(A, d, &m, &s)) {
        int i;
        for (i = 0; i < 3; i++) w[i] = NAN;
        for (i = 0; i < 9; i++) V[i] = NAN;
        return LCE_ERR_NAN;
    }
    if (s == 0.0) { /* a multiple of the identity: any basis is an eigenbasis */
        w[0] = w[1] = w[2] = m;
        lce_m3_identity(V);
        return LCE_OK;
    }
    ok = lce__jacobi3(d, V);
    w[0] = m + s * d[0]; w[1] = m + s * d[4]; w[2] = m + s * d[8];
    lce__eig_sort(w, V);
    return ok ? LCE_OK : LCE_ERR_NOCONV;
}

/* Unit vector spanning the null space of the (nearly) rank-2 symmetric matrix r (rows r0,r1,r2):
   the largest of the three row cross products. Returns its squared norm before normalisation. */
static double lce__null_vector(const double r[9], double v[3])
{
    double c[3][3], n[3];
    int k, best = 0;
    lce_v3_cross(c[0], r, r + 3);
    lce_v3_cross(c[1], r, r + 6);
    lce_v3_cross(c[2], r + 3, r + 6);
    for (k = 0; k < 3; k++) n[k] = lce_v3_dot(c[k], c[k]);
    if (n[1] > n[best]) best = 1;
    if (n[2] > n[best]) best = 2;
    if (n[best] > 0) {
        double inv = 1.0 / sqrt(n[best]);
        v[0] = c[best][0] * inv; v[1] = c[best][1] * inv; v[2] = c[best][2] * inv;
    }
    return n[best];
}

/* Roots of the scaled deviator's characteristic polynomial (trace zero): with p^2 = tr(d^2)/6
   and r = det(d/p)/2, the roots are 2p cos(phi + 2 pi k/3), phi = acos(r)/3, in [-2p, 2p]. */
static void lce__trig_roots(const double d[9], double e[3])
{
    double p2 = (d[0] * d[0] + d[4] * d[4] + d[8] * d[8] +
                 2.0 * (d[1] * d[1] + d[2] * d[2] + d[5] * d[5])) * (1.0 / 6.0);
    double p, r, phi, c, sn;
    if (p2 == 0.0) { e[0] = e[1] = e[2] = 0.0; return; }
    p = sqrt(p2);
    r = 0.5 * lce_m3_det(d) / (p2 * p); /* d is O(1) after scaling: p^3 cannot underflow */
    if (r > 1) r = 1;
    if (r < -1) r = -1;
    phi = acos(r) * (1.0 / 3.0);
    c = cos(phi);
    sn = sqrt(1.0 - c * c); /* sin(phi) >= 0 for phi in [0, pi/3] */
    e[2] = 2.0 * p * c;                                     /* largest  */
    e[0] = p * (-c - 1.7320508075688772 * sn);              /* 2p cos(phi + 2pi/3): smallest */
    e[1] = -e[0] - e[2];                                    /* trace zero */
}

#define LCE__FAST_GAP 1e-2 /* relative gap below which the analytic vectors are not trusted */

/* lce_eig3_sym_fast: analytic path (trigonometric roots of the deviator's characteristic cubic,
     eigenvectors from cross products of rows of A - w I), accurate to ~1e-15 |A| in eigenvalues.
     Its eigenvectors lose accuracy as eps |A| / gap, so when any gap between eigenvalues is below
     1e-2 |dev A| it falls back to lce_eig3_sym (returned flag *fallback = 1, may be NULL).
     Same contract and accuracy as lce_eig3_sym; cheaper on well-separated spectra (make bench). */
LCEDEF lce_result lce_eig3_sym_fast(const double A[9], double w[3], double V[9], int *fallback)
{
    double d[9], m, s, e[3], r[9], v0[3], v2[3], v1[3], scale;
    int k;
    if (fallback) *fallback = 0;
    if (!lce__eig_deviator_unscaled(A, d, &m, &s)) return lce_eig3_sym(A, w, V);
    if (s == 0.0) { w[0] = w[1] = w[2] = m; lce_m3_identity(V); return LCE_OK; }
    lce__trig_roots(d, e);
    scale = fabs(e[0]) > fabs(e[2]) ? fabs(e[0]) : fabs(e[2]);
    if (e[1] - e[0] < LCE__FAST_GAP * scale || e[2] - e[1] < LCE__FAST_GAP * scale) {
        if (fallback) *fallback = 1;
        return lce_eig3_sym(A, w, V);
    }
    memcpy(r, d, sizeof r);
    r[0] -= e[0]; r[4] -= e[0]; r[8] -= e[0];
    lce__null_vector(r, v0);
    memcpy(r, d, sizeof r);
    r[0] -= e[2]; r[4] -= e[2]; r[8] -= e[2];
    lce__null_vector(r, v2);
    { /* re-orthogonalise v2 against v0 (their errors are ~eps/gap), complete right-handed */
        double c = lce_v3_dot(v0, v2);
        for (k = 0; k < 3; k++) v2[k] -= c * v0[k];
        lce_v3_normalize(v2);
        lce_v3_cross(v1, v2, v0);
    }
    for (k = 0; k < 3; k++) { V[3 * k] = v0[k]; V[3 * k + 1] = v1[k]; V[3 * k + 2] = v2[k]; }
    { /* Rayleigh quotients: eigenvalue error becomes quadratic in the vector error */
        double t[3];
        lce_m3_mv(t, d, v0); w[0] = m + s * lce_v3_dot(v0, t);
        lce_m3_mv(t, d, v1); w[1] = m + s * lce_v3_dot(v1, t);
        lce_m3_mv(t, d, v2); w[2] = m + s * lce_v3_dot(v2, t);
    }
    lce__eig_sort(w, V); /* a deviator that is pure round-off noise can come out unordered */
    return LCE_OK;
}

/* Lowest eigenpair only (the director of W_NI, the top of -B for W_I): analytic, with Jacobi
   fallback when the lowest gap is below LCE__FAST_GAP of the deviator scale. Accuracy as
   lce_eig3_sym for the returned pair. Returns 0 for non-finite input. */
static int lce__eig3_lowest(const double A[9], double *w, double v[3])
{
    double d[9], m, s, e[3], r[9], scale, t[3];
    if (!lce__eig_deviator_unscaled(A, d, &m, &s)) { *w = NAN; v[0] = v[1] = v[2] = NAN; return 0; }
    if (s == 0.0) { *w = m; v[0] = 1; v[1] = 0; v[2] = 0; return 1; }
    lce__trig_roots(d, e);
    scale = fabs(e[0]) > fabs(e[2]) ? fabs(e[0]) : fabs(e[2]);
    if (e[1] - e[0] < LCE__FAST_GAP * scale) {
        double W3[3], V[9];
        int ok = lce__jacobi3(d, V);
        W3[0] = d[0]; W3[1] = d[4]; W3[2] = d[8];
        lce__eig_sort(W3, V);
        *w = m + s * W3[0];
        v[0] = V[0]; v[1] = V[3]; v[2] = V[6];
        (void)ok; /* 50 sweeps always suffice in practice; the pair is the last iterate */
        return 1;
    }
    memcpy(r, d, sizeof r);
    r[0] -= e[0]; r[4] -= e[0]; r[8] -= e[0];
    lce__null_vector(r, v);
    lce_m3_mv(t, d, v);
    *w = m + s * lce_v3_dot(v, t);
    return 1;
}

LCEDEF lce_result lce_svd3(const double F[9], double U[9], double s[3], double V[9])
{
    double C[9], w[3], u[3][3], v[3][3], det = lce_m3_det(F);
    lce_result r;
    int k;
    lce_m3_mul_tn(C, F, F);
    r = lce_eig3_sym(C, w, V);
    if (r == LCE_ERR_NAN) return r;
    for (k = 0; k < 3; k++) {
        v[k][0] = V[k]; v[k][1] = V[3 + k]; v[k][2] = V[6 + k];
        s[k] = sqrt(w[k] > 0 ? w[k] : 0.0);
    }
    if (s[2] == 0.0) { lce_m3_identity(U); s[0] = s[1] = 0; return r; }
    lce_m3_mv(u[2], F, v[2]);
    lce_v3_normalize(u[2]);
    lce_m3_mv(u[1], F, v[1]);
    {
        double c = lce_v3_dot(u[1], u[2]);
        for (k = 0; k < 3; k++) u[1][k] -= c * u[2][k];
    }
    if (lce_v3_normalize(u[1]) <= 1e-300 * s[2]) { /* rank one: any unit vector normal to u2 */
        double a[3] = {1, 0, 0};
        if (fabs(u[2][0]) > 0.6) { a[0] = 0; a[1] = 1; }
        lce_v3_cross(u[1], u[2], a);
        lce_v3_normalize(u[1]);
    }
    lce_v3_cross(u[0], u[1], u[2]);
    for (k = 0; k < 3; k++) { U[3 * k] = u[0][k]; U[3 * k + 1] = u[1][k]; U[3 * k + 2] = u[2][k]; }
    s[0] = (s[1] > 0) ? det / (s[1] * s[2]) : 0.0;
    return r;
}

LCEDEF lce_result lce_polar(const double F[9], double R[9], double Us[9])
{
    double U[9], s[3], V[9], D[9];
    lce_result r;
    if (!(lce_m3_det(F) > 0)) return LCE_ERR_INVERTED;
    r = lce_svd3(F, U, s, V);
    if (r == LCE_ERR_NAN) return r;
    lce_m3_mul_nt(R, U, V);
    memset(D, 0, sizeof D);
    D[0] = s[0]; D[4] = s[1]; D[8] = s[2];
    lce_m3_mul(D, V, D);
    lce_m3_mul_nt(Us, D, V);
    return r;
}

/* ---- complex arithmetic, Schur form, LU and Hermitian eigen-solver (used by section 9) ---- */

/* Small complex arithmetic (a struct, so the header stays valid C++ and C89-compatible in spirit). */
typedef struct lce__cx { double re, im; } lce__cx;
static lce__cx lce__c(double re, double im) { lce__cx z; z.re = re; z.im = im; return z; }
static lce__cx lce__cadd(lce__cx a, lce__cx b) { return lce__c(a.re + b.re, a.im + b.im); }
static lce__cx lce__csub(lce__cx a, lce__cx b) { return lce__c(a.re - b.re, a.im - b.im); }
static lce__cx lce__cmul(lce__cx a, lce__cx b)
{
    return lce__c(a.re * b.re - a.im * b.im, a.re * b.im + a.im * b.re);
}
static lce__cx lce__cconj(lce__cx a) { return lce__c(a.re, -a.im); }
static lce__cx lce__cmulc(lce__cx a, lce__cx b) /* conj(a) b */
{
    return lce__c(a.re * b.re + a.im * b.im, a.re * b.im - a.im * b.re);
}
static lce__cx lce__cscl(lce__cx a, double s) { return lce__c(a.re * s, a.im * s); }
static double lce__cabs(lce__cx a) { return hypot(a.re, a.im); }
static lce__cx lce__cdiv(lce__cx a, lce__cx b) /* Smith's algorithm */
{
    double r, d;
    if (fabs(b.re) >= fabs(b.im)) {
        if (b.re == 0.0) return lce__c(a.re / 0.0, a.im / 0.0);
        r = b.im / b.re; d = b.re + r * b.im;
        return lce__c((a.re + a.im * r) / d, (a.im - a.re * r) / d);
    }
    r = b.re / b.im; d = b.im + r * b.re;
    return lce__c((a.re * r + a.im) / d, (a.im * r - a.re) / d);
}
static lce__cx lce__csqrt(lce__cx a)
{
    double m = lce__cabs(a), x, y;
    if (m == 0.0) return lce__c(0, 0);
    x = sqrt(0.5 * (m + fabs(a.re)));
    y = 0.5 * a.im / x;
    if (a.re >= 0) return lce__c(x, y);
    return lce__c(fabs(y), a.im >= 0 ? x : -x);
}

#define LCE__SN 6 /* the first-order system size */

/* Givens G = [[c, s], [-conj s, c]] (c real) with G (x, y)^T = (r, 0)^T. */
static void lce__cgivens(lce__cx x, lce__cx y, double *c, lce__cx *s)
{
    double ax = lce__cabs(x), ay = lce__cabs(y), rho;
    if (ay == 0.0) { *c = 1.0; *s = lce__c(0, 0); return; }
    if (ax == 0.0) { *c = 0.0; *s = lce__cscl(lce__cconj(y), 1.0 / ay); return; }
    rho = hypot(ax, ay);
    *c = ax / rho;
    *s = lce__cscl(lce__cmul(lce__cscl(x, 1.0 / ax), lce__cconj(y)), 1.0 / rho);
}
/* rows r, r+1 of the n x n matrix H (columns j0..n-1) <- G rows */
static void lce__crot_rows(lce__cx *H, int n, int r, int j0, double c, lce__cx s)
{
    int j;
    for (j = j0; j < n; j++) {
        lce__cx h1 = H[r * n + j], h2 = H[(r + 1) * n + j];
        H[r * n + j] = lce__cadd(lce__cscl(h1, c), lce__cmul(s, h2));
        H[(r + 1) * n + j] = lce__csub(lce__cscl(h2, c), lce__cmul(lce__cconj(s), h1));
    }
}
/* columns r, r+1 (rows 0..i1-1) <- times G^H */
static void lce__crot_cols(lce__cx *H, int n, int r, int i1, double c, lce__cx s)
{
    int i;
    for (i = 0; i < i1; i++) {
        lce__cx h1 = H[i * n + r], h2 = H[i * n + r + 1];
        H[i * n + r] = lce__cadd(lce__cscl(h1, c), lce__cmul(h2, lce__cconj(s)));
        H[i * n + r + 1] = lce__csub(lce__cscl(h2, c), lce__cmul(h1, s));
    }
}

/* Complex Schur form H = Z T Z^H of an n x n matrix (n <= 8): Householder Hessenberg reduction, then
   single-shift QR with Wilkinson shifts (exceptional shifts at 10 and 20 stalled iterations).
   H is overwritten by T (upper triangular), Z (n x n) receives the unitary Schur vectors. */
static lce_result lce__cschur(lce__cx *H, lce__cx *Z, int n, int *iters)
{
    int i, j, k, hi, l, it = 0, stall = 0;
    double nrm = 0;
    for (i = 0; i < n * n; i++) nrm = fmax(nrm, lce__cabs(H[i]));
    for (i = 0; i < n; i++)
        for (j = 0; j < n; j++) Z[i * n + j] = lce__c(i == j, 0);
    if (iters) *iters = 0;
    if (nrm == 0.0) return LCE_OK;
    /* Hessenberg reduction by Householder reflections P = I - 2 v v^H */
    for (k = 0; k < n - 2; k++) {
        lce__cx v[8], alpha, x0 = H[(k + 1) * n + k];
        double xn = 0, vn = 0, ax0;
        for (i = k + 1; i < n; i++) xn += H[i * n + k].re * H[i * n + k].re + H[i * n + k].im * H[i * n + k].im;
        xn = sqrt(xn);
        if (xn <= 1e-300) continue;
        ax0 = lce__cabs(x0);
        alpha = ax0 > 0 ? lce__cscl(x0, -xn / ax0) : lce__c(-xn, 0);
        for (i = k + 1; i < n; i++) v[i] = H[i * n + k];
        v[k + 1] = lce__csub(v[k + 1], alpha);
        for (i = k + 1; i < n; i++) vn += v[i].re * v[i].re + v[i].im * v[i].im;
        vn = sqrt(vn);
        if (vn <= 1e-300) continue;
        for (i = k + 1; i < n; i++) v[i] = lce__cscl(v[i], 1.0 / vn);
        for (j = 0; j < n; j++) { /* H <- P H */
            lce__cx s = lce__c(0, 0);
            for (i = k + 1; i < n; i++) s = lce__cadd(s, lce__cmulc(v[i], H[i * n + j]));
            for (i = k + 1; i < n; i++) H[i * n + j] = lce__csub(H[i * n + j], lce__cscl(lce__cmul(v[i], s), 2.0));
        }
        for (i = 0; i < n; i++) { /* H <- H P, Z <- Z P */
            lce__cx s = lce__c(0, 0), t = lce__c(0, 0);
            for (j = k + 1; j < n; j++) {
                s = lce__cadd(s, lce__cmul(H[i * n + j], v[j]));
                t = lce__cadd(t, lce__cmul(Z[i * n + j], v[j]));
            }
            for (j = k + 1; j < n; j++) {
                H[i * n + j] = lce__csub(H[i * n + j], lce__cscl(lce__cmul(s, lce__cconj(v[j])), 2.0));
                Z[i * n + j] = lce__csub(Z[i * n + j], lce__cscl(lce__cmul(t, lce__cconj(v[j])), 2.0));
            }
        }
        for (i = k + 2; i < n; i++) H[i * n + k] = lce__c(0, 0);
    }
    /* shifted QR on the active window [l, hi] */
    hi = n - 1;
    while (hi > 0) {
        double cs[8]; lce__cx sn[8], mu;
        for (l = hi; l > 0; l--) {
            double sub = lce__cabs(H[l * n + l - 1]);
            double dia = lce__cabs(H[(l - 1) * n + l - 1]) + lce__cabs(H[l * n + l]);
            if (sub <= DBL_EPSILON * (dia > 0 ? dia : nrm) || sub <= 1e-300) { H[l * n + l - 1] = lce__c(0, 0); break; }
        }
        if (l == hi) { hi--; stall = 0; continue; }
        if (++it > 60 * n) { if (iters) *iters = it; return LCE_ERR_NOCONV; }
        stall++;
        {
            lce__cx a = H[(hi - 1) * n + hi - 1], b = H[(hi - 1) * n + hi], c = H[hi * n + hi - 1],
                    d = H[hi * n + hi];
            if (stall == 10 || stall == 20) { /* exceptional shift */
                mu = lce__cadd(d, lce__c(0.75 * lce__cabs(c), 0.43 * lce__cabs(c)));
            } else {
                lce__cx hm = lce__cscl(lce__csub(a, d), 0.5);
                lce__cx disc = lce__csqrt(lce__cadd(lce__cmul(hm, hm), lce__cmul(b, c)));
                lce__cx m1 = lce__cadd(lce__cscl(lce__cadd(a, d), 0.5), disc);
                lce__cx m2 = lce__csub(lce__cscl(lce__cadd(a, d), 0.5), disc);
                mu = lce__cabs(lce__csub(m1, d)) < lce__cabs(lce__csub(m2, d)) ? m1 : m2;
            }
        }
        for (i = l; i <= hi; i++) H[i * n + i] = lce__csub(H[i * n + i], mu);
        for (k = l; k < hi; k++) {
            lce__cgivens(H[k * n + k], H[(k + 1) * n + k], &cs[k], &sn[k]);
            lce__crot_rows(H, n, k, k, cs[k], sn[k]);
            H[(k + 1) * n + k] = lce__c(0, 0);
        }
        for (k = l; k < hi; k++) {
            lce__crot_cols(H, n, k, (k + 2 <= hi ? k + 2 : hi) + 1, cs[k], sn[k]);
            lce__crot_cols(Z, n, k, n, cs[k], sn[k]);
        }
        for (i = l; i <= hi; i++) H[i * n + i] = lce__cadd(H[i * n + i], mu);
    }
    for (i = 1; i < n; i++) /* exact triangle */
        for (j = 0; j < i; j++) H[i * n + j] = lce__c(0, 0);
    if (iters) *iters = it;
    return LCE_OK;
}

/* Swap diagonal entries k, k+1 of the upper-triangular T (Givens with first column along the
   eigenvector (t_k,k+1, t_k+1,k+1 - t_kk) of the lower entry), updating the Schur vectors Z. */
static void lce__cschur_swap(lce__cx *T, lce__cx *Z, int n, int k)
{
    double c; lce__cx s;
    lce__cx x = T[k * n + k + 1], y = lce__csub(T[(k + 1) * n + k + 1], T[k * n + k]);
    if (lce__cabs(x) == 0.0 && lce__cabs(y) == 0.0) return;
    lce__cgivens(x, y, &c, &s);
    lce__crot_rows(T, n, k, k, c, s);
    lce__crot_cols(T, n, k, k + 2, c, s);
    lce__crot_cols(Z, n, k, n, c, s);
    T[(k + 1) * n + k] = lce__c(0, 0);
}

/* LU with partial pivoting of the n x n complex matrix K (in place); piv[n]; returns min/max |u_ii|. */
static double lce__clu(lce__cx *K, int n, int *piv)
{
    int i, j, k;
    double umin = 1e300, umax = 0;
    for (k = 0; k < n; k++) {
        int p = k;
        double best = lce__cabs(K[k * n + k]);
        for (i = k + 1; i < n; i++)
            if (lce__cabs(K[i * n + k]) > best) { best = lce__cabs(K[i * n + k]); p = i; }
        piv[k] = p;
        if (p != k)
            for (j = 0; j < n; j++) { lce__cx t = K[k * n + j]; K[k * n + j] = K[p * n + j]; K[p * n + j] = t; }
        if (best == 0.0) { umin = 0; continue; }
        for (i = k + 1; i < n; i++) {
            lce__cx f = lce__cdiv(K[i * n + k], K[k * n + k]);
            K[i * n + k] = f;
            for (j = k + 1; j < n; j++) K[i * n + j] = lce__csub(K[i * n + j], lce__cmul(f, K[k * n + j]));
        }
        umin = fmin(umin, best); umax = fmax(umax, best);
    }
    return umax > 0 ? umin / umax : 0;
}
static void lce__clu_solve(const lce__cx *K, int n, const int *piv, lce__cx *b)
{
    int i, j;
    for (i = 0; i < n; i++) {
        lce__cx t;
        if (piv[i] != i) { t = b[i]; b[i] = b[piv[i]]; b[piv[i]] = t; }
    }
    for (i = 1; i < n; i++)
        for (j = 0; j < i; j++) b[i] = lce__csub(b[i], lce__cmul(K[i * n + j], b[j]));
    for (i = n - 1; i >= 0; i--) {
        for (j = i + 1; j < n; j++) b[i] = lce__csub(b[i], lce__cmul(K[i * n + j], b[j]));
        b[i] = lce__cdiv(b[i], K[i * n + i]);
    }
}

/* Eigenvalues (ascending) and vectors (columns of V) of an n x n Hermitian matrix, n <= 6, by
   cyclic complex Jacobi: each rotation first removes the phase of h_pq, then is a real Jacobi
   rotation. H is destroyed. V may be NULL. */
static void lce__cherm_eig(lce__cx *H, int n, double *w, lce__cx *V)
{
    int sweep, p, q, i, j;
    lce__cx Vl[36];
    lce__cx *Vv = V ? V : Vl;
    for (i = 0; i < n; i++)
        for (j = 0; j < n; j++) Vv[i * n + j] = lce__c(i == j, 0);
    for (i = 0; i < n; i++) H[i * n + i].im = 0;
    for (sweep = 0; sweep < 60; sweep++) {
        double off = 0, dia = 0;
        for (p = 0; p < n; p++) {
            dia += H[p * n + p].re * H[p * n + p].re;
            for (q = p + 1; q < n; q++) off += lce__cabs(H[p * n + q]) * lce__cabs(H[p * n + q]);
        }
        if (off <= 1e-34 * dia || off == 0.0) break;
        for (p = 0; p < n; p++)
            for (q = p + 1; q < n; q++) {
                lce__cx g = H[p * n + q], e, upp, upq, uqp, uqq;
                double ag = lce__cabs(g), a, b, zeta, t, c, s;
                if (ag <= 1e-300) continue;
                e = lce__cscl(g, 1.0 / ag);
                a = H[p * n + p].re; b = H[q * n + q].re;
                zeta = (b - a) / (2.0 * ag);
                t = (zeta >= 0 ? 1.0 : -1.0) / (fabs(zeta) + sqrt(1.0 + zeta * zeta));
                c = 1.0 / sqrt(1.0 + t * t); s = t * c;
                /* U = D P, D = diag(1, conj e) on (p, q), P = [[c, s], [-s, c]] */
                upp = lce__c(c, 0); upq = lce__c(s, 0);
                uqp = lce__cscl(lce__cconj(e), -s); uqq = lce__cscl(lce__cconj(e), c);
                for (i = 0; i < n; i++) { /* H <- H U, V <- V U */
                    lce__cx hp = H[i * n + p], hq = H[i * n + q], vp = Vv[i * n + p], vq = Vv[i * n + q];
                    H[i * n + p] = lce__cadd(lce__cmul(hp, upp), lce__cmul(hq, uqp));
                    H[i * n + q] = lce__cadd(lce__cmul(hp, upq), lce__cmul(hq, uqq));
                    Vv[i * n + p] = lce__cadd(lce__cmul(vp, upp), lce__cmul(vq, uqp));
                    Vv[i * n + q] = lce__cadd(lce__cmul(vp, upq), lce__cmul(vq, uqq));
                }
                for (j = 0; j < n; j++) { /* H <- U^H H */
                    lce__cx hp = H[p * n + j], hq = H[q * n + j];
                    H[p * n + j] = lce__cadd(lce__cmulc(upp, hp), lce__cmulc(uqp, hq));
                    H[q * n + j] = lce__cadd(lce__cmulc(upq, hp), lce__cmulc(uqq, hq));
                }
                H[p * n + q] = lce__c(0, 0); H[q * n + p] = lce__c(0, 0);
                H[p * n + p].im = 0; H[q * n + q].im = 0;
            }
    }
    for (i = 0; i < n; i++) w[i] = H[i * n + i].re;
    for (i = 1; i < n; i++) { /* insertion sort, vectors along */
        for (j = i; j > 0 && w[j - 1] > w[j]; j--) {
            double t = w[j]; int r;
            w[j] = w[j - 1]; w[j - 1] = t;
            for (r = 0; r < n; r++) { lce__cx v = Vv[r * n + j]; Vv[r * n + j] = Vv[r * n + j - 1]; Vv[r * n + j - 1] = v; }
        }
    }
}


/* ======================================================================================
   4. ENERGIES AND STRESSES
   ====================================================================================== */

LCEDEF lce_material_t lce_material_default(lce_law_kind law)
{
    lce_material_t m;
    memset(&m, 0, sizeof m);
    m.law = law;
    m.mu = 1.0;
    m.bulk = 0.0;
    m.lambda_s = 2.0;
    m.alpha = 0.05;
    m.f = 1.0;
    m.n0[0] = 1.0;
    return m;
}

static int lce__finite(double x) { return x - x == 0.0; }

LCEDEF lce_result lce_material_check(const lce_material_t *m, const char **what)
{
    const char *bad = NULL;
    double nn = lce_v3_norm(m->n0);
    if ((int)m->law < 0 || m->law > LCE_LAW_USER) bad = "law";
    else if (!(m->mu > 0) || !lce__finite(m->mu)) bad = "mu (must be > 0)";
    else if (!(m->bulk >= 0) || !lce__finite(m->bulk)) bad = "bulk (must be >= 0)";
    else if (!(m->lambda_s > 0) || !lce__finite(m->lambda_s)) bad = "lambda_s (must be > 0)";
    else if (!(m->alpha >= 0) || !lce__finite(m->alpha)) bad = "alpha (must be >= 0)";
    else if (!(m->f >= 0 && m->f <= 1)) bad = "f (must be in [0,1])";
    else if (!(fabs(nn - 1.0) < 1e-9)) bad = "n0 (must be a unit vector)";
    else if ((m->law == LCE_LAW_R1 || m->law == LCE_LAW_R2 || m->law == LCE_LAW_USER) && !m->relaxed)
        bad = "relaxed (R1/R2/USER laws need an evaluator, e.g. from lce_tab_material)";
    if (what) *what = bad;
    return bad ? LCE_ERR_ARGS : LCE_OK;
}

static const char *const lce__law_names[] = {"nh", "nh-spont", "ideal", "ni", "r1", "r2", "user"};

LCEDEF const char *lce_law_name(lce_law_kind law)
{
    if ((int)law < 0 || law > LCE_LAW_USER) return "?";
    return lce__law_names[law];
}

LCEDEF lce_result lce_law_from_name(const char *name, lce_law_kind *law)
{
    int k;
    for (k = 0; k <= LCE_LAW_USER; k++)
        if (strcmp(name, lce__law_names[k]) == 0) { *law = (lce_law_kind)k; return LCE_OK; }
    return LCE_ERR_ARGS;
}

LCEDEF int lce_law_has_director(const lce_material_t *m)
{
    return m->law == LCE_LAW_IDEAL || m->law == LCE_LAW_NI || m->law == LCE_LAW_R1 ||
           m->law == LCE_LAW_R2;
}

/* W_NH = mu/2 tr(F F^T), P = mu F */
LCEDEF double lce_nh_eval(double mu, const double F[9], double P[9])
{
    if (P) lce_m3_scale(P, F, mu);
    return 0.5 * mu * lce_m3_ddot(F, F);
}

/* W_NH(F Ls^-1(n0)) = mu/2 tr(F G F^T), G = Ls^-2 = ls^-2 n0n0 + ls (I - n0n0); P = mu F G */
LCEDEF double lce_nh_spont_eval(double mu, double ls, const double n0[3], const double F[9], double P[9])
{
    double G[9], FG[9];
    int i, j;
    for (i = 0; i < 3; i++)
        for (j = 0; j < 3; j++) G[3 * i + j] = (1.0 / (ls * ls) - ls) * n0[i] * n0[j] + (i == j ? ls : 0.0);
    lce_m3_mul(FG, F, G);
    if (P) lce_m3_scale(P, FG, mu);
    return 0.5 * mu * lce_m3_ddot(FG, F);
}

/* eq. (2) by director minimisation: W_NH(Ls^-1(n) F) = mu/2 (ls tr B + (ls^-2 - ls) n.B n),
   B = F F^T, minimal (ls > 1) for n along B's top eigenvector: W_I = mu/2 (ls tr B + (ls^-2-ls) L3^2).
   P = mu (ls F + (ls^-2 - ls) e (x) F^T e). For ls < 1 the minimiser is the lowest eigenvector. */
LCEDEF double lce_ideal_eval(double mu, double ls, const double F[9], double P[9], double n[3])
{
    double B[9], nB[9], lam, e[3], c = 1.0 / (ls * ls) - ls;
    lce_m3_mul_nt(B, F, F);
    if (c < 0) { /* top eigenpair of B = lowest of -B */
        lce_m3_scale(nB, B, -1.0);
        lce__eig3_lowest(nB, &lam, e);
        lam = -lam;
    } else {
        lce__eig3_lowest(B, &lam, e);
    }
    if (P) {
        double Fte[3], O[9];
        lce_m3_mtv(Fte, F, e);
        lce_m3_outer(O, e, Fte);
        lce_m3_scale(P, F, mu * ls);
        lce_m3_axpy(P, mu * c, O);
    }
    if (n) memcpy(n, e, 3 * sizeof(double));
    return 0.5 * mu * (ls * lce_m3_trace(B) + c * lam);
}

LCEDEF double lce_ideal_stretches(double mu, double ls, const double st[3])
{
    double a = st[0], b = st[1], c = st[2], t;
    if (a > b) { t = a; a = b; b = t; }
    if (b > c) { t = b; b = c; c = t; }
    if (a > b) { t = a; a = b; b = t; }
    if (ls < 1) { t = a; a = c; c = t; } /* for ls < 1 the director takes the smallest stretch */
    return 0.5 * mu * (ls * a * a + ls * b * b + c * c / (ls * ls));
}

/* SI (S9): W_NI = mu ls/2 (tr F F^T + m1), m1 = lowest eigenvalue of
   M = (ls^-3 - 1) F F^T + alpha F (I - n0n0) F^T = (ls^-3 - 1 + alpha) B - alpha (F n0)(F n0)^T.
   dm1/dF = 2 (ls^-3 - 1) u (x) F^T u + 2 alpha u (x) (I - n0n0) F^T u (u the unit eigenvector). */
LCEDEF double lce_ni_eval(double mu, double ls, double alpha, const double n0[3], const double F[9],
                          double P[9], double n[3])
{
    double B[9], M[9], Fn[3], a = 1.0 / (ls * ls * ls) - 1.0, m1, u[3];
    int i, j;
    lce_m3_mul_nt(B, F, F);
    lce_m3_mv(Fn, F, n0);
    for (i = 0; i < 3; i++)
        for (j = 0; j < 3; j++) M[3 * i + j] = (a + alpha) * B[3 * i + j] - alpha * Fn[i] * Fn[j];
    lce__eig3_lowest(M, &m1, u);
    if (P) {
        double Ftu[3], c, g[3];
        lce_m3_mtv(Ftu, F, u);
        c = lce_v3_dot(n0, Ftu);
        for (i = 0; i < 3; i++) g[i] = (a + alpha) * Ftu[i] - alpha * c * n0[i];
        for (i = 0; i < 3; i++)
            for (j = 0; j < 3; j++) P[3 * i + j] = mu * ls * (F[3 * i + j] + u[i] * g[j]);
    }
    if (n) memcpy(n, u, sizeof u);
    return 0.5 * mu * ls * (lce_m3_trace(B) + m1);
}

/* The law on an isochoric (or as-given) F, before the bulk wrapper: the nematic part mixed with
   neo-Hookean by f. P may be NULL. */
static lce_result lce__law_base(const lce_material_t *m, const double F[9], double *W, double P[9],
                                double n[3])
{
    double Wl = 0, Pl[9], *pl = P ? Pl : NULL;
    lce_result r = LCE_OK;
    switch (m->law) {
    case LCE_LAW_NH:
        *W = lce_nh_eval(m->mu, F, P);
        return LCE_OK;
    case LCE_LAW_NH_SPONT:
        *W = lce_nh_spont_eval(m->mu, m->lambda_s, m->n0, F, P);
        return LCE_OK;
    case LCE_LAW_IDEAL:
        Wl = lce_ideal_eval(m->mu, m->lambda_s, F, pl, n);
        break;
    case LCE_LAW_NI:
        Wl = lce_ni_eval(m->mu, m->lambda_s, m->alpha, m->n0, F, pl, n);
        break;
    case LCE_LAW_R1: case LCE_LAW_R2: case LCE_LAW_USER:
        if (!m->relaxed) return LCE_ERR_ARGS;
        r = m->relaxed(m->relaxed_ctx, F, &Wl, pl, n);
        if (r != LCE_OK) return r;
        break;
    default:
        return LCE_ERR_ARGS;
    }
    if (m->f >= 1.0) {
        *W = Wl;
        if (P) memcpy(P, Pl, sizeof Pl);
    } else {
        double Pn[9];
        double Wn = lce_nh_eval(m->mu, F, P ? Pn : NULL);
        *W = m->f * Wl + (1.0 - m->f) * Wn;
        if (P) {
            int i;
            for (i = 0; i < 9; i++) P[i] = m->f * Pl[i] + (1.0 - m->f) * Pn[i];
        }
    }
    return r;
}

/* SI (S3): W(F J^-1/3) + B/2 (J-1)^2. With Fb = J^-1/3 F and Pb = dW/dF at Fb:
   P = J^-1/3 (Pb - (Pb:Fb)/3 Fb^-T) + B (J-1) cof F,   Fb^-T = J^-2/3 cof F. */
static int lce__tsm_wrapped(const lce_material_t *m, const double F[9], double J, double *W, double P[9]);
static lce_result lce__law_eval(const lce_material_t *m, const double F[9], double *W, double P[9],
                                double n[3])
{
    double J, c, Fb[9], Wb, Pb[9];
    lce_result r;
    if (!lce_m3_isfinite(F)) return LCE_ERR_NAN;
    if (m->bulk <= 0) return lce__law_base(m, F, W, P, n);
    J = lce_m3_det(F);
    if (!(J > 0)) return LCE_ERR_INVERTED;
    /* the smooth relaxed law (section 7.6) has its own one-pass form of this wrapper */
    if (!n && (m->law == LCE_LAW_R1 || m->law == LCE_LAW_R2) && lce__tsm_wrapped(m, F, J, W, P)) return LCE_OK;
    c = cbrt(J);
    lce_m3_scale(Fb, F, 1.0 / c);
    r = lce__law_base(m, Fb, &Wb, P ? Pb : NULL, n);
    if (r != LCE_OK) return r;
    *W = Wb + 0.5 * m->bulk * (J - 1.0) * (J - 1.0);
    if (P) {
        double cof[9], pf = lce_m3_ddot(Pb, Fb) / 3.0, ic = 1.0 / c;
        int i;
        lce_m3_cof(cof, F);
        for (i = 0; i < 9; i++)
            P[i] = ic * Pb[i] + (m->bulk * (J - 1.0) - pf * ic * ic * ic) * cof[i];
    }
    return LCE_OK;
}

LCEDEF lce_result lce_law_energy(const lce_material_t *m, const double F[9], double *W)
{
    return lce__law_eval(m, F, W, NULL, NULL);
}

LCEDEF lce_result lce_law_pk1(const lce_material_t *m, const double F[9], double *W, double P[9],
                              double n[3])
{
    double w;
    lce_result r = lce__law_eval(m, F, W ? W : &w, P, n);
    return r;
}

LCEDEF void lce_law_cauchy(double sigma[9], const double P[9], const double F[9])
{
    double J = lce_m3_det(F);
    lce_m3_mul_nt(sigma, P, F);
    lce_m3_scale(sigma, sigma, 1.0 / J);
}

/* ======================================================================================
   5. OPTIMISERS: nonlinear conjugate gradients, simulated annealing, Newton polish
   ====================================================================================== */
LCEDEF lce_cg_options_t lce_cg_options_default(void)
{
    lce_cg_options_t o;
    o.max_iter = 1000;
    o.max_eval = 20000;
    o.gtol = 1e-10;
    o.ftol = 1e-15;
    o.c1 = 1e-4;
    o.c2 = 0.1;
    o.step0 = 0.1;
    o.restart_every = 0;
    o.lower = NULL;
    o.upper = NULL;
    return o;
}

LCEDEF lce_sa_options_t lce_sa_options_default(void)
{
    lce_sa_options_t o;
    o.max_eval = 20000;
    o.t0 = 0;
    o.t_final_ratio = 1e-5;
    o.moves_per_temp = 0;
    o.step0 = 0.25;
    o.lower = NULL;
    o.upper = NULL;
    o.periodic = NULL;
    o.seed = 1;
    return o;
}

/* evaluation with the non-finite -> +inf rule and counting */
typedef struct lce__cg_state {
    lce_objective_fn fn;
    void *ctx;
    int n, nev;
    const double *lo, *hi;
    double *xt, *gt; /* trial point and its gradient */
} lce__cg_state;

static double lce__cg_eval(lce__cg_state *S, const double *x0, const double *d, double t, double tmax,
                           int ihit, double *dphi)
{
    int i;
    double f, dp = 0;
    for (i = 0; i < S->n; i++) {
        double v = x0[i] + t * d[i];
        if (S->lo && v < S->lo[i]) v = S->lo[i];
        if (S->hi && v > S->hi[i]) v = S->hi[i];
        S->xt[i] = v;
    }
    if (ihit >= 0 && t >= tmax) S->xt[ihit] = d[ihit] < 0 ? S->lo[ihit] : S->hi[ihit];
    f = S->fn(S->ctx, S->xt, S->gt);
    S->nev++;
    if (!(f - f == 0.0)) { f = HUGE_VAL; }
    for (i = 0; i < S->n; i++) dp += S->gt[i] * d[i];
    if (!(dp - dp == 0.0)) dp = 0;
    *dphi = dp;
    return f;
}

/* safeguarded cubic minimiser of the Hermite interpolant on [a, b] (any order of a, b) */
static double lce__cubic_min(double a, double fa, double da, double b, double fb, double db)
{
    double d1 = da + db - 3.0 * (fa - fb) / (a - b);
    double disc = d1 * d1 - da * db, d2, t, lo, hi;
    lo = a < b ? a : b;
    hi = a < b ? b : a;
    if (disc >= 0) {
        d2 = sqrt(disc);
        if (b < a) d2 = -d2;
        t = b - (b - a) * (db + d2 - d1) / (db - da + 2.0 * d2);
        if (t - t == 0.0 && t > lo + 0.1 * (hi - lo) && t < hi - 0.1 * (hi - lo)) return t;
    }
    return 0.5 * (a + b);
}

/* strong-Wolfe line search along d from x0 (f0, dphi0 < 0), step in (0, tmax].
   On success returns 1 with the accepted point in S->xt/gt, *ft, *tt. */
static int lce__cg_linesearch(lce__cg_state *S, const lce_cg_options_t *o, const double *x0,
                              double f0, double dphi0, const double *d, double tinit, double tmax,
                              int ihit, double *ft, double *tt, int *hit)
{
    double tp = 0, fp = f0, dpp = dphi0, t = tinit, f, dp;
    double tlo, flo, dlo, thi, fhi, dhi;
    int it, maxls = 30;
    *hit = 0;
    if (t > tmax) t = tmax;
    for (it = 0; it < maxls; it++) {
        f = lce__cg_eval(S, x0, d, t, tmax, ihit, &dp);
        if (S->nev >= o->max_eval) { if (f < f0) { *ft = f; *tt = t; return 1; } return 0; }
        if (f > f0 + o->c1 * t * dphi0 || (it > 0 && f >= fp)) {
            tlo = tp; flo = fp; dlo = dpp; thi = t; fhi = f; dhi = dp;
            goto zoom;
        }
        if (fabs(dp) <= -o->c2 * dphi0) { *ft = f; *tt = t; *hit = (t >= tmax && ihit >= 0); return 1; }
        if (dp >= 0) {
            tlo = t; flo = f; dlo = dp; thi = tp; fhi = fp; dhi = dpp;
            goto zoom;
        }
        if (t >= tmax) { *ft = f; *tt = t; *hit = (ihit >= 0); return 1; }
        tp = t; fp = f; dpp = dp;
        t = t * 3.0;
        if (t > tmax) t = tmax;
    }
    return 0;
zoom:
    for (it = 0; it < maxls; it++) {
        double tn = lce__cubic_min(tlo, flo, dlo, thi, fhi, dhi);
        if (fabs(thi - tlo) <= 1e-14 * (fabs(tlo) + fabs(thi))) break;
        f = lce__cg_eval(S, x0, d, tn, tmax, ihit, &dp);
        if (S->nev >= o->max_eval) break;
        if (f > f0 + o->c1 * tn * dphi0 || f >= flo) {
            thi = tn; fhi = f; dhi = dp;
        } else {
            if (fabs(dp) <= -o->c2 * dphi0) { *ft = f; *tt = tn; *hit = (tn >= tmax && ihit >= 0); return 1; }
            if (dp * (thi - tlo) >= 0) { thi = tlo; fhi = flo; dhi = dlo; }
            tlo = tn; flo = f; dlo = dp;
        }
    }
    /* no Wolfe point: accept the best decrease found, if any */
    if (tlo > 0 && flo < f0) {
        f = lce__cg_eval(S, x0, d, tlo, tmax, ihit, &dp);
        *ft = f; *tt = tlo; *hit = (tlo >= tmax && ihit >= 0);
        return f < f0;
    }
    return 0;
}

/* lce_cg_minimize: local minimisation of fn from x (in: start, out: best point found).
   Method: Polak-Ribiere+ conjugate gradients (beta = max(0, g1.(g1-g0)/g0.g0)) with a
     strong-Wolfe line search (bracketing, then zoom by safeguarded cubic interpolation,
     Nocedal & Wright Alg. 3.5/3.6). Bounds are handled by an active set with projection: a
     variable at a bound whose gradient pushes outward is frozen (direction component 0), the
     step is capped at the first bound hit (the hitting variable is set exactly to its bound) and
     CG restarts after any change of the active set. With quadratic f and no active bounds,
     exact line searches make this linear CG: an SPD quadratic is solved in n steps.
   Reads: fn, ctx, x[n], opt (NULL = defaults). The start is projected into the box first.
   Returns LCE_OK when converged, LCE_ERR_NOCONV when max_iter/max_eval were reached (x is then
     the best iterate), LCE_ERR_NAN if f(start) is not finite, LCE_ERR_ARGS, LCE_ERR_NOMEM.
   Cost: ~2-3 evaluations per iteration; memory 5 n doubles (allocated with LCE_MALLOC). */
LCEDEF lce_result lce_cg_minimize(lce_objective_fn fn, void *ctx, int n, double *x,
                                  const lce_cg_options_t *opt, lce_opt_stats_t *stats)
{
    lce_cg_options_t o = opt ? *opt : lce_cg_options_default();
    lce__cg_state S;
    double *mem, *g, *d, *pg, *pgold;
    double f, gg_old = 0, tprev = 0, dphi_prev = 0;
    int i, iter = 0, since_restart = 0, stall = 0, restarts = 0, converged = 0, active_changed;
    lce_result res = LCE_OK;
    lce_opt_stats_t st;
    memset(&st, 0, sizeof st);
    if (!fn || !x || n < 1) return LCE_ERR_ARGS;
    mem = (double *)LCE_MALLOC(sizeof(double) * 6 * (size_t)n);
    if (!mem) return LCE_ERR_NOMEM;
    g = mem; d = mem + n; pg = mem + 2 * n; pgold = mem + 3 * n;
    S.fn = fn; S.ctx = ctx; S.n = n; S.nev = 0; S.lo = o.lower; S.hi = o.upper;
    S.xt = mem + 4 * n; S.gt = mem + 5 * n;
    if (o.restart_every <= 0) o.restart_every = n;
    for (i = 0; i < n; i++) d[i] = 0;
    for (i = 0; i < n; i++) {
        if (o.lower && x[i] < o.lower[i]) x[i] = o.lower[i];
        if (o.upper && x[i] > o.upper[i]) x[i] = o.upper[i];
    }
    f = fn(ctx, x, g);
    S.nev++;
    if (!(f - f == 0.0)) { LCE_FREE(mem); if (stats) { st.f = f; st.evaluations = 1; *stats = st; } return LCE_ERR_NAN; }
    for (;;) {
        double gn = 0, dphi0, tmax = HUGE_VAL, tinit, fnew, tt, beta = 0, gg;
        int ihit = -1, hit = 0, ok;
        /* projected gradient: zero where a bound is active and the gradient pushes outward */
        for (i = 0; i < n; i++) {
            double gi = g[i];
            if (o.lower && x[i] <= o.lower[i] && gi > 0) gi = 0;
            if (o.upper && x[i] >= o.upper[i] && gi < 0) gi = 0;
            pg[i] = gi;
            if (fabs(gi) > gn) gn = fabs(gi);
        }
        st.gnorm = gn;
        if (gn <= o.gtol) { converged = 1; break; }
        if (iter >= o.max_iter || S.nev >= o.max_eval) { res = LCE_ERR_NOCONV; break; }
        /* direction: PR+ */
        gg = 0;
        for (i = 0; i < n; i++) gg += pg[i] * pg[i];
        active_changed = 0;
        if (since_restart > 0) {
            for (i = 0; i < n; i++) if ((pg[i] == 0) != (pgold[i] == 0)) active_changed = 1;
        }
        if (since_restart > 0 && !active_changed && since_restart < o.restart_every && gg_old > 0) {
            double num = 0;
            for (i = 0; i < n; i++) num += pg[i] * (pg[i] - pgold[i]);
            beta = num / gg_old;
            if (beta < 0) beta = 0;
        } else {
            since_restart = 0;
        }
        for (i = 0; i < n; i++) d[i] = (pg[i] == 0 && g[i] != 0) ? 0 : -pg[i] + beta * d[i];
        for (i = 0; i < n; i++) if (pg[i] == 0 && g[i] != 0) d[i] = 0;
        dphi0 = 0;
        for (i = 0; i < n; i++) dphi0 += g[i] * d[i];
        if (!(dphi0 < 0)) {
            for (i = 0; i < n; i++) d[i] = -pg[i];
            dphi0 = -gg;
            since_restart = 0;
            restarts++;
        }
        /* largest feasible step */
        for (i = 0; i < n; i++) {
            double tb = HUGE_VAL;
            if (d[i] < 0 && o.lower && o.lower[i] > -HUGE_VAL) tb = (x[i] - o.lower[i]) / -d[i];
            else if (d[i] > 0 && o.upper && o.upper[i] < HUGE_VAL) tb = (o.upper[i] - x[i]) / d[i];
            if (tb < tmax) { tmax = tb; ihit = i; }
        }
        /* initial trial step */
        {
            double dn = 0;
            for (i = 0; i < n; i++) if (fabs(d[i]) > dn) dn = fabs(d[i]);
            if (iter == 0 || since_restart == 0 || tprev <= 0) tinit = o.step0 / dn;
            else {
                tinit = tprev * dphi_prev / dphi0;
                if (tinit > 10 * tprev) tinit = 10 * tprev;
            }
            if (tinit > tmax) tinit = tmax;
            if (!(tinit > 0)) tinit = tmax < HUGE_VAL ? tmax : 1.0;
        }
        ok = lce__cg_linesearch(&S, &o, x, f, dphi0, d, tinit, tmax, ihit, &fnew, &tt, &hit);
        iter++;
        if (!ok) {
            if (since_restart == 0) { converged = 1; break; } /* steepest descent failed: at precision */
            since_restart = 0;
            restarts++;
            memcpy(pgold, pg, sizeof(double) * (size_t)n);
            gg_old = 0;
            continue;
        }
        if (f - fnew <= o.ftol * (fabs(f) + 1e-300)) stall++; else stall = 0;
        memcpy(x, S.xt, sizeof(double) * (size_t)n);
        memcpy(g, S.gt, sizeof(double) * (size_t)n);
        f = fnew;
        memcpy(pgold, pg, sizeof(double) * (size_t)n);
        gg_old = gg;
        tprev = tt;
        dphi_prev = dphi0;
        since_restart++;
        if (hit) { since_restart = 0; restarts++; }
        if (stall >= 3) { converged = 1; break; }
    }
    st.iterations = iter;
    st.evaluations = S.nev;
    st.restarts = restarts;
    st.f = f;
    st.converged = converged;
    if (stats) *stats = st;
    LCE_FREE(mem);
    return converged ? LCE_OK : res;
}

/* lce_sa_minimize: seeded simulated annealing over the box [lower, upper].
   Method: single-coordinate Metropolis moves uniform in +-step_i, step sizes adapted per
     coordinate towards 20-50% acceptance, geometric cooling from t0 to t0 * t_final_ratio in
     max_eval evaluations. Returns the best point ever visited (not the last one).
   Reads x[n] as the start when start_given != 0 (projected into the box), else starts at a
     random point. Writes the best point to x. Deterministic for a given seed and inputs
     (no global state; thread-safe if fn is).
   Returns LCE_OK, LCE_ERR_ARGS (no box, n < 1), LCE_ERR_NOMEM. */
LCEDEF lce_result lce_sa_minimize(lce_objective_fn fn, void *ctx, int n, double *x, int start_given,
                                  const lce_sa_options_t *opt, lce_opt_stats_t *stats)
{
    lce_sa_options_t o = opt ? *opt : lce_sa_options_default();
    lce_rng_t rng;
    double *mem, *cur, *best, *step, fcur, fbest, T, cool;
    int *acc, *tried;
    int i, nev = 0, levels = 0, accepted = 0, mpt, nlev;
    lce_opt_stats_t st;
    memset(&st, 0, sizeof st);
    if (!fn || !x || n < 1 || !o.lower || !o.upper) return LCE_ERR_ARGS;
    for (i = 0; i < n; i++) if (!(o.upper[i] >= o.lower[i])) return LCE_ERR_ARGS;
    if (o.max_eval < 1) o.max_eval = 1;
    mem = (double *)LCE_MALLOC(sizeof(double) * 3 * (size_t)n + sizeof(int) * 2 * (size_t)n);
    if (!mem) return LCE_ERR_NOMEM;
    cur = mem; best = mem + n; step = mem + 2 * n;
    acc = (int *)(mem + 3 * n); tried = acc + n;
    lce_rng_seed(&rng, o.seed);
    for (i = 0; i < n; i++) {
        double w = o.upper[i] - o.lower[i];
        if (start_given) {
            double v = x[i];
            if (v < o.lower[i]) v = o.lower[i];
            if (v > o.upper[i]) v = o.upper[i];
            cur[i] = v;
        } else cur[i] = o.lower[i] + w * lce_rng_uniform(&rng);
        step[i] = o.step0 * w;
        acc[i] = tried[i] = 0;
    }
    fcur = fn(ctx, cur, NULL);
    nev++;
    if (!(fcur - fcur == 0.0)) fcur = HUGE_VAL;
    fbest = fcur;
    memcpy(best, cur, sizeof(double) * (size_t)n);
    T = o.t0;
    if (!(T > 0)) {
        /* automatic t0: spread of f over random points (those count as evaluations) */
        double s = 0, s2 = 0;
        int k, m = 0, ns = 10 * n;
        if (ns > o.max_eval / 10) ns = o.max_eval / 10;
        double *tmp = (double *)LCE_MALLOC(sizeof(double) * (size_t)n);
        if (!tmp) { LCE_FREE(mem); return LCE_ERR_NOMEM; }
        for (k = 0; k < ns; k++) {
            double fv;
            for (i = 0; i < n; i++) tmp[i] = o.lower[i] + (o.upper[i] - o.lower[i]) * lce_rng_uniform(&rng);
            fv = fn(ctx, tmp, NULL);
            nev++;
            if (fv - fv == 0.0) {
                s += fv; s2 += fv * fv; m++;
                if (fv < fbest) { fbest = fv; memcpy(best, tmp, sizeof(double) * (size_t)n); }
            }
        }
        LCE_FREE(tmp);
        if (m > 1) {
            double var = (s2 - s * s / m) / (m - 1);
            T = var > 0 ? sqrt(var) : 0;
        }
        if (!(T > 0)) T = 1e-3 * (fabs(fbest) + 1e-12);
        if (fbest < fcur) { fcur = fbest; memcpy(cur, best, sizeof(double) * (size_t)n); }
    }
    mpt = o.moves_per_temp > 0 ? o.moves_per_temp : 10 * n;
    nlev = (o.max_eval - nev) / mpt;
    if (nlev < 1) nlev = 1;
    cool = pow(o.t_final_ratio > 0 ? o.t_final_ratio : 1e-5, 1.0 / nlev);
    {
        double *trial = (double *)LCE_MALLOC(sizeof(double) * (size_t)n);
        if (!trial) { LCE_FREE(mem); return LCE_ERR_NOMEM; }
        while (nev < o.max_eval) {
            int mv;
            for (mv = 0; mv < mpt && nev < o.max_eval; mv++) {
                int k = (int)(lce_rng_u64(&rng) % (uint64_t)n);
                double v, ft, lo = o.lower[k], hi = o.upper[k], w = hi - lo;
                memcpy(trial, cur, sizeof(double) * (size_t)n);
                v = cur[k] + step[k] * (2.0 * lce_rng_uniform(&rng) - 1.0);
                if (o.periodic && o.periodic[k] && w > 0) {
                    v = lo + fmod(v - lo, w);
                    if (v < lo) v += w;
                } else {
                    if (v < lo) v = lo + (lo - v);
                    if (v > hi) v = hi - (v - hi);
                    if (v < lo) v = lo;
                    if (v > hi) v = hi;
                }
                trial[k] = v;
                ft = fn(ctx, trial, NULL);
                nev++;
                if (!(ft - ft == 0.0)) ft = HUGE_VAL;
                tried[k]++;
                if (ft <= fcur || lce_rng_uniform(&rng) < exp(-(ft - fcur) / T)) {
                    cur[k] = v;
                    fcur = ft;
                    acc[k]++;
                    accepted++;
                    if (ft < fbest) { fbest = ft; memcpy(best, cur, sizeof(double) * (size_t)n); }
                }
            }
            for (i = 0; i < n; i++) {
                if (tried[i] >= 5) {
                    double r = (double)acc[i] / tried[i], w = o.upper[i] - o.lower[i];
                    if (r > 0.5) step[i] *= 1.5;
                    else if (r < 0.2) step[i] *= 0.6;
                    if (step[i] > w) step[i] = w;
                    if (step[i] < 1e-12 * (w + 1e-300)) step[i] = 1e-12 * (w + 1e-300);
                    acc[i] = tried[i] = 0;
                }
            }
            T *= cool;
            levels++;
        }
        LCE_FREE(trial);
    }
    memcpy(x, best, sizeof(double) * (size_t)n);
    st.iterations = levels;
    st.evaluations = nev;
    st.accepted = accepted;
    st.f = fbest;
    if (stats) *stats = st;
    LCE_FREE(mem);
    return LCE_OK;
}

/* cyclic Jacobi for a symmetric n x n matrix A (destroyed): eigenvalues w, eigenvectors V cols */
static void lce__jacobi_n(int n, double *A, double *w, double *V)
{
    int i, j, k, sweep;
    for (i = 0; i < n * n; i++) V[i] = 0;
    for (i = 0; i < n; i++) V[i * n + i] = 1;
    for (sweep = 0; sweep < 60; sweep++) {
        double off = 0, tot = 0;
        for (i = 0; i < n; i++)
            for (j = 0; j < n; j++) { double a = A[i * n + j] * A[i * n + j]; tot += a; if (i != j) off += a; }
        if (off <= 1e-30 * tot || off == 0) break;
        for (i = 0; i < n - 1; i++)
            for (j = i + 1; j < n; j++) {
                double aij = A[i * n + j], th, t, c, s;
                if (fabs(aij) < 1e-300) continue;
                th = (A[j * n + j] - A[i * n + i]) / (2 * aij);
                t = (th >= 0 ? 1.0 : -1.0) / (fabs(th) + sqrt(th * th + 1));
                c = 1 / sqrt(t * t + 1); s = t * c;
                for (k = 0; k < n; k++) {
                    double aki = A[k * n + i], akj = A[k * n + j];
                    A[k * n + i] = c * aki - s * akj; A[k * n + j] = s * aki + c * akj;
                }
                for (k = 0; k < n; k++) {
                    double aik = A[i * n + k], ajk = A[j * n + k];
                    A[i * n + k] = c * aik - s * ajk; A[j * n + k] = s * aik + c * ajk;
                }
                for (k = 0; k < n; k++) {
                    double vki = V[k * n + i], vkj = V[k * n + j];
                    V[k * n + i] = c * vki - s * vkj; V[k * n + j] = s * vki + c * vkj;
                }
            }
    }
    for (i = 0; i < n; i++) w[i] = A[i * n + i];
}

static double lce__pg_norm(int n, const double *x, const double *g, const double *lo, const double *hi, int *act)
{
    int i;
    double m = 0;
    for (i = 0; i < n; i++) {
        int a = (lo && x[i] <= lo[i] && g[i] > 0) || (hi && x[i] >= hi[i] && g[i] < 0);
        if (act) act[i] = a;
        if (!a && fabs(g[i]) > m) m = fabs(g[i]);
    }
    return m;
}

/* lce_newton_polish: refine a local minimiser (e.g. from lce_cg_minimize) by Newton steps with
   the Hessian from central differences of the analytic gradient (step h, 0 = 1e-6), eigen-
   decomposed (cyclic Jacobi); directions with curvature below curv_tol (0 = 1e-9 |H|) are left
   alone (flat or negative: not a minimum there), the others take the exact Newton step, with
   backtracking on |projected gradient|. Variables at an active bound (lower/upper, may be NULL)
   are frozen. Converges quadratically where the minimum is non-degenerate, making the stationarity
   (and anything computed from it, e.g. a laminate's stress) accurate to ~1e-14.
   max_iter: Newton steps (0 = 8). n <= 64. Cost per step 2 n + 1 gradient evaluations.
   Returns LCE_OK (|pg|_inf <= gtol, 0 = 1e-13) or LCE_ERR_NOCONV (x is the best iterate). */
LCEDEF lce_result lce_newton_polish(lce_objective_fn fn, void *ctx, int n, double *x, const double *lo,
                                    const double *hi, double h, double gtol, int max_iter,
                                    lce_opt_stats_t *stats)
{
    double H[64 * 64], V[64 * 64], w[64], g[64], gp[64], gm[64], xt[64], gt[64], dx[64], f, gn, hmax;
    int act[64], it, i, j, nev = 0;
    lce_opt_stats_t st;
    memset(&st, 0, sizeof st);
    if (!fn || !x || n < 1 || n > 64) return LCE_ERR_ARGS;
    if (!(h > 0)) h = 1e-6;
    if (!(gtol > 0)) gtol = 1e-13;
    if (max_iter <= 0) max_iter = 8;
    f = fn(ctx, x, g); nev++;
    gn = lce__pg_norm(n, x, g, lo, hi, act);
    for (it = 0; it < max_iter && gn > gtol; it++) {
        double ft = 0, gnt = HUGE_VAL, a = 1.0, tol;
        int k, ok = 0;
        /* Hessian by central differences of the gradient (free variables only) */
        for (j = 0; j < n; j++) {
            double xj = x[j];
            if (act[j]) { for (i = 0; i < n; i++) H[i * n + j] = 0; continue; }
            x[j] = xj + h; fn(ctx, x, gp);
            x[j] = xj - h; fn(ctx, x, gm);
            x[j] = xj; nev += 2;
            for (i = 0; i < n; i++) H[i * n + j] = (gp[i] - gm[i]) / (2 * h);
        }
        for (i = 0; i < n; i++)
            for (j = 0; j < i; j++) {
                double s = 0.5 * (H[i * n + j] + H[j * n + i]);
                if (act[i] || act[j]) s = 0;
                H[i * n + j] = H[j * n + i] = s;
            }
        lce__jacobi_n(n, H, w, V);
        hmax = 0;
        for (k = 0; k < n; k++) if (fabs(w[k]) > hmax) hmax = fabs(w[k]);
        tol = 1e-9 * hmax;
        for (i = 0; i < n; i++) dx[i] = 0;
        for (k = 0; k < n; k++) {
            double c = 0;
            if (!(w[k] > tol)) continue;
            for (i = 0; i < n; i++) if (!act[i]) c += V[i * n + k] * g[i];
            for (i = 0; i < n; i++) if (!act[i]) dx[i] -= c / w[k] * V[i * n + k];
        }
        for (k = 0; k < 6; k++, a *= 0.25) {
            for (i = 0; i < n; i++) {
                double v = x[i] + a * dx[i];
                if (lo && v < lo[i]) v = lo[i];
                if (hi && v > hi[i]) v = hi[i];
                xt[i] = v;
            }
            ft = fn(ctx, xt, gt); nev++;
            gnt = lce__pg_norm(n, xt, gt, lo, hi, NULL);
            if (ft - ft == 0.0 && gnt < gn && ft <= f + 1e-12 * (fabs(f) + 1e-300)) { ok = 1; break; }
        }
        if (!ok) break;
        memcpy(x, xt, sizeof(double) * (size_t)n);
        memcpy(g, gt, sizeof(double) * (size_t)n);
        f = ft;
        gn = lce__pg_norm(n, x, g, lo, hi, act);
    }
    st.iterations = it;
    st.evaluations = nev;
    st.f = f;
    st.gnorm = gn;
    st.converged = gn <= gtol;
    if (stats) *stats = st;
    return st.converged ? LCE_OK : LCE_ERR_NOCONV;
}

/* ======================================================================================
   6. LAMINATES (SI "Relaxation")
   ====================================================================================== */
/* METHOD
   A rank-1 laminate of an average deformation L is l = (f, n_theta, n_phi, m_phi, s):
     m  = (cos n_theta, sin n_theta cos n_phi, sin n_theta sin n_phi)          (twin-plane normal,
                                                                               current frame)
     a^ = cos m_phi (0, -sin n_phi, cos n_phi)
        + sin m_phi (-sin n_theta, cos n_theta cos n_phi, cos n_theta sin n_phi)  (shear direction)
     L1 = S((1-f) s a^, m) L,  L2 = S(-f s a^, m) L,  S(g, m) = I + g (x) m,
   so f L1 + (1-f) L2 = L, L1 - L2 = s a^ (x) L^T m (rank one) and det L1 = det L2 = det L.
   NOTE: the SI prints the first entry of the second vector of a^ as "-sin n_phi"; that vector
   is not perpendicular to m (a^.m = cos n_theta (sin n_theta - sin n_phi)), so the shears would
   change volume. We use -sin n_theta = d m / d n_theta, which makes a^ a unit vector in the
   plane perpendicular to m, as the SI's text requires ("a perpendicular to m").
   Energy of the laminate: f W(L1) + (1-f) W(L2). Second order (15 parameters, l2 | l11 | l12):
     L1 = S2a L, L2 = S2b L (from l2), L11 = S11a L1, L12 = S11b L1 (from l11),
     L21 = S12a L2, L22 = S12b L2 (from l12),
     E = f2 (f11 W(L11) + (1-f11) W(L12)) + (1-f2) (f12 W(L21) + (1-f12) W(L22)).
   Gradients are exact (chain rule through P = dW/dF), derived afresh (the SI's printed ones
   have typos):  with k = L^T m, g = s a^, D = P1 - P2 and Pbar = f P1 + (1-f) P2,
     dE/df = W1 - W2 - g . (Pbar k),   dE/dg = f (1-f) D k,   dE/dm = f (1-f) L D^T g,
   then through m(n_theta, n_phi) and g = s a^(n_theta, n_phi, m_phi). For rank 2, the inner
   laminates enter the outer formula through their energies and dE_inner/dL_inner.
   The PK1 stress of a laminate (SI "Computation of the stress") is the volume average of the
   variants' stresses; it equals dE/dL at a stationary point of E in l.
   The inner energy is any lce_law_eval_fn (W_NI via lce_lam_ni_fn, or a table).
*/
LCEDEF lce_lam_ni_t lce_lam_ni_make(double mu, double lambda_s, double alpha, const double n0[3])
{
    lce_lam_ni_t p;
    p.mu = mu; p.lambda_s = lambda_s; p.alpha = alpha;
    p.n0[0] = n0[0]; p.n0[1] = n0[1]; p.n0[2] = n0[2];
    return p;
}

LCEDEF lce_result lce_lam_ni_fn(const void *ctx, const double F[9], double *W, double P[9], double n[3])
{
    const lce_lam_ni_t *p = (const lce_lam_ni_t *)ctx;
    double w = lce_ni_eval(p->mu, p->lambda_s, p->alpha, p->n0, F, P, n);
    if (W) *W = w;
    return (w - w == 0.0) ? LCE_OK : LCE_ERR_NAN;
}

LCEDEF void lce_lam_dirs(const double l[5], double m[3], double a[3], double dm[6], double da[9])
{
    double ct = cos(l[1]), st = sin(l[1]), cp = cos(l[2]), sp = sin(l[2]);
    double cm = cos(l[3]), sm = sin(l[3]);
    double e1[3], e2[3];
    e1[0] = 0; e1[1] = -sp; e1[2] = cp;
    e2[0] = -st; e2[1] = ct * cp; e2[2] = ct * sp;
    if (m) { m[0] = ct; m[1] = st * cp; m[2] = st * sp; }
    if (a) { int i; for (i = 0; i < 3; i++) a[i] = cm * e1[i] + sm * e2[i]; }
    if (dm) {
        dm[0] = -st; dm[1] = ct * cp; dm[2] = ct * sp;
        dm[3] = 0; dm[4] = -st * sp; dm[5] = st * cp;
    }
    if (da) {
        /* d/dn_theta: only e2 depends on n_theta */
        da[0] = sm * -ct; da[1] = sm * -st * cp; da[2] = sm * -st * sp;
        /* d/dn_phi */
        da[3] = 0; da[4] = cm * -cp + sm * -ct * sp; da[5] = cm * -sp + sm * ct * cp;
        /* d/dm_phi */
        da[6] = -sm * e1[0] + cm * e2[0]; da[7] = -sm * e1[1] + cm * e2[1]; da[8] = -sm * e1[2] + cm * e2[2];
    }
}

LCEDEF void lce_lam_from_vectors(double l[5], const double m_in[3], const double g_in[3])
{
    double m[3], g[3], e1[3], e2[3], gm, ct, st, cp, sp;
    int i;
    memcpy(m, m_in, sizeof m);
    lce_v3_normalize(m);
    gm = lce_v3_dot(g_in, m);
    for (i = 0; i < 3; i++) g[i] = g_in[i] - gm * m[i];
    if (m[0] > 1) m[0] = 1;
    if (m[0] < -1) m[0] = -1;
    l[1] = acos(m[0]);
    l[2] = (m[1] * m[1] + m[2] * m[2] > 1e-28) ? atan2(m[2], m[1]) : 0.0;
    if (l[2] < 0) l[2] += 2 * LCE__PI;
    ct = cos(l[1]); st = sin(l[1]); cp = cos(l[2]); sp = sin(l[2]);
    e1[0] = 0; e1[1] = -sp; e1[2] = cp;
    e2[0] = -st; e2[1] = ct * cp; e2[2] = ct * sp;
    l[4] = lce_v3_norm(g);
    l[3] = l[4] > 0 ? atan2(lce_v3_dot(g, e2), lce_v3_dot(g, e1)) : 0.0;
    if (l[3] < 0) l[3] += 2 * LCE__PI;
}

LCEDEF void lce_lam_shear(double S[9], const double l[5], double c)
{
    double m[3], a[3];
    int i, j;
    lce_lam_dirs(l, m, a, NULL, NULL);
    for (i = 0; i < 3; i++)
        for (j = 0; j < 3; j++) S[3 * i + j] = (i == j ? 1.0 : 0.0) + c * l[4] * a[i] * m[j];
}

/* Outer laminate calculus shared by rank 1 and rank 2: given the energies E1, E2 of the two
   variants (at L1 = S1 L, L2 = S2 L) and their derivatives Q1 = dE1/dL1, Q2 = dE2/dL2,
   write dE/dl (5) and dE/dL (fixed l). */
/* directions in a chart: m = C m_SI(l), a = C a_SI(l) (C = NULL: the SI chart itself). Charts move
   the parametrisation's pole (m = C x, where dm/dn_phi = 0) away from a minimiser. */
static void lce__lam_dirs_c(const double l[5], const double *C, double m[3], double a[3], double dm[6], double da[9])
{
    lce_lam_dirs(l, m, a, dm, da);
    if (C) {
        lce_m3_mv(m, C, m);
        lce_m3_mv(a, C, a);
        if (dm) { lce_m3_mv(dm, C, dm); lce_m3_mv(dm + 3, C, dm + 3); }
        if (da) { lce_m3_mv(da, C, da); lce_m3_mv(da + 3, C, da + 3); lce_m3_mv(da + 6, C, da + 6); }
    }
}

/* One laminate split of L: its directions m, a (and their derivatives when dm != NULL) and the
   variants L1 = S((1-f) s a, m) L = L + (1-f) s a (x) k, L2 = L - f s a (x) k with k = L^T m
   (the shears are rank-one updates: no 3x3 products). Computed once per evaluation and shared by
   the energy and the gradient. */
typedef struct lce__lam_split { double m[3], a[3], dm[6], da[9], k[3]; } lce__lam_split_t;

static void lce__lam_split_c(lce__lam_split_t *sp, double L1[9], double L2[9], const double L[9],
                             const double l[5], const double *C, int derivs)
{
    double c1 = (1.0 - l[0]) * l[4], c2 = -l[0] * l[4];
    int i, j;
    lce__lam_dirs_c(l, C, sp->m, sp->a, derivs ? sp->dm : NULL, derivs ? sp->da : NULL);
    lce_m3_mtv(sp->k, L, sp->m);
    for (i = 0; i < 3; i++)
        for (j = 0; j < 3; j++) {
            L1[3 * i + j] = L[3 * i + j] + c1 * sp->a[i] * sp->k[j];
            L2[3 * i + j] = L[3 * i + j] + c2 * sp->a[i] * sp->k[j];
        }
}

static void lce__lam_outer(const double L[9], const double l[5], const lce__lam_split_t *sp, double E1,
                           const double Q1[9], double E2, const double Q2[9], double grad[5], double dEdL[9])
{
    double f = l[0], s = l[4], g[3], Qb[9], D[9], t[3], Dtg[3], dEg[3], dEm[3];
    const double *m = sp->m, *a = sp->a, *dm = sp->dm, *da = sp->da, *k = sp->k;
    int i;
    for (i = 0; i < 3; i++) g[i] = s * a[i];
    for (i = 0; i < 9; i++) { Qb[i] = f * Q1[i] + (1 - f) * Q2[i]; D[i] = Q1[i] - Q2[i]; }
    lce_m3_mtv(Dtg, D, g);     /* D^T g, shared by dE/dm and dE/dL */
    if (grad) {
        lce_m3_mv(t, Qb, k);
        grad[0] = E1 - E2 - lce_v3_dot(g, t);
        lce_m3_mv(dEg, D, k);
        for (i = 0; i < 3; i++) dEg[i] *= f * (1 - f);
        lce_m3_mv(dEm, L, Dtg);  /* L D^T g */
        for (i = 0; i < 3; i++) dEm[i] *= f * (1 - f);
        grad[1] = lce_v3_dot(dEm, dm) + s * lce_v3_dot(dEg, da);
        grad[2] = lce_v3_dot(dEm, dm + 3) + s * lce_v3_dot(dEg, da + 3);
        grad[3] = s * lce_v3_dot(dEg, da + 6);
        grad[4] = lce_v3_dot(dEg, a);
    }
    if (dEdL) /* f S1^T Q1 + (1-f) S2^T Q2 = Qb + f (1-f) m (x) (D^T g) */
        for (i = 0; i < 9; i++) dEdL[i] = Qb[i] + f * (1 - f) * m[i / 3] * Dtg[i % 3];
}

static void lce__lam_variants1(double L1[9], double L2[9], const double L[9], const double l[5])
{
    lce__lam_split_t sp;
    lce__lam_split_c(&sp, L1, L2, L, l, NULL, 0);
}

static double lce__lam1_energy_c(lce_law_eval_fn W, const void *ctx, const double L[9], const double l[5],
                                 const double *C, double grad[5], double P[9], double dEdL[9])
{
    double L1[9], L2[9], P1[9], P2[9], W1 = 0, W2 = 0, f = l[0];
    lce__lam_split_t sp;
    int i, need = (grad || P || dEdL);
    lce__lam_split_c(&sp, L1, L2, L, l, C, grad != NULL);
    if (W(ctx, L1, &W1, need ? P1 : NULL, NULL) != LCE_OK) return HUGE_VAL;
    if (W(ctx, L2, &W2, need ? P2 : NULL, NULL) != LCE_OK) return HUGE_VAL;
    if (P) for (i = 0; i < 9; i++) P[i] = f * P1[i] + (1 - f) * P2[i];
    if (grad || dEdL) lce__lam_outer(L, l, &sp, W1, P1, W2, P2, grad, dEdL);
    return f * W1 + (1 - f) * W2;
}

LCEDEF double lce_lam1_energy(lce_law_eval_fn W, const void *ctx, const double L[9], const double l[5],
                              double grad[5], double P[9], double dEdL[9])
{
    return lce__lam1_energy_c(W, ctx, L, l, NULL, grad, P, dEdL);
}

/* C: NULL or three charts (27 values) for l2, l11, l12 */
static double lce__lam2_energy_c(lce_law_eval_fn W, const void *ctx, const double L[9], const double l[15],
                                 const double *C, double grad[15], double P[9], double dEdL[9])
{
    double La[9], Lb[9], Qa[9], Qb[9], Pa[9], Pb[9], Ea, Eb, f2 = l[0];
    lce__lam_split_t sp;
    int i, need = (grad || dEdL);
    lce__lam_split_c(&sp, La, Lb, L, l, C, grad != NULL);
    Ea = lce__lam1_energy_c(W, ctx, La, l + 5, C ? C + 9 : NULL, grad ? grad + 5 : NULL, P ? Pa : NULL, need ? Qa : NULL);
    Eb = lce__lam1_energy_c(W, ctx, Lb, l + 10, C ? C + 18 : NULL, grad ? grad + 10 : NULL, P ? Pb : NULL, need ? Qb : NULL);
    if (!(Ea < HUGE_VAL) || !(Eb < HUGE_VAL)) return HUGE_VAL;
    if (grad) for (i = 0; i < 5; i++) { grad[5 + i] *= f2; grad[10 + i] *= (1 - f2); }
    if (P) for (i = 0; i < 9; i++) P[i] = f2 * Pa[i] + (1 - f2) * Pb[i];
    if (need) lce__lam_outer(L, l, &sp, Ea, Qa, Eb, Qb, grad, dEdL);
    return f2 * Ea + (1 - f2) * Eb;
}

LCEDEF double lce_lam2_energy(lce_law_eval_fn W, const void *ctx, const double L[9], const double l[15],
                              double grad[15], double P[9], double dEdL[9])
{
    return lce__lam2_energy_c(W, ctx, L, l, NULL, grad, P, dEdL);
}

/* charts: for each of nlam laminates of l (SI chart), C_k = [p, m, p x m] so that the chart's
   m_SI = e_y (n_theta = pi/2, n_phi = 0: far from the pole); lc = l in those charts */
static void lce__lam_make_charts(double *C, double *lc, const double *l, int nlam)
{
    int k, i;
    for (k = 0; k < nlam; k++) {
        double m[3], a[3], g[3], p[3], q[3], mc[3], gc[3], *Ck = C + 9 * k;
        lce_lam_dirs(l + 5 * k, m, a, NULL, NULL);
        for (i = 0; i < 3; i++) g[i] = l[5 * k + 4] * a[i];
        if (fabs(m[0]) < 0.9) { p[0] = 1; p[1] = 0; p[2] = 0; } else { p[0] = 0; p[1] = 0; p[2] = 1; }
        { double d = lce_v3_dot(p, m); for (i = 0; i < 3; i++) p[i] -= d * m[i]; }
        lce_v3_normalize(p);
        lce_v3_cross(q, p, m);
        for (i = 0; i < 3; i++) { Ck[3 * i] = p[i]; Ck[3 * i + 1] = m[i]; Ck[3 * i + 2] = q[i]; }
        lce_m3_mtv(mc, Ck, m);
        lce_m3_mtv(gc, Ck, g);
        lc[5 * k] = l[5 * k];
        lce_lam_from_vectors(lc + 5 * k, mc, gc);
    }
}

/* back from charts to the SI chart */
static void lce__lam_from_charts(double *l, const double *lc, const double *C, int nlam)
{
    int k, i;
    for (k = 0; k < nlam; k++) {
        double m[3], a[3], g[3];
        lce__lam_dirs_c(lc + 5 * k, C + 9 * k, m, a, NULL, NULL);
        for (i = 0; i < 3; i++) g[i] = lc[5 * k + 4] * a[i];
        l[5 * k] = lc[5 * k];
        lce_lam_from_vectors(l + 5 * k, m, g);
    }
}

LCEDEF void lce_lam2_variants(double Lv[36], double vf[4], const double L[9], const double l[15])
{
    double La[9], Lb[9];
    lce__lam_variants1(La, Lb, L, l);
    lce__lam_variants1(Lv, Lv + 9, La, l + 5);
    lce__lam_variants1(Lv + 18, Lv + 27, Lb, l + 10);
    vf[0] = l[0] * l[5];
    vf[1] = l[0] * (1 - l[5]);
    vf[2] = (1 - l[0]) * l[10];
    vf[3] = (1 - l[0]) * (1 - l[10]);
}

LCEDEF int lce_lam2_order(const double L[9], const double l[15], double tol, double wtol)
{
    double Lv[36], vf[4], D[9];
    int i, j, nd = 0, rep[4];
    lce_lam2_variants(Lv, vf, L, l);
    for (i = 0; i < 4; i++) {
        int same = 0;
        if (vf[i] <= wtol) continue;
        for (j = 0; j < nd; j++) {
            lce_m3_sub(D, Lv + 9 * i, Lv + 9 * rep[j]);
            if (lce_m3_norm(D) <= tol) { same = 1; break; }
        }
        if (!same) rep[nd++] = i;
    }
    return nd <= 1 ? 0 : (nd == 2 ? 1 : 2);
}

/* ---- laminate minimisers: random starts, CG, Newton polish, SA (used by the table builds) ---- */
typedef struct lce__lam_obj {
    lce_law_eval_fn W;
    const void *ctx;
    const double *L;
    int order;
    long nev;
    const double *C;   /* charts (NULL: SI chart) */
} lce__lam_obj;

static double lce__lam_objfn(void *c, const double *x, double *g)
{
    lce__lam_obj *o = (lce__lam_obj *)c;
    o->nev++;
    return o->order == 2 ? lce__lam2_energy_c(o->W, o->ctx, o->L, x, o->C, g, NULL, NULL)
                         : lce__lam1_energy_c(o->W, o->ctx, o->L, x, o->C, g, NULL, NULL);
}

static void lce__lam_bounds(double lo[15], double hi[15])
{
    int i;
    for (i = 0; i < 15; i++) { lo[i] = -HUGE_VAL; hi[i] = HUGE_VAL; }
    lo[0] = lo[5] = lo[10] = 0;
    hi[0] = hi[5] = hi[10] = 1;
}

/* Newton polish of x (SI chart, in/out) in charts centred on x itself, so that no normal sits
   at the SI parametrisation's pole (where a stationary point in the parameters is not one in
   the normal, and the volume-average stress would not be dW/dF). Falls back to CG (in the
   charts) when Newton does not converge. Returns the energy. */
static double lce__lam_polish(lce__lam_obj *ob, double *x, int cg_fallback)
{
    double C[27], xc[15], lo[15], hi[15], e;
    int nl = ob->order == 2 ? 3 : 1, n = 5 * nl;
    lce_opt_stats_t ns;
    lce__lam_make_charts(C, xc, x, nl);
    ob->C = C;
    lce__lam_bounds(lo, hi);
    if (lce_newton_polish(lce__lam_objfn, ob, n, xc, lo, hi, 0, 0, 30, &ns) != LCE_OK && ns.gnorm > 1e-9 &&
        cg_fallback) {
        lce_cg_options_t o = lce_cg_options_default();
        lce_opt_stats_t st;
        o.lower = lo; o.upper = hi; o.max_iter = 2000; o.gtol = 1e-11;
        lce_cg_minimize(lce__lam_objfn, ob, n, xc, &o, &st);
        lce_newton_polish(lce__lam_objfn, ob, n, xc, lo, hi, 0, 0, 30, &ns);
    }
    e = lce__lam_objfn(ob, xc, NULL);
    ob->C = NULL;
    lce__lam_from_charts(x, xc, C, nl);
    return e;
}


static void lce__lam_random(double *x, int nlam, lce_rng_t *r, double smax)
{
    int k;
    for (k = 0; k < nlam; k++) {
        double *l = x + 5 * k;
        l[0] = lce_rng_uniform(r);
        l[1] = acos(1.0 - 2.0 * lce_rng_uniform(r)); /* uniform normal on the sphere */
        l[2] = 2 * LCE__PI * lce_rng_uniform(r);
        l[3] = 2 * LCE__PI * lce_rng_uniform(r);
        l[4] = smax * lce_rng_uniform(r);
    }
}

/* homogeneous state as a microstructure: f = 1, s = 0 */
static void lce__lam_none(double l[15])
{
    int k;
    for (k = 0; k < 15; k++) l[k] = 0;
    l[0] = l[5] = l[10] = 1;
}

/* wrap angles to canonical ranges (only cosmetic: the energy is periodic) */
static void lce__lam_canon(double *x, int nlam)
{
    int k, j;
    for (k = 0; k < nlam; k++)
        for (j = 1; j <= 3; j++) {
            double v = fmod(x[5 * k + j], 2 * LCE__PI);
            if (v < 0) v += 2 * LCE__PI;
            x[5 * k + j] = v;
        }
}

/* CG from x (in/out); returns the energy; counts evaluations */
static double lce__lam_cg(lce__lam_obj *ob, double *x, int maxit)
{
    double lo[15], hi[15];
    lce_cg_options_t o = lce_cg_options_default();
    lce_opt_stats_t st;
    int n = ob->order == 2 ? 15 : 5;
    lce__lam_bounds(lo, hi);
    o.lower = lo; o.upper = hi;
    o.max_iter = maxit;
    o.gtol = 1e-11;
    lce_cg_minimize(lce__lam_objfn, ob, n, x, &o, &st);
    if (!(st.f - st.f == 0.0)) return HUGE_VAL;
    return st.f;
}

/* finalise a point: energy, stress (volume average), order */
static void lce__lam_finish(const lce_lam_ni_t *p, int order, const double L[9], double *l, double *W,
                            double P[9], unsigned char *ordout)
{
    double W0, P0[9];
    int i;
    lce__lam_canon(l, order == 2 ? 3 : 1);
    W0 = lce_ni_eval(p->mu, p->lambda_s, p->alpha, p->n0, L, P0, NULL);
    if (order == 2) *W = lce_lam2_energy(lce_lam_ni_fn, p, L, l, NULL, P, NULL);
    else *W = lce_lam1_energy(lce_lam_ni_fn, p, L, l, NULL, P, NULL);
    if (!(*W <= W0)) { /* homogeneous is better (or NaN): no microstructure */
        lce__lam_none(l);
        *W = W0;
        memcpy(P, P0, sizeof P0);
    }
    if (order == 2) i = lce_lam2_order(L, l, 1e-6, 1e-9);
    else {
        double l15[15];
        lce__lam_none(l15);
        memcpy(l15 + 5, l, 5 * sizeof(double));
        i = lce_lam2_order(L, l15, 1e-6, 1e-9);
    }
    *ordout = (unsigned char)i;
}

/* embed a rank-1 laminate (5) as a rank-2 twin (15): f2 = 1, l11 = l1 */
static void lce__lam_embed(double x[15], const double l1[5], lce_rng_t *r, double smax)
{
    lce__lam_random(x, 3, r, smax);
    x[0] = 1.0;
    memcpy(x + 5, l1, 5 * sizeof(double));
}

/* rotate a microstructure (15) from the frame of Lt to the frame of F = R1 Lt R2: m -> R1 m,
   g -> R1 g for each of the three laminates */
static void lce__lam_rotate_n(double *out, const double *in, int nlam, const double R1[9])
{
    int k, i;
    for (k = 0; k < nlam; k++) {
        const double *l = in + 5 * k;
        double m[3], a[3], g[3], m2[3], g2[3];
        lce_lam_dirs(l, m, a, NULL, NULL);
        for (i = 0; i < 3; i++) g[i] = l[4] * a[i];
        lce_m3_mv(m2, R1, m);
        lce_m3_mv(g2, R1, g);
        out[5 * k] = l[0];
        lce_lam_from_vectors(out + 5 * k, m2, g2);
    }
}
static void lce__lam_rotate(double out[15], const double in[15], const double R1[9])
{
    lce__lam_rotate_n(out, in, 3, R1);
}

typedef struct lce__sa_lam { lce_law_eval_fn W; const void *ctx; const double *L; long nev; } lce__sa_lam;
static double lce__sa_lam_fn(void *c, const double *x, double *g)
{
    lce__sa_lam *s = (lce__sa_lam *)c;
    s->nev++;
    return lce_lam1_energy(s->W, s->ctx, s->L, x, g, NULL, NULL);
}

/* one rank-1 relaxation of W (any law) at L: SA over the box D, CG from it and from `starts`
   spread starts; returns the best energy, l in best[5] */
static double lce__lam1_global(lce_law_eval_fn W, const void *ctx, const double L[9], const lce_tab_options_t *o,
                               lce_rng_t *rng, double best[5], long *nev)
{
    lce__sa_lam sl;
    lce_sa_options_t so = lce_sa_options_default();
    double lo[5] = {0, 0, 0, 0, 0}, hi[5], x[5], Eb = HUGE_VAL, e, clo[15], chi[15];
    int per[5] = {0, 0, 1, 1, 0}, s;
    lce_opt_stats_t st;
    lce_cg_options_t co = lce_cg_options_default();
    hi[0] = 1; hi[1] = LCE__PI; hi[2] = 2 * LCE__PI; hi[3] = 2 * LCE__PI; hi[4] = o->s_max;
    sl.W = W; sl.ctx = ctx; sl.L = L; sl.nev = 0;
    so.lower = lo; so.upper = hi; so.periodic = per; so.max_eval = o->sa_evals;
    so.seed = lce_rng_u64(rng);
    lce_sa_minimize(lce__sa_lam_fn, &sl, 5, x, 0, &so, &st);
    lce__lam_bounds(clo, chi);
    co.lower = clo; co.upper = chi; co.max_iter = o->cg_max_iter; co.gtol = 1e-11;
    for (s = -1; s < o->paper_starts; s++) {
        if (s >= 0) lce__lam_random(x, 1, rng, o->s_max);
        lce_cg_minimize(lce__sa_lam_fn, &sl, 5, x, &co, &st);
        e = st.f;
        if (e < Eb) { Eb = e; memcpy(best, x, 5 * sizeof(double)); }
        if (s == -1) { /* next starts are spread: reuse rng */ }
    }
    *nev += sl.nev;
    return Eb;
}

/* ======================================================================================
   7. TABLES OF THE RELAXED ENERGIES (SI "Relaxation", "Computation of the stress")
   ====================================================================================== */
/* METHOD
   INVARIANTS. For an isochoric F (det F = 1) with ordered stretches L1 <= L2 <= L3 (singular
     values) and right stretch axes v1, v2, v3 (reference frame), n0 = x:
       theta = angle between n0 and the plane (v1, v3) = asin |n0.v2|           in [0, pi/2]
       phi   = angle between v1 and the projection of n0 on that plane
             = atan2(|n0.v3|, |n0.v1|), phi := 0 when theta = pi/2            in [0, pi/2]
     The admissible L1 for a given L3 is [L3^-2, L3^-1/2] (L2 = 1/(L1 L3) in [L1, L3]); the table
     uses the normalised coordinate
       t = log(L1 / L3^-2) / log(L3^-1/2 / L3^-2) = log(L1 L3^2) / (1.5 log L3)      in [0, 1]
     (t = 0: L2 = L3, t = 1: L1 = L2; at L3 = 1 every t is the identity, we take t = 1/2).
     The SI's test deformation is Lt = L1 u1(x)u1 + L2 u2(x)u2 + L3 u3(x)u3 with
       u1 = (cos th cos ph, -sin ph, sin th cos ph), u2 = (-sin th, 0, cos th),
       u3 = (-cos th sin ph, -cos ph, -sin th sin ph)   (right-handed: u1 x u2 = u3),
     and F = R1 Lt R2 with R1, R2 proper rotations, R2 n0 = +-n0 (the sign ambiguities
     u_i -> -u_i are absorbed into R1, R2; using n0 -> -n0 when the parity of the signs would
     need a reflection). Every energy here is invariant under F -> Q1 F Q2 for rotations Q1 and
     rotations Q2 with Q2 n0 = +-n0, hence W(F) = W(Lt) and P(F) = R1 P(Lt) R2.
     For another n0 the table (built for x) is used through a rotation Q with Q x = n0:
     W_n0(F) = W_x(F Q), P_n0(F) = P_x(F Q) Q^T.
     Degenerate cases: equal stretches leave the frame free inside the eigenspace; whatever frame
     the SVD picks gives the same Lt up to a rotation that the energy does not see. F = I: L3 = 1
     (the table's L3 = 1 slice is filled with one value, its stress made transversely isotropic,
     so the stress at I is the same whatever frame the invariants pick).
   TABLES. A grid n[0] x n[1] x n[2] x n[3] over (t, L3, theta, phi) in [0,1] x [1, l3_max] x
     [0, pi/2]^2 (default 11 x 31 x 11 x 11, l3_max = 4). Per point: energy W(Lt), PK1 P(Lt) as
     the volume average of the variants' W_NI stresses (SI "Computation of the stress"), the
     microstructure l (15 values; order 1 tables use the first 5) in the frame of Lt, and the
     order (0 none, 1 rank-1 laminate, 2 rank-2 twin).
   BUILD ROUTES. LCE_TAB_FAST (default): per point, `starts1` random rank-1 CG runs, the best
     embedded as a rank-2 twin (f2 = 1) plus `starts` random 15-parameter CG runs (and, with
     opt.seed_table, the rank-1 table's own microstructure), a Newton polish; then propagation
     sweeps: every point re-runs CG from the microstructures of its 8 axis neighbours (read from a
     snapshot taken at the start of the sweep, so the result does not depend on the thread count),
     until a sweep improves nothing. LCE_TAB_PAPER: the SI's steps: for W_R1 simulated annealing
     over D = [0,1] x [0,pi] x [0,2pi]^2 x [0, s_max], CG from it and from `paper_starts` spread
     starts, propagation; for W_R2 the same 5-parameter search on the interpolated W_R1 (its
     stress as the gradient; W_NI outside the R1 table), then the assembled 15-parameter guess
     (l2, l1(L1), l1(L2)) and the final 15-parameter CG with analytic gradients (plus the R2
     propagation sweeps unless max_sweeps = 0). Every CG respects 0 <= f <= 1 by projection.
     Point i's random numbers come from lce_rng_split(seed, i): thread-count independent.
   INTERPOLATION. Tensor-product Catmull-Rom cubic (default) or multilinear, over the four axes.
     theta and phi use the mirror symmetries w(-th) = w(th), w(pi - th) = w(th) (same for phi):
     ghost nodes are mirror images (stress components pick up the signs of the reflection of the
     SI frame: theta = 0: diag(1,1,-1), theta = pi/2: diag(-1,1,1), phi: diag(1,-1,1)); t and
     L3 use linear extrapolation for the ghost node. The microstructure reported is the one of
     the nearest grid point, rotated into the frame of F (angles are not interpolated).
   OUT OF RANGE (L3 > l3_max, or not isochoric within 1e-6): policy LCE_TAB_OOR_EXACT (default):
     exact re-minimisation seeded from the nearest grid points; LCE_TAB_OOR_NI: the unrelaxed
     W_NI; LCE_TAB_OOR_CLAMP: the table at L3 = l3_max (cheap, not an energy of F). Each
     occurrence increments a counter (OpenMP-atomic; lce_tab_out_of_range).
*/

/* ---- 7.1 invariants (t, L3, theta, phi) --------------------------------------------------- */
LCEDEF double lce_inv_t_from_l1(double L1, double L3)
{
    double d = 1.5 * log(L3), t;
    if (!(d > 1e-13)) return 0.5;
    t = log(L1 * L3 * L3) / d;
    return t < 0 ? 0 : (t > 1 ? 1 : t);
}

LCEDEF double lce_inv_l1_from_t(double t, double L3)
{
    return exp(-2.0 * log(L3) + t * 1.5 * log(L3));
}

static void lce__inv_frame(double u[9], double th, double ph)
{
    /* rows: u1, u2, u3 */
    double ct = cos(th), st = sin(th), cp = cos(ph), sp = sin(ph);
    u[0] = ct * cp;  u[1] = -sp; u[2] = st * cp;
    u[3] = -st;      u[4] = 0;   u[5] = ct;
    u[6] = -ct * sp; u[7] = -cp; u[8] = -st * sp;
}

LCEDEF void lce_inv_test_deformation(double Lt[9], double L1, double L3, double th, double ph)
{
    double u[9], L[3];
    int i, j, k;
    L[0] = L1; L[1] = 1.0 / (L1 * L3); L[2] = L3;
    lce__inv_frame(u, th, ph);
    for (i = 0; i < 3; i++)
        for (j = 0; j < 3; j++) {
            double s = 0;
            for (k = 0; k < 3; k++) s += L[k] * u[3 * k + i] * u[3 * k + j];
            Lt[3 * i + j] = s;
        }
}

/* rotation Q with Q x = n (unit): Q = [n, p, n x p] as columns */
static void lce__rot_to(double Q[9], const double n_in[3])
{
    double n[3], p[3], q[3];
    memcpy(n, n_in, sizeof n);
    lce_v3_normalize(n);
    if (fabs(n[0]) < 0.9) { p[0] = 1; p[1] = 0; p[2] = 0; } else { p[0] = 0; p[1] = 1; p[2] = 0; }
    {
        double d = lce_v3_dot(p, n);
        int i;
        for (i = 0; i < 3; i++) p[i] -= d * n[i];
    }
    lce_v3_normalize(p);
    lce_v3_cross(q, n, p);
    Q[0] = n[0]; Q[1] = p[0]; Q[2] = q[0];
    Q[3] = n[1]; Q[4] = p[1]; Q[5] = q[1];
    Q[6] = n[2]; Q[7] = p[2]; Q[8] = q[2];
}

static int lce__is_x(const double n0[3])
{
    return !n0 || (n0[0] == 1.0 && n0[1] == 0.0 && n0[2] == 0.0);
}

LCEDEF lce_result lce_inv_decompose(const double F[9], const double n0[3], double inv[4], double L[3],
                                    double R1[9], double R2[9])
{
    double G[9], Q[9], U[9], V[9], s[3], c[3], th, ph, u[9], ux[3], eps[3];
    int i, j, k;
    lce_result r;
    if (!lce_m3_isfinite(F)) return LCE_ERR_NAN;
    if (!(lce_m3_det(F) > 0)) return LCE_ERR_INVERTED;
    if (lce__is_x(n0)) { lce_m3_copy(G, F); lce_m3_identity(Q); }
    else { lce__rot_to(Q, n0); lce_m3_mul(G, F, Q); }
    r = lce_svd3(G, U, s, V);
    if (r != LCE_OK) return r;
    for (i = 0; i < 3; i++) c[i] = V[3 * 0 + i]; /* c_i = v_i . x (column i of V, row 0) */
    {
        double a2 = fabs(c[1]);
        if (a2 > 1) a2 = 1;
        th = asin(a2);
        if (fabs(c[0]) < 1e-15 && fabs(c[2]) < 1e-15) { th = 0.5 * LCE__PI; ph = 0; }
        else ph = atan2(fabs(c[2]), fabs(c[0]));
    }
    lce__inv_frame(u, th, ph);
    ux[0] = u[0]; ux[1] = u[3]; ux[2] = u[6]; /* u_i . x */
    /* signs: eps_i (u_i.x) = kappa c_i with kappa = +-1, eps1 eps2 eps3 = +1 */
    {
        int det[3], nfree = 0, prod = 1;
        for (i = 0; i < 3; i++) {
            if (fabs(ux[i]) > 1e-13 && fabs(c[i]) > 1e-13) {
                eps[i] = (ux[i] * c[i] > 0) ? 1.0 : -1.0;
                det[i] = 1;
                prod *= (eps[i] > 0 ? 1 : -1);
            } else { eps[i] = 1.0; det[i] = 0; nfree++; }
        }
        if (prod < 0) {
            if (nfree > 0) {
                for (i = 0; i < 3; i++) if (!det[i]) { eps[i] = -1.0; break; }
            } else {
                for (i = 0; i < 3; i++) eps[i] = -eps[i]; /* kappa = -1: n0 -> -n0 */
            }
        }
    }
    if (inv) {
        inv[0] = lce_inv_t_from_l1(s[0], s[2]);
        inv[1] = s[2];
        inv[2] = th;
        inv[3] = ph;
    }
    if (L) { L[0] = s[0]; L[1] = s[1]; L[2] = s[2]; }
    if (R1) {
        for (i = 0; i < 3; i++)
            for (j = 0; j < 3; j++) {
                double a = 0;
                for (k = 0; k < 3; k++) a += eps[k] * U[3 * i + k] * u[3 * k + j];
                R1[3 * i + j] = a;
            }
    }
    if (R2) {
        double T[9];
        for (i = 0; i < 3; i++)
            for (j = 0; j < 3; j++) {
                double a = 0;
                for (k = 0; k < 3; k++) a += eps[k] * u[3 * k + i] * V[3 * j + k];
                T[3 * i + j] = a;
            }
        if (lce__is_x(n0)) lce_m3_copy(R2, T);
        else lce_m3_mul_nt(R2, T, Q);
    }
    return LCE_OK;
}


/* ---- 7.2 the table object and its grid ---------------------------------------------------- */
#define LCE__TAB_MAXVIEW 16
typedef struct lce__tab_view {
    const lce_table_t *t;
    double n0[3];
    double mu_scale;
    int exact;
} lce__tab_view;

struct lce_table {
    int order, n[4], method, part_k, part_n;
    double mu, ls, alpha, l3max, build_seconds;
    uint64_t seed;
    long npts;
    double *W, *P, *ms;      /* npts, 9 npts, 15 npts */
    unsigned char *ord, *stage;
    uint32_t *imp;
    int cubic, oor;          /* interpolation LCE_TAB_LINEAR / CUBIC / SMOOTH, out-of-range policy */
    long *oor_count;         /* separately allocated: mutable through const tables */
    lce_tab_smooth_t *smooth; /* the smooth (variational) evaluator, owned; NULL if none */
    lce__tab_view *views;    /* LCE__TAB_MAXVIEW */
    int nviews;
};

LCEDEF lce_tab_options_t lce_tab_options_default(void)
{
    lce_tab_options_t o;
    memset(&o, 0, sizeof o);
    o.order = 2;
    o.n[0] = 11; o.n[1] = 31; o.n[2] = 11; o.n[3] = 11;
    o.l3_max = 4;
    o.mu = 1; o.lambda_s = 2; o.alpha = 0.05;
    o.method = LCE_TAB_FAST;
    o.starts = 8;
    o.starts1 = 8;
    o.paper_starts = 30;
    o.sa_evals = 20000;
    o.cg_max_iter = 500;
    o.s_max = 1.5;
    o.max_sweeps = 30;
    o.seed = 1;
    return o;
}

static lce_result lce__tab_alloc(lce_table_t **out, int order, const int n[4], double mu, double ls,
                                 double alpha, double l3max, uint64_t seed, int method)
{
    lce_table_t *t;
    long np, i;
    if (order < 1 || order > 2) return LCE_ERR_ARGS;
    for (i = 0; i < 4; i++) if (n[i] < 2 || n[i] > 10000) return LCE_ERR_ARGS;
    /* finite and physically meaningful parameters (a file can carry anything) */
    if (!(mu > 0 && mu < 1e100) || !(ls >= 1e-3 && ls <= 1e3) || !(alpha >= 0 && alpha <= 1e3) ||
        !(l3max > 1 && l3max <= 1e3) || method < 0 || method > 1) return LCE_ERR_ARGS;
    np = (long)n[0] * n[1] * n[2] * n[3];
    if (np > 50000000L) return LCE_ERR_ARGS;
    t = (lce_table_t *)LCE_MALLOC(sizeof *t);
    if (!t) return LCE_ERR_NOMEM;
    memset(t, 0, sizeof *t);
    t->order = order;
    memcpy(t->n, n, sizeof t->n);
    t->mu = mu; t->ls = ls; t->alpha = alpha; t->l3max = l3max; t->seed = seed; t->method = method;
    t->npts = np;
    t->W = (double *)LCE_MALLOC(sizeof(double) * (size_t)np * 25);
    t->ord = (unsigned char *)LCE_MALLOC((size_t)np * 2);
    t->imp = (uint32_t *)LCE_MALLOC(sizeof(uint32_t) * (size_t)np);
    t->oor_count = (long *)LCE_MALLOC(sizeof(long));
    t->views = (lce__tab_view *)LCE_MALLOC(sizeof(lce__tab_view) * LCE__TAB_MAXVIEW);
    if (!t->W || !t->ord || !t->imp || !t->oor_count || !t->views) { lce_tab_free(t); return LCE_ERR_NOMEM; }
    t->P = t->W + np;
    t->ms = t->W + 10 * np;
    t->stage = t->ord + np;
    for (i = 0; i < np * 25; i++) t->W[i] = 0;
    memset(t->ord, 0, (size_t)np * 2);
    memset(t->imp, 0, sizeof(uint32_t) * (size_t)np);
    *t->oor_count = 0;
    t->cubic = 1;
    t->oor = LCE_TAB_OOR_EXACT;
    t->nviews = 0;
    *out = t;
    return LCE_OK;
}

LCEDEF lce_result lce_tab_create(lce_table_t **out, const lce_tab_options_t *opt)
{
    lce_tab_options_t o = opt ? *opt : lce_tab_options_default();
    lce_result r;
    if (!out) return LCE_ERR_ARGS;
    r = lce__tab_alloc(out, o.order, o.n, o.mu, o.lambda_s, o.alpha, o.l3_max, o.seed, o.method);
    if (r == LCE_OK) { (*out)->part_k = o.part_k; (*out)->part_n = o.part_n; }
    return r;
}

LCEDEF void lce_tab_free(lce_table_t *t)
{
    if (!t) return;
    if (t->W) LCE_FREE(t->W);
    if (t->ord) LCE_FREE(t->ord);
    if (t->imp) LCE_FREE(t->imp);
    if (t->oor_count) LCE_FREE(t->oor_count);
    if (t->views) LCE_FREE(t->views);
    lce_tab_smooth_free(t->smooth);
    LCE_FREE(t);
}

LCEDEF void lce_tab_get_info(const lce_table_t *t, lce_tab_info_t *info)
{
    long i;
    int smin = 255;
    memset(info, 0, sizeof *info);
    info->order = t->order;
    memcpy(info->n, t->n, sizeof info->n);
    info->method = t->method;
    info->part_k = t->part_k; info->part_n = t->part_n;
    info->mu = t->mu; info->lambda_s = t->ls; info->alpha = t->alpha; info->l3_max = t->l3max;
    info->seed = t->seed;
    info->build_seconds = t->build_seconds;
    info->points = t->npts;
    for (i = 0; i < t->npts; i++) {
        if (t->stage[i] >= 1) info->done++;
        if (t->stage[i] < smin) smin = t->stage[i];
    }
    info->stage_max = smin;
    info->complete = (info->done == t->npts);
}

LCEDEF lce_result lce_tab_get_point(const lce_table_t *t, long i, lce_tab_point_t *p)
{
    if (!t || !p || i < 0 || i >= t->npts) return LCE_ERR_ARGS;
    p->W = t->W[i];
    memcpy(p->P, t->P + 9 * i, sizeof p->P);
    memcpy(p->l, t->ms + 15 * i, sizeof p->l);
    p->order = t->ord[i];
    p->stage = t->stage[i];
    p->improved = t->imp[i];
    return LCE_OK;
}

LCEDEF lce_result lce_tab_set_point(lce_table_t *t, long i, const lce_tab_point_t *p)
{
    if (!t || !p || i < 0 || i >= t->npts || p->order < 0 || p->order > 2 || p->stage < 0 || p->stage > 255)
        return LCE_ERR_ARGS;
    t->W[i] = p->W;
    memcpy(t->P + 9 * i, p->P, sizeof p->P);
    memcpy(t->ms + 15 * i, p->l, sizeof p->l);
    t->ord[i] = (unsigned char)p->order;
    t->stage[i] = (unsigned char)p->stage;
    t->imp[i] = p->improved;
    return LCE_OK;
}

static void lce__tab_idx(const lce_table_t *t, long i, int ix[4])
{
    ix[0] = (int)(i % t->n[0]); i /= t->n[0];
    ix[1] = (int)(i % t->n[1]); i /= t->n[1];
    ix[2] = (int)(i % t->n[2]); i /= t->n[2];
    ix[3] = (int)i;
}

static long lce__tab_lin(const lce_table_t *t, const int ix[4])
{
    return ix[0] + (long)t->n[0] * (ix[1] + (long)t->n[1] * (ix[2] + (long)t->n[2] * ix[3]));
}

static double lce__tab_axis(const lce_table_t *t, int a, int i)
{
    double u = (double)i / (t->n[a] - 1);
    switch (a) {
    case 0: return u;
    case 1: return 1.0 + (t->l3max - 1.0) * u;
    default: return 0.5 * LCE__PI * u;
    }
}

LCEDEF void lce_tab_point_coords(const lce_table_t *t, long i, double inv[4], double Lt[9])
{
    int ix[4], a;
    double v[4];
    lce__tab_idx(t, i, ix);
    for (a = 0; a < 4; a++) v[a] = lce__tab_axis(t, a, ix[a]);
    if (ix[1] == 0) v[1] = 1.0; /* exact identity */
    if (inv) memcpy(inv, v, sizeof v);
    if (Lt) {
        if (ix[1] == 0) lce_m3_identity(Lt);
        else lce_inv_test_deformation(Lt, lce_inv_l1_from_t(v[0], v[1]), v[1], v[2], v[3]);
    }
}


/* ---- 7.3 evaluation: interpolation, exact re-minimisation, the law interface -------------- */
typedef struct lce__ax { int idx[4]; double w[4]; int mir[4]; int m; } lce__ax;

/* stencil along axis a at coordinate v: up to 4 (node, weight, mirror code) entries.
   mirror code: 0 none, 1 low mirror, 2 high mirror (angular axes only). */
static void lce__tab_stencil(const lce_table_t *t, int a, double v, int cubic, lce__ax *s)
{
    int n = t->n[a], i0, k;
    double lo = lce__tab_axis(t, a, 0), hi = lce__tab_axis(t, a, n - 1), h = (hi - lo) / (n - 1), u, w[4];
    double x = (v - lo) / h;
    if (x < 0) x = 0;
    if (x > n - 1) x = n - 1;
    i0 = (int)floor(x);
    if (i0 > n - 2) i0 = n - 2;
    u = x - i0;
    s->m = 0;
    if (!cubic) {
        s->idx[0] = i0; s->w[0] = 1 - u; s->mir[0] = 0;
        s->idx[1] = i0 + 1; s->w[1] = u; s->mir[1] = 0;
        s->m = 2;
        return;
    }
    w[0] = 0.5 * (-u * u * u + 2 * u * u - u);
    w[1] = 0.5 * (3 * u * u * u - 5 * u * u + 2);
    w[2] = 0.5 * (-3 * u * u * u + 4 * u * u + u);
    w[3] = 0.5 * (u * u * u - u * u);
    for (k = 0; k < 4; k++) {
        int j = i0 - 1 + k, mir = 0, q;
        double wk = w[k];
        if (j < 0 || j > n - 1) {
            if (a >= 2) { /* mirror */
                if (j < 0) { j = -j; mir = 1; } else { j = 2 * (n - 1) - j; mir = 2; }
                if (j < 0 || j > n - 1) j = j < 0 ? 0 : n - 1;
            } else {      /* linear extrapolation: f(-1) = 2 f(0) - f(1) */
                int j0 = j < 0 ? 0 : n - 1, j1 = j < 0 ? 1 : n - 2;
                int added = 0;
                for (q = 0; q < s->m; q++) if (s->idx[q] == j0 && s->mir[q] == 0) { s->w[q] += 2 * wk; added |= 1; }
                if (!(added & 1)) { s->idx[s->m] = j0; s->w[s->m] = 2 * wk; s->mir[s->m] = 0; s->m++; }
                for (q = 0; q < s->m; q++) if (s->idx[q] == j1 && s->mir[q] == 0) { s->w[q] -= wk; added |= 2; break; }
                if (!(added & 2)) { s->idx[s->m] = j1; s->w[s->m] = -wk; s->mir[s->m] = 0; s->m++; }
                continue;
            }
        }
        for (q = 0; q < s->m; q++) if (s->idx[q] == j && s->mir[q] == mir) { s->w[q] += wk; break; }
        if (q == s->m) { s->idx[s->m] = j; s->w[s->m] = wk; s->mir[s->m] = mir; s->m++; }
    }
}

/* sign of stress component (i,j) under the mirror codes of the theta and phi axes */
static void lce__mirror_q(int mth, int mph, double q[3])
{
    q[0] = q[1] = q[2] = 1;
    if (mth == 1) q[2] = -q[2];
    if (mth == 2) q[0] = -q[0];
    if (mph) q[1] = -q[1];
}

/* interpolate W and P(Lt) at invariants v; returns the nearest grid index in *inear */
static void lce__tab_interp_mode(const lce_table_t *t, int cubic, const double v[4], double *W, double P[9],
                                 long *inear)
{
    lce__ax s[4];
    int a, i0, i1, i2, i3, k, ix[4];
    double w = 0, p[9] = {0, 0, 0, 0, 0, 0, 0, 0, 0};
    for (a = 0; a < 4; a++) lce__tab_stencil(t, a, v[a], cubic, &s[a]);
    for (i3 = 0; i3 < s[3].m; i3++)
        for (i2 = 0; i2 < s[2].m; i2++) {
            double q[3], sg[9];
            lce__mirror_q(s[2].mir[i2], s[3].mir[i3], q);
            for (k = 0; k < 9; k++) sg[k] = q[k / 3] * q[k % 3];
            for (i1 = 0; i1 < s[1].m; i1++)
                for (i0 = 0; i0 < s[0].m; i0++) {
                    double wt = s[0].w[i0] * s[1].w[i1] * s[2].w[i2] * s[3].w[i3];
                    long id;
                    const double *pp;
                    if (wt == 0) continue;
                    ix[0] = s[0].idx[i0]; ix[1] = s[1].idx[i1]; ix[2] = s[2].idx[i2]; ix[3] = s[3].idx[i3];
                    id = lce__tab_lin(t, ix);
                    w += wt * t->W[id];
                    if (!P) continue; /* energy only: skip the 9 stress components */
                    pp = t->P + 9 * id;
                    for (k = 0; k < 9; k++) p[k] += wt * sg[k] * pp[k];
                }
        }
    *W = w;
    if (P) memcpy(P, p, sizeof p);
    if (inear) {
        for (a = 0; a < 4; a++) {
            double lo = lce__tab_axis(t, a, 0), hi = lce__tab_axis(t, a, t->n[a] - 1);
            double x = (v[a] - lo) / (hi - lo) * (t->n[a] - 1);
            int j = (int)floor(x + 0.5);
            ix[a] = j < 0 ? 0 : (j > t->n[a] - 1 ? t->n[a] - 1 : j);
        }
        *inear = lce__tab_lin(t, ix);
    }
}
static void lce__tab_interp(const lce_table_t *t, const double v[4], double *W, double P[9], long *inear)
{
    lce__tab_interp_mode(t, t->cubic, v, W, P, inear);
}

static void lce__tab_micro_fill(lce_tab_micro_t *mi, int order, const double F[9], const double l[15])
{
    mi->order = order;
    memcpy(mi->l, l, 15 * sizeof(double));
    lce_lam2_variants(mi->Lv, mi->vf, F, l);
}

LCEDEF void lce_tab_set_interp(lce_table_t *t, int mode)
{
    if (!t) return;
    t->cubic = mode == LCE_TAB_SMOOTH ? (t->smooth ? LCE_TAB_SMOOTH : LCE_TAB_CUBIC) : mode ? LCE_TAB_CUBIC : LCE_TAB_LINEAR;
}
LCEDEF int lce_tab_get_interp(const lce_table_t *t) { return t ? t->cubic : -1; }
LCEDEF void lce_tab_set_oor_policy(lce_table_t *t, int policy) { if (t && policy >= 0 && policy <= 2) t->oor = policy; }
LCEDEF long lce_tab_out_of_range(const lce_table_t *t)
{
    long v;
    if (!t) return 0;
    v = lce__count_read(t->oor_count);
    return v + (t->smooth ? lce_tab_smooth_out_of_range(t->smooth) : 0);
}
LCEDEF void lce_tab_reset_out_of_range(const lce_table_t *t)
{
    if (!t) return;
    lce__count_reset(t->oor_count);
    if (t->smooth) lce_tab_smooth_reset_out_of_range(t->smooth);
}
static void lce__tab_count_oor(const lce_table_t *t)
{
    lce__count_add(t->oor_count);
}

static lce_result lce__tab_eval_grid(const lce_table_t *t, int cubic, const double n0[3], const double F[9],
                                     double *W, double P[9], lce_tab_micro_t *micro);
LCEDEF lce_result lce_tab_eval(const lce_table_t *t, const double n0[3], const double F[9], double *W,
                               double P[9], lce_tab_micro_t *micro)
{
    double v[4], L[3], R1[9], R2[9], w;
    long inear;
    lce_result r;
    if (!t || !F) return LCE_ERR_ARGS;
    if (t->cubic == LCE_TAB_SMOOTH) { /* W, P from the spline; a microstructure from the nearest node */
        r = (W || P) ? lce_tab_smooth_eval(t->smooth, n0, F, W, P) : LCE_OK;
        if (r != LCE_OK || !micro) return r;
        r = lce_inv_decompose(F, n0, v, L, R1, R2);
        if (r != LCE_OK) return r;
        if (v[1] > t->l3max) v[1] = t->l3max;
        lce__tab_interp(t, v, &w, NULL, &inear);
        {
            double l[15];
            lce__lam_rotate(l, t->ms + 15 * inear, R1);
            lce__tab_micro_fill(micro, t->ord[inear], F, l);
            micro->out_of_range = L[2] > t->l3max;
        }
        return LCE_OK;
    }
    return lce__tab_eval_grid(t, t->cubic, n0, F, W, P, micro);
}

/* lce_tab_eval by interpolation of the grid (cubic: LCE_TAB_LINEAR or LCE_TAB_CUBIC), whatever
   the table's own mode */
static lce_result lce__tab_eval_grid(const lce_table_t *t, int cubic, const double n0[3], const double F[9],
                                     double *W, double P[9], lce_tab_micro_t *micro)
{
    double v[4], L[3], R1[9], R2[9], Pt[9], w, T[9], det;
    long inear;
    lce_result r = lce_inv_decompose(F, n0, v, L, R1, R2);
    if (r != LCE_OK) return r;
    det = L[0] * L[1] * L[2];
    if (v[1] > t->l3max * (1 + 1e-12) || fabs(det - 1) > 1e-6) {
        lce__tab_count_oor(t);
        if (t->oor == LCE_TAB_OOR_EXACT) {
            r = lce_tab_exact(t, n0, F, NULL, W, P, micro, NULL);
            if (micro) micro->out_of_range = 1;
            return r;
        }
        if (t->oor == LCE_TAB_OOR_NI) {
            double x0[3] = {1, 0, 0}, Pn[9], nn[3];
            w = lce_ni_eval(t->mu, t->ls, t->alpha, n0 ? n0 : x0, F, P ? Pn : NULL, nn);
            if (W) *W = w;
            if (P) memcpy(P, Pn, sizeof Pn);
            if (micro) {
                double l[15];
                lce__lam_none(l);
                lce__tab_micro_fill(micro, 0, F, l);
                micro->out_of_range = 1;
            }
            return LCE_OK;
        }
        v[1] = t->l3max; /* clamp */
    }
    lce__tab_interp_mode(t, cubic, v, &w, P ? Pt : NULL, micro ? &inear : NULL);
    if (W) *W = w;
    if (P) { lce_m3_mul(T, R1, Pt); lce_m3_mul(P, T, R2); }
    if (micro) {
        double l[15];
        lce__lam_rotate(l, t->ms + 15 * inear, R1);
        lce__tab_micro_fill(micro, t->ord[inear], F, l);
        micro->out_of_range = (v[1] == t->l3max && L[2] > t->l3max);
    }
    return LCE_OK;
}

/* lce_tab_exact: re-minimise the rank-2 (order-1 table: rank-1) laminate energy of W_NI at F
   itself (frame of F: no invariants involved, so nearby F give nearby microstructures).
   seed == NULL: CG from the microstructures of the 16 grid points around F's invariants (rotated
   into F's frame), 4 random starts (seeded by the bits of F: deterministic) and the homogeneous
   state; the lowest wins, then a Newton polish.
   seed != NULL (15 values in F's frame, e.g. micro->l of a base state): ONE CG from the seed,
   so finite differences around a base state stay on one minimisation branch.
   P is the volume average of the variants' stresses (= dW/dF at the minimiser). st may be NULL.
   For finite-difference moduli: call once at the base F0 with seed NULL, then at every
   F0 + h E with seed = micro.l of the base. Thread-safe. Cost: one to ~20 laminate CG runs. */
LCEDEF lce_result lce_tab_exact(const lce_table_t *t, const double n0[3], const double F[9],
                                const double *seed, double *W, double P[9], lce_tab_micro_t *micro,
                                lce_opt_stats_t *st)
{
    lce_lam_ni_t p;
    lce__lam_obj ob;
    double x0n[3] = {1, 0, 0}, best[15], x[15], Eb, e;
    int order, k;
    long nev0;
    if (!t || !F) return LCE_ERR_ARGS;
    if (!lce_m3_isfinite(F)) return LCE_ERR_NAN;
    if (!(lce_m3_det(F) > 0)) return LCE_ERR_INVERTED;
    order = t->order;
    p = lce_lam_ni_make(t->mu, t->ls, t->alpha, n0 ? n0 : x0n);
    ob.W = lce_lam_ni_fn; ob.ctx = &p; ob.L = F; ob.nev = 0; ob.order = order; ob.C = NULL;
    lce__lam_none(best);
    Eb = lce_ni_eval(p.mu, p.lambda_s, p.alpha, p.n0, F, NULL, NULL);
    if (seed) {
        double Id[9];
        lce_m3_identity(Id);
        lce__lam_rotate(x, seed, Id); /* canonical form of the seed (same microstructure) */
        Eb = lce__lam_polish(&ob, x, 1);
        memcpy(best, x, sizeof x);  /* the branch of the seed, even if not the lowest */
    } else {
        double v[4], R1[9], tried[16 * 15];
        int a, c, ntried = 0;
        lce_result r = lce_inv_decompose(F, n0, v, NULL, R1, NULL);
        if (r != LCE_OK) return r;
        if (v[1] > t->l3max) v[1] = t->l3max;
        for (c = 0; c < 16; c++) {
            int ix[4], dup = 0, q;
            long id;
            for (a = 0; a < 4; a++) {
                double lo = lce__tab_axis(t, a, 0), hi = lce__tab_axis(t, a, t->n[a] - 1);
                double xx = (v[a] - lo) / (hi - lo) * (t->n[a] - 1);
                int j = (int)floor(xx);
                if (j > t->n[a] - 2) j = t->n[a] - 2;
                if (j < 0) j = 0;
                ix[a] = j + ((c >> a) & 1);
            }
            id = lce__tab_lin(t, ix);
            if (t->stage[id] < 1 || (t->ord[id] == 0 && t->ms[15 * id] == 1.0 && t->ms[15 * id + 4] == 0.0)) continue;
            lce__lam_rotate(x, t->ms + 15 * id, R1);
            for (q = 0; q < ntried && !dup; q++) {
                double d = 0;
                for (k = 0; k < 15; k++) d += fabs(tried[15 * q + k] - x[k]);
                if (d < 1e-9) dup = 1;
            }
            if (dup) continue;
            memcpy(tried + 15 * ntried++, x, sizeof x);
            e = lce__lam_cg(&ob, x, 2000);
            if (e < Eb) { Eb = e; memcpy(best, x, sizeof x); }
        }
        {   /* a few random starts, seeded by F itself (deterministic, thread-safe) */
            lce_rng_t rr;
            uint64_t hsh = 0x9E3779B97F4A7C15ull;
            int q;
            for (q = 0; q < 9; q++) { uint64_t b; memcpy(&b, &F[q], 8); hsh = (hsh ^ b) * 0x100000001B3ull; }
            lce_rng_seed(&rr, hsh);
            for (q = 0; q < 4; q++) {
                lce__lam_random(x, order == 2 ? 3 : 1, &rr, 1.5);
                if (order == 1) { for (k = 5; k < 15; k++) x[k] = 0; x[5] = x[10] = 1; }
                e = lce__lam_cg(&ob, x, 2000);
                if (e < Eb) { Eb = e; memcpy(best, x, sizeof x); }
            }
        }
        if (Eb < HUGE_VAL && best[0] != 1.0) {
            memcpy(x, best, sizeof x);
            e = lce__lam_polish(&ob, x, 0);
            if (e <= Eb + 1e-12 * fabs(Eb)) { Eb = e < Eb ? e : Eb; memcpy(best, x, sizeof x); }
        }
    }
    nev0 = ob.nev;
    {
        double Pv[9], W0;
        unsigned char o8;
        lce__lam_finish(&p, order, F, best, &W0, Pv, &o8);
        if (seed) { /* keep the branch: recompute without the homogeneous override */
            if (order == 2) W0 = lce_lam2_energy(lce_lam_ni_fn, &p, F, best, NULL, Pv, NULL);
            else W0 = lce_lam1_energy(lce_lam_ni_fn, &p, F, best, NULL, Pv, NULL);
        }
        if (order == 1) { for (k = 5; k < 15; k++) best[k] = 0; best[5] = best[10] = 1; }
        if (W) *W = W0;
        if (P) memcpy(P, Pv, sizeof Pv);
        if (micro) { lce__tab_micro_fill(micro, o8, F, best); micro->out_of_range = 0; }
    }
    if (st) { memset(st, 0, sizeof *st); st->evaluations = (int)nev0; st->f = Eb; st->converged = 1; }
    return LCE_OK;
}

/* ---- the law interface ------------------------------------------------------------------- */
/* The exact evaluator as a plug-in law with a fixed seed, for finite-difference moduli through
   the core's wrapper (bulk, mixture):
       lce_tab_exact_ctx_t X = {table, NULL, seed};           // seed: micro.l at the base state
       m.law = LCE_LAW_R2; m.relaxed = lce_tab_exact_law; m.relaxed_ctx = &X;
   then lce_law_pk1(&m, F0 + h E, ...) re-minimises on the seed's branch. n0 == NULL means x;
   seed == NULL means a seedless lce_tab_exact. The evaluator sees the isochoric F. */
LCEDEF lce_result lce_tab_exact_law(const void *ctx, const double F[9], double *W, double P[9], double n[3])
{
    const lce_tab_exact_ctx_t *x = (const lce_tab_exact_ctx_t *)ctx;
    lce_tab_micro_t mi;
    lce_result r;
    if (!x) return LCE_ERR_ARGS;
    r = lce_tab_exact(x->table, x->n0, F, x->seed, W, P, n ? &mi : NULL, NULL);
    if (r == LCE_OK && n) {
        int j, jb = 0;
        double x0[3] = {1, 0, 0};
        for (j = 1; j < 4; j++) if (mi.vf[j] > mi.vf[jb]) jb = j;
        lce_ni_eval(1.0, x->table->ls, x->table->alpha, x->n0 ? x->n0 : x0, mi.Lv + 9 * jb, NULL, n);
    }
    return r;
}

static lce_result lce__tab_law_fn(const void *ctx, const double F[9], double *W, double P[9], double n[3])
{
    const lce__tab_view *vw = (const lce__tab_view *)ctx;
    lce_tab_micro_t mi;
    double w;
    lce_result r;
    int k;
    if (vw->exact) r = lce_tab_exact(vw->t, vw->n0, F, NULL, &w, P, n ? &mi : NULL, NULL);
    else r = lce_tab_eval(vw->t, vw->n0, F, &w, P, n ? &mi : NULL);
    if (r != LCE_OK) return r;
    if (W) *W = w * vw->mu_scale;
    if (P) for (k = 0; k < 9; k++) P[k] *= vw->mu_scale;
    if (n) {
        /* director of the variant with the largest volume fraction */
        int j, jb = 0;
        double x0[3] = {1, 0, 0};
        for (j = 1; j < 4; j++) if (mi.vf[j] > mi.vf[jb]) jb = j;
        lce_ni_eval(1.0, vw->t->ls, vw->t->alpha, vw->n0, mi.Lv + 9 * jb, NULL, n);
        (void)x0;
    }
    return LCE_OK;
}

/* lce_tab_material: m->law = R1 or R2 (the table's order), m->lambda_s, m->alpha from the
   table (m->mu is left: the table's mu is 1 and the evaluator scales by m->mu / table mu),
   m->relaxed, m->relaxed_ctx. exact = 1: every evaluation is lce_tab_exact (seed NULL).
   m->n0 is honoured (it is read at this call: set n0 first). The core applies the bulk wrapper
   and the mixture f around the evaluator (which sees an isochoric F). The context lives in the
   table (freed with it); do not call concurrently with evaluations. */
LCEDEF lce_result lce_tab_material(lce_material_t *m, const lce_table_t *t_in, int exact)
{
    lce_table_t *t = (lce_table_t *)t_in; /* views live in the (heap) table object */
    lce__tab_view *vw = NULL;
    double n0[3];
    int i;
    if (!m || !t) return LCE_ERR_ARGS;
    if (!exact && t->cubic == LCE_TAB_SMOOTH) return lce_tab_smooth_material(m, t->smooth, t);
    memcpy(n0, m->n0, sizeof n0);
    if (!(lce_v3_normalize(n0) > 0)) { n0[0] = 1; n0[1] = n0[2] = 0; }
    for (i = 0; i < t->nviews; i++) {
        lce__tab_view *c = &t->views[i];
        if (c->exact == (exact ? 1 : 0) && c->n0[0] == n0[0] && c->n0[1] == n0[1] && c->n0[2] == n0[2] &&
            c->mu_scale == m->mu / t->mu) { vw = c; break; }
    }
    if (!vw) {
        if (t->nviews >= LCE__TAB_MAXVIEW) return LCE_ERR_NOMEM;
        vw = &t->views[t->nviews++];
        vw->t = t;
        memcpy(vw->n0, n0, sizeof n0);
        vw->exact = exact ? 1 : 0;
        vw->mu_scale = m->mu / t->mu;
    }
    m->law = t->order == 1 ? LCE_LAW_R1 : LCE_LAW_R2;
    m->lambda_s = t->ls;
    m->alpha = t->alpha;
    m->relaxed = lce__tab_law_fn;
    m->relaxed_ctx = vw;
    return LCE_OK;
}


/* ---- 7.4 build: per-point minimisation, propagation, the paper route, merge --------------- */
static lce_result lce__tab_point_fast(const lce_table_t *t, const lce_tab_options_t *o, long i,
                                      double *Wout, double *Pout, double *lout, unsigned char *ordout,
                                      long *nev)
{
    lce_lam_ni_t p;
    lce__lam_obj ob;
    lce_rng_t rng;
    double Lt[9], x[15], best[15], Eb = HUGE_VAL, b1[5], E1 = HUGE_VAL, x0n[3] = {1, 0, 0};
    int s;
    lce_tab_point_coords(t, i, NULL, Lt);
    p = lce_lam_ni_make(t->mu, t->ls, t->alpha, x0n);
    lce_rng_split(&rng, t->seed, (uint64_t)i);
    ob.W = lce_lam_ni_fn; ob.ctx = &p; ob.L = Lt; ob.nev = 0; ob.C = NULL;
    lce__lam_none(best);
    Eb = lce_ni_eval(p.mu, p.lambda_s, p.alpha, p.n0, Lt, NULL, NULL);
    /* rank-1 starts */
    ob.order = 1;
    for (s = 0; s < o->starts1 || (t->order == 1 && s < 1); s++) {
        double e;
        lce__lam_random(x, 1, &rng, o->s_max);
        e = lce__lam_cg(&ob, x, o->cg_max_iter);
        if (e < E1) { E1 = e; memcpy(b1, x, sizeof b1); }
    }
    if (o->seed_table && o->seed_table->order == 1 && o->seed_table->npts == t->npts &&
        o->seed_table->stage[i] >= 1) {
        double e;
        memcpy(x, o->seed_table->ms + 15 * i, 5 * sizeof(double));
        e = lce__lam_cg(&ob, x, o->cg_max_iter);
        if (e < E1) { E1 = e; memcpy(b1, x, sizeof b1); }
    }
    if (t->order == 1) {
        if (E1 < Eb) { Eb = E1; memcpy(best, b1, sizeof b1); }
    } else {
        ob.order = 2;
        if (E1 < HUGE_VAL) {
            double e;
            lce__lam_embed(x, b1, &rng, o->s_max);
            e = lce__lam_cg(&ob, x, o->cg_max_iter);
            if (e < Eb) { Eb = e; memcpy(best, x, sizeof x); }
        }
        for (s = 0; s < o->starts; s++) {
            double e;
            lce__lam_random(x, 3, &rng, o->s_max);
            e = lce__lam_cg(&ob, x, o->cg_max_iter);
            if (e < Eb) { Eb = e; memcpy(best, x, sizeof x); }
        }
    }
    if (best[0] != 1.0 || (t->order == 1 && best[4] != 0)) {
        ob.order = t->order;
        memcpy(x, best, sizeof x);
        if (lce__lam_polish(&ob, x, 0) <= Eb + 1e-12 * fabs(Eb)) memcpy(best, x, sizeof x);
    }
    lce__lam_finish(&p, t->order, Lt, best, Wout, Pout, ordout);
    memcpy(lout, best, 15 * sizeof(double));
    if (t->order == 1) { int k; for (k = 5; k < 15; k++) lout[k] = 0; lout[5] = lout[10] = 1; }
    *nev += ob.nev;
    return LCE_OK;
}

static int lce__tab_params_match(const lce_table_t *t, const lce_tab_options_t *o)
{
    return t->order == o->order && t->n[0] == o->n[0] && t->n[1] == o->n[1] && t->n[2] == o->n[2] &&
           t->n[3] == o->n[3] && t->mu == o->mu && t->ls == o->lambda_s && t->alpha == o->alpha &&
           t->l3max == o->l3_max && t->seed == o->seed && t->method == o->method;
}

/* one propagation try at point i: CG from the snapshot microstructures of its 8 neighbours */
static int lce__tab_propagate_point(lce_table_t *t, const double *snap, long i, long *nev, int maxit)
{
    lce_lam_ni_t p;
    lce__lam_obj ob;
    double Lt[9], x[15], best[15], Eb = t->W[i], x0n[3] = {1, 0, 0};
    int ix[4], a, d, improved = 0;
    lce_tab_point_coords(t, i, NULL, Lt);
    p = lce_lam_ni_make(t->mu, t->ls, t->alpha, x0n);
    ob.W = lce_lam_ni_fn; ob.ctx = &p; ob.L = Lt; ob.nev = 0; ob.order = t->order; ob.C = NULL;
    lce__tab_idx(t, i, ix);
    for (a = 0; a < 4; a++)
        for (d = -1; d <= 1; d += 2) {
            int jx[4];
            long j;
            double e;
            memcpy(jx, ix, sizeof jx);
            jx[a] += d;
            if (jx[a] < 0 || jx[a] >= t->n[a]) continue;
            j = lce__tab_lin(t, jx);
            memcpy(x, snap + 15 * j, sizeof x);
            e = lce__lam_cg(&ob, x, maxit);
            if (e < Eb - 1e-12 * (fabs(Eb) + 1e-300)) { Eb = e; memcpy(best, x, sizeof x); improved = 1; }
        }
    if (improved) {
        unsigned char o8;
        memcpy(x, best, sizeof x);
        if (lce__lam_polish(&ob, x, 0) <= Eb + 1e-12 * fabs(Eb)) memcpy(best, x, sizeof x);
        double W, P[9];
        lce__lam_finish(&p, t->order, Lt, best, &W, P, &o8);
        if (W < t->W[i]) {
            t->W[i] = W;
            memcpy(t->P + 9 * i, P, sizeof P);
            memcpy(t->ms + 15 * i, best, sizeof best);
            if (t->order == 1) { int k; for (k = 5; k < 15; k++) t->ms[15 * i + k] = 0; t->ms[15 * i + 5] = t->ms[15 * i + 10] = 1; }
            t->ord[i] = o8;
        } else improved = 0;
    }
    *nev += ob.nev;
    return improved;
}

/* L3 = 1 slice: all points are F = I; give them the best value and a transversely isotropic
   stress diag(P11, p, p), p = (P22 + P33)/2 */
static void lce__tab_fix_identity(lce_table_t *t)
{
    long i, ib = -1;
    int ix[4];
    double P[9];
    for (i = 0; i < t->npts; i++) {
        lce__tab_idx(t, i, ix);
        if (ix[1] != 0 || t->stage[i] < 1) continue;
        if (ib < 0 || t->W[i] < t->W[ib]) ib = i;
    }
    if (ib < 0) return;
    memset(P, 0, sizeof P);
    P[0] = t->P[9 * ib];
    P[4] = P[8] = 0.5 * (t->P[9 * ib + 4] + t->P[9 * ib + 8]);
    for (i = 0; i < t->npts; i++) {
        lce__tab_idx(t, i, ix);
        if (ix[1] != 0 || t->stage[i] < 1) continue;
        t->W[i] = t->W[ib];
        memcpy(t->P + 9 * i, P, sizeof P);
        if (i != ib) memcpy(t->ms + 15 * i, t->ms + 15 * ib, 15 * sizeof(double));
        t->ord[i] = t->ord[ib];
    }
}

static lce_result lce__tab_point_paper(const lce_table_t *t, const lce_table_t *r1, const lce_tab_options_t *o,
                                       long i, double *Wout, double *Pout, double *lout,
                                       unsigned char *ordout, long *nev);


/* Stage 1: independent per-point minimisation of the points in todo[0..ntodo) (OpenMP,
   dynamic schedule; results are written in a critical section, so the outcome does not depend
   on the thread count). Returns LCE_ERR_INTERRUPTED if the progress callback asked to stop. */
static lce_result lce__tab_stage1(lce_table_t *t, const lce_table_t *r1, const lce_tab_options_t *o,
                                  const long *todo, long ntodo, int nthr, lce_tab_stats_t *S)
{
    long i, done = 0;
    int stop = 0;
    (void)nthr;
#ifdef _OPENMP
#pragma omp parallel for schedule(dynamic, 1) num_threads(nthr)
#endif
    for (i = 0; i < ntodo; i++) {
        long id = todo[i], nev = 0;
        double W, P[9], l[15];
        unsigned char o8;
        int st;
#ifdef _OPENMP
#pragma omp atomic read
#endif
        st = stop;
        if (st) continue;
        if (o->method == LCE_TAB_PAPER) lce__tab_point_paper(t, r1, o, id, &W, P, l, &o8, &nev);
        else lce__tab_point_fast(t, o, id, &W, P, l, &o8, &nev);
#ifdef _OPENMP
#pragma omp critical(lce_tab_build)
#endif
        {
            t->W[id] = W;
            memcpy(t->P + 9 * id, P, sizeof P);
            memcpy(t->ms + 15 * id, l, sizeof l);
            t->ord[id] = o8;
            t->stage[id] = 1;
            t->imp[id] = 0;
            S->cg_evals += nev;
            S->computed++;
            done++;
            if (o->point_done) o->point_done(o->user, t, id, 1);
            if (o->progress && o->progress(o->user, 1, done, ntodo)) {
#ifdef _OPENMP
#pragma omp atomic write
#endif
                stop = 1;
            }
        }
    }
    return stop ? LCE_ERR_INTERRUPTED : LCE_OK;
}

/* the points sweep k must revisit: all at k = 1, then those improved in sweep k-1 and their
   axis neighbours; the others are marked done for sweep k */
static long lce__tab_sweep_todo(lce_table_t *t, int k, long *todo)
{
    long i, ntodo = 0;
    for (i = 0; i < t->npts; i++) {
        int need = 0, ix[4], a, d;
        if (t->stage[i] >= 1 + k) continue;
        if (k == 1) need = 1;
        else {
            uint32_t bit = 1u << (k - 2);
            if (t->imp[i] & bit) need = 1;
            lce__tab_idx(t, i, ix);
            for (a = 0; a < 4 && !need; a++)
                for (d = -1; d <= 1 && !need; d += 2) {
                    int jx[4];
                    memcpy(jx, ix, sizeof jx);
                    jx[a] += d;
                    if (jx[a] < 0 || jx[a] >= t->n[a]) continue;
                    if (t->imp[lce__tab_lin(t, jx)] & bit) need = 1;
                }
        }
        if (need) todo[ntodo++] = i;
        else t->stage[i] = (unsigned char)(1 + k);
    }
    return ntodo;
}

/* Propagation sweeps (Jacobi: every point re-runs CG from its neighbours' microstructures as
   they were at the start of the sweep, so the result is thread-count independent), until a
   sweep improves nothing or max_sweeps (at most 31: one improvement bit per sweep). */
static lce_result lce__tab_sweeps(lce_table_t *t, const lce_tab_options_t *o, long *todo, int nthr,
                                  lce_tab_stats_t *S)
{
    long i, np = t->npts;
    int k, stop = 0;
    double *snap = (double *)LCE_MALLOC(sizeof(double) * 15 * (size_t)np);
    (void)nthr;
    if (!snap) return LCE_ERR_NOMEM;
    for (k = 1; k <= o->max_sweeps && k <= 31 && !stop; k++) {
        long nimp = 0, done = 0, ntodo;
        if (k > 1) {
            int any = 0;
            for (i = 0; i < np && !any; i++) if (t->imp[i] & (1u << (k - 2))) any = 1;
            if (!any) break;
        }
        memcpy(snap, t->ms, sizeof(double) * 15 * (size_t)np);
        ntodo = lce__tab_sweep_todo(t, k, todo);
        S->sweeps = k;
#ifdef _OPENMP
#pragma omp parallel for schedule(dynamic, 4) num_threads(nthr)
#endif
        for (i = 0; i < ntodo; i++) {
            long id = todo[i], nev = 0;
            int imp, st;
#ifdef _OPENMP
#pragma omp atomic read
#endif
            st = stop;
            if (st) continue;
            imp = lce__tab_propagate_point(t, snap, id, &nev, o->cg_max_iter);
#ifdef _OPENMP
#pragma omp critical(lce_tab_build)
#endif
            {
                if (imp) { t->imp[id] |= 1u << (k - 1); nimp++; }
                t->stage[id] = (unsigned char)(1 + k);
                S->cg_evals += nev;
                S->computed++;
                done++;
                if (o->point_done) o->point_done(o->user, t, id, 1 + k);
                if (o->progress && o->progress(o->user, 1 + k, done, ntodo)) {
#ifdef _OPENMP
#pragma omp atomic write
#endif
                    stop = 1;
                }
            }
        }
        S->improved += nimp;
    }
    LCE_FREE(snap);
    if (stop) return LCE_ERR_INTERRUPTED;
    lce__tab_fix_identity(t);
    return LCE_OK;
}

/* lce_tab_build: build (*t == NULL: create) or continue (*t from lce_tab_create/load/merge with
   the same parameters: points already done at a stage are not redone) a table. Deterministic:
   the result does not depend on the thread count (it can depend on where a build was resumed,
   as sweeps read the state at their start). Returns LCE_OK, LCE_ERR_INTERRUPTED (table valid,
   partially done), LCE_ERR_ARGS, LCE_ERR_NOMEM. */
LCEDEF lce_result lce_tab_build(lce_table_t **tp, const lce_tab_options_t *opt, lce_tab_stats_t *stats)
{
    lce_tab_options_t o = opt ? *opt : lce_tab_options_default();
    lce_table_t *t, *r1 = NULL;
    lce_tab_stats_t S;
    lce_result r = LCE_OK;
    long i, np, ntodo = 0, *todo = NULL;
    int nthr = 0;
    double tstart;
    memset(&S, 0, sizeof S);
    if (!tp) return LCE_ERR_ARGS;
    tstart = lce_wall_seconds();
    if (!*tp) {
        r = lce_tab_create(tp, &o);
        if (r != LCE_OK) return r;
    } else if (!lce__tab_params_match(*tp, &o)) return LCE_ERR_ARGS;
    t = *tp;
    np = t->npts;
    S.points = np;
#ifdef _OPENMP
    nthr = o.threads > 0 ? o.threads : omp_get_max_threads(); /* no global side effect */
#endif
    todo = (long *)LCE_MALLOC(sizeof(long) * (size_t)np);
    if (!todo) return LCE_ERR_NOMEM;
    /* paper route: first the rank-1 table on the same grid (SA + CG + propagation) */
    if (o.method == LCE_TAB_PAPER && o.order == 2) {
        lce_tab_options_t o1 = o;
        lce_tab_stats_t s1;
        o1.order = 1;
        o1.max_sweeps = o.max_sweeps > 0 ? o.max_sweeps : 30; /* SI step 3 is part of the pipeline */
        o1.point_done = NULL;
        o1.part_n = 0;
        r = lce_tab_build(&r1, &o1, &s1);
        if (r != LCE_OK) { lce_tab_free(r1); LCE_FREE(todo); return r; }
        S.cg_evals += s1.cg_evals;
        S.computed += s1.computed;
    }
    for (i = 0; i < np; i++)
        if (t->stage[i] < 1 && (o.part_n <= 1 || i % o.part_n == o.part_k)) todo[ntodo++] = i;
    r = lce__tab_stage1(t, r1, &o, todo, ntodo, nthr, &S);
    if (r == LCE_OK && o.part_n <= 1) {
        for (i = 0; i < np && r == LCE_OK; i++) if (t->stage[i] < 1) r = LCE_ERR_ARGS; /* incomplete merge */
        if (r == LCE_OK) {
            lce__tab_fix_identity(t);
            if (o.max_sweeps > 0) r = lce__tab_sweeps(t, &o, todo, nthr, &S);
        }
    }
    t->build_seconds += lce_wall_seconds() - tstart;
    for (i = 0; i < np; i++) if (t->stage[i] >= 1 && t->ord[i] <= 2) S.order_count[t->ord[i]]++;
    if (stats) *stats = S;
    if (r1) lce_tab_free(r1);
    LCE_FREE(todo);
    return r;
}

LCEDEF lce_result lce_tab_merge(lce_table_t *a, const lce_table_t *b, char *err, size_t errsize)
{
    long i;
    if (!a || !b) return LCE_ERR_ARGS;
    if (a->order != b->order || memcmp(a->n, b->n, sizeof a->n) || a->mu != b->mu || a->ls != b->ls ||
        a->alpha != b->alpha || a->l3max != b->l3max || a->seed != b->seed || a->method != b->method) {
        if (err && errsize) snprintf(err, errsize, "tables differ in order, grid, parameters, seed or method");
        return LCE_ERR_FORMAT;
    }
    for (i = 0; i < a->npts; i++)
        if (b->stage[i] > a->stage[i]) {
            a->W[i] = b->W[i];
            memcpy(a->P + 9 * i, b->P + 9 * i, 9 * sizeof(double));
            memcpy(a->ms + 15 * i, b->ms + 15 * i, 15 * sizeof(double));
            a->ord[i] = b->ord[i];
            a->stage[i] = b->stage[i];
            a->imp[i] = b->imp[i];
        }
    a->part_k = 0;
    a->part_n = 0;
    a->build_seconds += b->build_seconds;
    return LCE_OK;
}

typedef struct lce__r1ctx { const lce_table_t *r1; lce_lam_ni_t p; } lce__r1ctx;

/* W_R1 from the interpolated rank-1 table, W_NI outside it (SI: "replacing W_NI by W_R1") */
static lce_result lce__r1_fn(const void *ctx, const double F[9], double *W, double P[9], double n[3])
{
    const lce__r1ctx *c = (const lce__r1ctx *)ctx;
    double v[4], L[3], R1[9], R2[9], Pt[9], T[9], w;
    lce_result r = lce_inv_decompose(F, NULL, v, L, R1, R2);
    (void)n;
    if (r != LCE_OK) return r;
    if (v[1] > c->r1->l3max) {
        w = lce_ni_eval(c->p.mu, c->p.lambda_s, c->p.alpha, c->p.n0, F, P, NULL);
        if (W) *W = w;
        return LCE_OK;
    }
    lce__tab_interp(c->r1, v, &w, P ? Pt : NULL, NULL);
    if (W) *W = w;
    if (P) { lce_m3_mul(T, R1, Pt); lce_m3_mul(P, T, R2); }
    return LCE_OK;
}


static lce_result lce__tab_point_paper(const lce_table_t *t, const lce_table_t *r1, const lce_tab_options_t *o,
                                       long i, double *Wout, double *Pout, double *lout,
                                       unsigned char *ordout, long *nev)
{
    lce_lam_ni_t p;
    lce_rng_t rng;
    double Lt[9], b1[5], best[15], x0n[3] = {1, 0, 0}, E;
    lce_tab_point_coords(t, i, NULL, Lt);
    p = lce_lam_ni_make(t->mu, t->ls, t->alpha, x0n);
    lce_rng_split(&rng, t->seed, (uint64_t)i);
    lce__lam_none(best);
    if (t->order == 1 || !r1) {
        E = lce__lam1_global(lce_lam_ni_fn, &p, Lt, o, &rng, b1, nev);
        memcpy(best, b1, sizeof b1);
        (void)E;
        lce__lam_finish(&p, 1, Lt, best, Wout, Pout, ordout);
        memcpy(lout, best, 5 * sizeof(double));
        { int k; for (k = 5; k < 15; k++) lout[k] = 0; lout[5] = lout[10] = 1; }
        return LCE_OK;
    } else {
        /* W_R2 on the interpolated W_R1, then assemble (l2, l1(L1), l1(L2)) and run the final
           15-parameter CG with analytic gradients */
        lce__r1ctx c;
        double L1[9], L2[9], S[9], x[15], v[4], R1[9], e1, e2;
        long in1, in2, nv = 0;
        lce__lam_obj ob;
        c.r1 = r1; c.p = p;
        lce__lam1_global(lce__r1_fn, &c, Lt, o, &rng, b1, nev);
        memcpy(x, b1, sizeof b1);
        lce_lam_shear(S, b1, 1 - b1[0]); lce_m3_mul(L1, S, Lt);
        lce_lam_shear(S, b1, -b1[0]); lce_m3_mul(L2, S, Lt);
        {
            double Wd, Pd[9];
            lce_inv_decompose(L1, NULL, v, NULL, R1, NULL);
            if (v[1] > r1->l3max) v[1] = r1->l3max;
            lce__tab_interp(r1, v, &Wd, Pd, &in1);
            lce__lam_rotate_n(x + 5, r1->ms + 15 * in1, 1, R1);
            lce_inv_decompose(L2, NULL, v, NULL, R1, NULL);
            if (v[1] > r1->l3max) v[1] = r1->l3max;
            lce__tab_interp(r1, v, &Wd, Pd, &in2);
            lce__lam_rotate_n(x + 10, r1->ms + 15 * in2, 1, R1);
        }
        ob.W = lce_lam_ni_fn; ob.ctx = &p; ob.L = Lt; ob.nev = 0; ob.order = 2; ob.C = NULL;
        e1 = lce__lam_cg(&ob, x, o->cg_max_iter);
        memcpy(best, x, sizeof x);
        /* the rank-1 table's own microstructure embedded (W_R2 <= W_R1 at grid points) */
        lce__lam_embed(x, r1->ms + 15 * i, &rng, o->s_max);
        e2 = lce__lam_cg(&ob, x, o->cg_max_iter);
        if (e2 < e1) memcpy(best, x, sizeof x);
        nv = ob.nev;
        *nev += nv;
        lce__lam_finish(&p, 2, Lt, best, Wout, Pout, ordout);
        memcpy(lout, best, sizeof best);
        return LCE_OK;
    }
}


/* ---- 7.5 file I/O ------------------------------------------------------------------------- */
static const unsigned char lce__tab_magic[8] = {0x89, 'L', 'C', 'E', 'T', '\r', '\n', 0x1a};
#define LCE__TAB_VERSION 1u
#define LCE__TAB_HDR 128


static void lce__hdr_pack(const lce_table_t *t, unsigned char h[LCE__TAB_HDR])
{
    uint32_t u[12];
    double d[5];
    uint64_t s, np, ck;
    memset(h, 0, LCE__TAB_HDR);
    memcpy(h, lce__tab_magic, 8);
    u[0] = LCE__TAB_VERSION; u[1] = 0x01020304u; u[2] = LCE__TAB_HDR; u[3] = (uint32_t)t->order;
    u[4] = (uint32_t)t->n[0]; u[5] = (uint32_t)t->n[1]; u[6] = (uint32_t)t->n[2]; u[7] = (uint32_t)t->n[3];
    u[8] = (uint32_t)t->method; u[9] = (uint32_t)t->part_k; u[10] = (uint32_t)t->part_n; u[11] = 0;
    memcpy(h + 8, u, sizeof u);                 /* 8..56 */
    lce__le_swap(h + 8, 4, 12);
    d[0] = t->mu; d[1] = t->ls; d[2] = t->alpha; d[3] = 1.0; d[4] = t->l3max;
    memcpy(h + 56, d, sizeof d);                /* 56..96 */
    s = t->seed; np = (uint64_t)t->npts;
    memcpy(h + 96, &s, 8);
    memcpy(h + 104, &np, 8);
    memcpy(h + 112, &t->build_seconds, 8);
    lce__le_swap(h + 56, 8, 8);                 /* 56..120: five doubles, seed, count, seconds */
    ck = lce_fnv1a(LCE_FNV1A_INIT, h, 120);
    memcpy(h + 120, &ck, 8);
    lce__le_swap(h + 120, 8, 1);
}

LCEDEF lce_result lce_tab_save(const lce_table_t *t, const char *path)
{
    unsigned char h[LCE__TAB_HDR];
    FILE *f;
    uint64_t ck = LCE_FNV1A_INIT;
    size_t np;
    int ok = 1;
    lce__file_t out;
    lce_result r;
    if (!t) return LCE_ERR_ARGS;
    np = (size_t)t->npts;
    lce__hdr_pack(t, h);
    if ((r = lce__file_begin(&out, path, "wb")) != LCE_OK) return r;
    f = out.fp;
    ok = ok && lce__le_write(f, h, 1, sizeof h, &ck);
    ok = ok && lce__le_write(f, t->W, 8, np, &ck);
    ok = ok && lce__le_write(f, t->P, 8, 9 * np, &ck);
    ok = ok && lce__le_write(f, t->ms, 8, 15 * np, &ck);
    ok = ok && lce__le_write(f, t->ord, 1, np, &ck);
    ok = ok && lce__le_write(f, t->stage, 1, np, &ck);
    ok = ok && lce__le_write(f, t->imp, 4, np, &ck);
    ok = ok && lce__le_write(f, &ck, 8, 1, NULL);
    if (!ok) { lce__file_abort(&out); return LCE_ERR_IO; }
    return lce__file_commit(&out);
}

LCEDEF lce_result lce_tab_load(lce_table_t **out, const char *path, char *err, size_t errsize)
{
    unsigned char h[LCE__TAB_HDR];
    FILE *f;
    uint32_t u[12];
    double d[5];
    uint64_t s, np, ck, ckf, expect;
    int n[4], i;
    long fsz;
    lce_table_t *t = NULL;
    lce_result r;
    char dummy;
#define LCE__ERR(code, ...) do { if (err && errsize) snprintf(err, errsize, __VA_ARGS__); if (f) fclose(f); if (t) lce_tab_free(t); return code; } while (0)
    if (err && errsize) err[0] = 0;
    if (!out || !path) return LCE_ERR_ARGS;
    *out = NULL;
    f = fopen(path, "rb");
    if (!f) LCE__ERR(LCE_ERR_IO, "%s: cannot open for reading", path);
    if (fread(h, 1, sizeof h, f) != sizeof h) LCE__ERR(LCE_ERR_FORMAT, "%s: truncated header (file shorter than %d bytes)", path, LCE__TAB_HDR);
    if (memcmp(h, lce__tab_magic, 8)) LCE__ERR(LCE_ERR_FORMAT, "%s: not an lce table (bad magic number)", path);
    memcpy(u, h + 8, sizeof u);
    lce__le_swap(u, 4, 12);
    if (u[1] != 0x01020304u) LCE__ERR(LCE_ERR_FORMAT, "%s: written on a machine of other endianness", path);
    if (u[0] != LCE__TAB_VERSION) LCE__ERR(LCE_ERR_FORMAT, "%s: table format version %u, this lce.h reads version %u", path, (unsigned)u[0], LCE__TAB_VERSION);
    memcpy(&ck, h + 120, 8);
    lce__le_swap(&ck, 8, 1);
    if (lce_fnv1a(LCE_FNV1A_INIT, h, 120) != ck) LCE__ERR(LCE_ERR_FORMAT, "%s: header checksum mismatch (corrupt header)", path);
    if (u[2] != LCE__TAB_HDR) LCE__ERR(LCE_ERR_FORMAT, "%s: unexpected header size %u", path, (unsigned)u[2]);
    lce__le_swap(h + 56, 8, 8);                /* the header's doubles and 64-bit integers */
    memcpy(d, h + 56, sizeof d);
    memcpy(&s, h + 96, 8);
    memcpy(&np, h + 104, 8);
    for (i = 0; i < 4; i++) n[i] = (int)u[4 + i];
    if ((uint64_t)n[0] * n[1] * n[2] * n[3] != np) LCE__ERR(LCE_ERR_FORMAT, "%s: grid %d x %d x %d x %d does not match the point count %llu", path, n[0], n[1], n[2], n[3], (unsigned long long)np);
    r = lce__tab_alloc(&t, (int)u[3], n, d[0], d[1], d[2], d[4], s, (int)u[8]);
    if (r != LCE_OK) LCE__ERR(r == LCE_ERR_NOMEM ? r : LCE_ERR_FORMAT, "%s: invalid table parameters (order %u, grid %d x %d x %d x %d, lambda_s %g, alpha %g, l3_max %g)", path, (unsigned)u[3], n[0], n[1], n[2], n[3], d[1], d[2], d[4]);
    t->part_k = (int)u[9]; t->part_n = (int)u[10];
    memcpy(&t->build_seconds, h + 112, 8);
    expect = LCE__TAB_HDR + np * (25 * 8 + 2 + 4) + 8;
    if (fseek(f, 0, SEEK_END) == 0 && (fsz = ftell(f)) >= 0) {
        if ((uint64_t)fsz < expect) LCE__ERR(LCE_ERR_FORMAT, "%s: truncated: %ld bytes, the header's grid needs %llu", path, fsz, (unsigned long long)expect);
        if ((uint64_t)fsz > expect) LCE__ERR(LCE_ERR_FORMAT, "%s: %ld bytes, the header's grid needs %llu (trailing data)", path, fsz, (unsigned long long)expect);
    }
    fseek(f, LCE__TAB_HDR, SEEK_SET);
    lce__le_swap(h + 56, 8, 8);                /* back to the file's bytes for the checksum */
    ckf = lce_fnv1a(LCE_FNV1A_INIT, h, sizeof h);
#define LCE__R(ptr, w, cnt) do { if (!lce__le_read(f, (ptr), (w), (cnt), &ckf)) LCE__ERR(LCE_ERR_FORMAT, "%s: truncated data", path); } while (0)
    LCE__R(t->W, 8, np);
    LCE__R(t->P, 8, 9 * np);
    LCE__R(t->ms, 8, 15 * np);
    LCE__R(t->ord, 1, np);
    LCE__R(t->stage, 1, np);
    LCE__R(t->imp, 4, np);
#undef LCE__R
    if (!lce__le_read(f, &ck, 8, 1, NULL)) LCE__ERR(LCE_ERR_FORMAT, "%s: truncated (no checksum)", path);
    if (fread(&dummy, 1, 1, f) == 1) LCE__ERR(LCE_ERR_FORMAT, "%s: trailing data after the checksum", path);
    if (ck != ckf) LCE__ERR(LCE_ERR_FORMAT, "%s: checksum mismatch (corrupt data)", path);
    for (i = 0; i < (int)np; i++) {
        int q, finite = lce_m3_isfinite(t->P + 9 * (size_t)i) && t->W[i] - t->W[i] == 0.0;
        for (q = 0; q < 15; q++) finite = finite && t->ms[15 * (size_t)i + q] - t->ms[15 * (size_t)i + q] == 0.0;
        if (t->ord[i] > 2 || !finite)
            LCE__ERR(LCE_ERR_FORMAT, "%s: grid point %d: %s", path, i, t->ord[i] > 2 ? "invalid order" : "non-finite energy, stress or microstructure");
    }
    fclose(f);
#undef LCE__ERR
    /* the smooth evaluator fitted to this table, if it sits beside it ("X.lcet" -> "X.lces"):
       it becomes the default interpolation */
    {
        size_t n = strlen(path);
        char *sp = (char *)LCE_MALLOC(n + 6);
        if (sp) {
            memcpy(sp, path, n + 1);
            if (n > 5 && !strcmp(sp + n - 5, ".lcet")) sp[n - 1] = 's'; else strcat(sp, ".lces");
            if (lce_tab_smooth_load(&t->smooth, sp, t, NULL, 0) == LCE_OK) t->cubic = LCE_TAB_SMOOTH;
            else t->smooth = NULL;
            LCE_FREE(sp);
        }
    }
    *out = t;
    return LCE_OK;
}

/* ---- 7.6 smooth (variational) evaluation: a spline of W over smooth invariants -------------------
   WHY. The interpolant over (t, L3, theta, phi) is not a function of F where those coordinates are
   singular (equal stretches, theta = pi/2, F = I): its stress jumps there (1e-3 for steps of
   1e-8), and its stress is interpolated apart from its energy, so it is not dW/dF anywhere
   (median mismatch 6e-5, 95th percentile 5e-2). Here W is one C1 function of F, P its derivative.
   INVARIANTS. With Cb = J^-2/3 F^T F (J = det F) and the unit director n0:
       I1 = tr Cb, T2 = tr Cb^2, I2 = (I1^2 - T2)/2 (= tr Cb^-1 as det Cb = 1), a = Cb n0,
       I4 = n0.a, I5 = a.a,
   polynomials in Cb: no eigen-solve, no singular set. Every transversely isotropic smooth W(Cb)
   is a smooth function of them (Schwarz's theorem; I3 = 1). Coordinates (d = opt.delta = 1e-3):
       u = I1 + I2 - 6 >= 0,  v = I1 - I2,  D = |Cb - I|^2 = T2 - 2 I1 + 3,
       p = I4 - 1,  r = I5 - I4^2 = |(I - n0 n0) Cb n0|^2 >= 0,
       x1 = (u + d)^1/4 - d^1/4 (opt.xmap = 1; 0: ln(1 + u/d)),  x2 = v (u + d)^-3/2,
       x3 = p (D + d)^-1/2,  x4 = r/(D + d).
   (x1..x4) is a diffeomorphic image of (I1, I2, I4, I5). Near I, u ~ 4 J2 and v ~ 8/3 J3 of the
   log strain, so x1 ~ sqrt|strain| resolves small strains, x2 ~ the Lode parameter, x3 ~ the
   cosine of n0 to the stretch axis, x4 ~ the shear coupling of n0; the admissible set is close to
   the box x1 in [0, x1(L3 = l3_max, t = 0)], |x2| <= 0.14, |x3| <= 1, x4 in [0, 1/2] except
   within d of I, where x2..x4 shrink to 0 (so F = I is one point, W is continuous there).
   SPLINE. A tensor-product uniform B-spline f(x) of degree 2 (default: C1, 3^4 coefficients per
   evaluation) or 3 (C2, 4^4) on the box (n[a] intervals, n[a] + degree coefficients per axis);
   beyond the box each 1-D basis continues linearly from its edge value and slope, so f stays C1.
   W(F) = J^2/3 f(x(F)) (degree-2 homogeneous off det F = 1, as the laminate stresses of the
   table: P:F = 2W), and with S = df/dCb (symmetric),
       df/dCb = (f_I1 + I1 f_I2) I + (2 f_T2 - f_I2) Cb + f_I4 n0 n0 + f_I5 (n0 a + a n0),
       P = 2 F S + 2/3 J^2/3 (f - S:Cb) F^-T        (exact: P = dW/dF to round-off).
   lce_law_pk1's bulk wrapper then projects P as for any law.
   FIT. The coefficients minimise, over the table's nodes (the L3 = 1 slice counted once) and
   exactly re-minimised samples (lce_tab_smooth_samples: `extra` at random frames, `extra_angles`
   uniform in the SI angles, which covers the box's edges x3 = +-1, x4 = 0; half of each at small
   strains; `extra_soft` on the soft valley, the ground state Ls stretched across n0, where the
   stripes' plateau lies: random F sample it thinly, and without these the stripe stress is off
   the plateau by 1.4e-2; one CG from the nearest node's microstructure, the full
   multi-start search when that lands above the cubic value),
   sum_i [ (f_i - W_i)^2 + g^2 |dev(P_f,i - P_i)|^2 ] / W_i^2
   + sum_a reg_a |D2_a c|^2: dev the deviatoric projection (the table's P is dW/dF at the
   minimiser), D2_a the second differences of the coefficients along axis a (they fix the
   coefficients no admissible F reaches; reg = 1e-3 biases the energy by ~2e-3 where W curves in
   x1, 1e-5 lets the stress wiggle near the edges; 1e-4 is the default). Solved by CGLS with
   column scaling from the quasi-interpolant start c_j = sum_i B_j(x_i) W_i / sum_i B_j(x_i) (CGLS
   alone is slow on the smooth error components). The shipped fit:
       lce-smooth --seed 7 data/r2_ls2_a0.05.lcet -o data/r2_ls2_a0.05.lces
   48 x 16 x 18 x 12 intervals (252000 coefficients, 2 MB), 80000 + 40000 + 60000 samples, 500
   iterations. At 1000 held-out F (validate_smooth): energy error mean 1.0e-4, max 1.3e-3 (cubic
   route 2.8e-4, 3.6e-3); deviatoric stress error mean 0.36%, max 15% near equal stretches at
   L3 ~ 3.6 (cubic 0.21%, 3.7%); at 2000 held-out soft-valley F: energy 9.4e-6, stress 0.063%
   (cubic 2.2e-4, 0.24%). Known weakness: the plateau's two kinks (lambda ~ 1.02 and ~ 2.9 for the
   stripes of validate_smooth) fall between the knots, and a C1 spline rounds them: the stripe
   stress is within 9.5e-3 of the analytic plateau (cubic route 1.0e-2), 5.7e-3 inside it
   (lambda 1.05-2.8; cubic 2.2e-3); W(Ls) 6.6e-5 above 3/2.
   RANGE. The data cover L3 <= l3_max; beyond it (largest eigenvalue of Cb > l3_max^2, tested by
   I1 > l3_max^2 first, which is necessary) the out-of-range policy applies and is counted.
   COST. ~70 flops and 3 square roots for the invariants, ~300 multiply-adds for the spline
   (value and 4 partials), ~60 for the stress; no eigen-solve, no allocation, branches only on
   the degree and the range. Inside the bulk wrapper (lce_law_pk1 with bulk > 0) it runs in one
   pass on the invariants of J^-2/3 C (lce__tsm_wrapped): one cube root in all. Per-evaluation
   costs against the other routes: make bench (191 ns, 2.4-2.7x the generic NH-spont call). ---------------------------------------------------------------------------------------- */

#if defined(__GNUC__) || defined(__clang__)
#define LCE__TSM_INLINE static __inline__ __attribute__((always_inline))
#else
#define LCE__TSM_INLINE static
#endif
#define LCE__TSM_MAXVIEW 16
typedef struct lce__tsm_view {
    const lce_tab_smooth_t *s;
    const lce_table_t *t;
    double n0[3], mu_scale;
} lce__tsm_view;

struct lce_tab_smooth {
    int order, n[4], N[4];     /* intervals, coefficients per axis (n + degree) */
    int deg, K, xmap;          /* degree, stencil width deg + 1, x1 map */
    double mu, ls, alpha, l3max, delta, d4;  /* d4 = delta^1/4 */
    double lo[4], hi[4], h[4], ih[4];
    double *c;                 /* N0 N1 N2 N3, axis 0 fastest */
    int oor;
    const lce_table_t *oor_table;
    long *oor_count;
    lce__tsm_view views[LCE__TSM_MAXVIEW];
    int nviews;
};

LCEDEF lce_tab_smooth_options_t lce_tab_smooth_options_default(void)
{
    lce_tab_smooth_options_t o;
    memset(&o, 0, sizeof o);
    o.n[0] = 48; o.n[1] = 16; o.n[2] = 18; o.n[3] = 12;
    o.delta = 1e-3;
    o.degree = 2;
    o.xmap = 1;
    o.grad_weight = 0.5;
    o.reg = 1e-4;
    o.reg1 = -1;
    o.max_iter = 500;
    o.extra = 80000;
    o.extra_angles = 40000;
    o.extra_soft = 60000;
    o.extra_l3 = 0;
    o.seed = 1;
    return o;
}

/* ---- coordinates ---- */
typedef struct lce__tsm_inv {
    double J23, Cb[9], a[3], I1, I4, u, v, D;
    double iu, iu15, iD, iD05;  /* 1/(u+d), (u+d)^-3/2, 1/(D+d), (D+d)^-1/2 */
    double dx0;                 /* dx1/du */
    double x[4];
} lce__tsm_inv;

LCE__TSM_INLINE void lce__tsm_invariants(double delta, double d4, int xmap, const double n0[3], const double F[9],
                                         double J, lce__tsm_inv *q)
{
    double C[9], d, k, T2, I2, I5, sq, sD;
    int i;
    /* C = F^T F (symmetric: 6 products of columns) */
    C[0] = F[0] * F[0] + F[3] * F[3] + F[6] * F[6];
    C[4] = F[1] * F[1] + F[4] * F[4] + F[7] * F[7];
    C[8] = F[2] * F[2] + F[5] * F[5] + F[8] * F[8];
    C[1] = C[3] = F[0] * F[1] + F[3] * F[4] + F[6] * F[7];
    C[2] = C[6] = F[0] * F[2] + F[3] * F[5] + F[6] * F[8];
    C[5] = C[7] = F[1] * F[2] + F[4] * F[5] + F[7] * F[8];
    d = J - 1;
    /* J^2/3: the series to d^3 when |d| < 1e-6 (error ~d^4 < 1e-24: the wrapper hands over
       isochoric F), else cbrt */
    q->J23 = fabs(d) < 1e-6 ? 1 + d * (2.0 / 3.0 + d * (-1.0 / 9.0 + d * (4.0 / 81.0))) : cbrt(J * J);
    k = 1.0 / q->J23;
    for (i = 0; i < 9; i++) q->Cb[i] = k * C[i];
    q->I1 = q->Cb[0] + q->Cb[4] + q->Cb[8];
    T2 = q->Cb[0] * q->Cb[0] + q->Cb[4] * q->Cb[4] + q->Cb[8] * q->Cb[8] +
         2 * (q->Cb[1] * q->Cb[1] + q->Cb[2] * q->Cb[2] + q->Cb[5] * q->Cb[5]);
    I2 = 0.5 * (q->I1 * q->I1 - T2);
    lce_m3_mv(q->a, q->Cb, n0);
    q->I4 = lce_v3_dot(n0, q->a);
    I5 = lce_v3_dot(q->a, q->a);
    q->u = q->I1 + I2 - 6;
    q->v = q->I1 - I2;
    q->D = T2 - 2 * q->I1 + 3;
    if (q->u < 0) q->u = 0; /* round-off near I */
    if (q->D < 0) q->D = 0;
    sq = sqrt(q->u + delta);
    q->iu15 = 1.0 / ((q->u + delta) * sq);
    q->iu = q->iu15 * sq;
    sD = sqrt(q->D + delta);
    q->iD05 = 1.0 / sD;
    q->iD = q->iD05 * q->iD05;
    if (xmap) { double r4 = sqrt(sq); q->x[0] = r4 - d4; q->dx0 = 0.25 * r4 * q->iu; }
    else { q->x[0] = log1p(q->u / delta); q->dx0 = q->iu; }
    q->x[1] = q->v * q->iu15;
    q->x[2] = (q->I4 - 1) * q->iD05;
    q->x[3] = (I5 - q->I4 * q->I4) * q->iD;
}

/* df/dCb (symmetric S) from the partials g[4] = df/dx */
LCE__TSM_INLINE void lce__tsm_dCb(const lce__tsm_inv *q, const double n0[3], const double g[4], double S[9])
{
    double gu = g[0] * q->dx0 - 1.5 * g[1] * q->x[1] * q->iu, gv = g[1] * q->iu15;
    double gD = -0.5 * g[2] * q->x[2] * q->iD - g[3] * q->x[3] * q->iD;
    double gp = g[2] * q->iD05, gr = g[3] * q->iD;
    double gI1 = gu + gv - 2 * gD, gI2 = gu - gv, gT2 = gD, gI4 = gp - 2 * q->I4 * gr, gI5 = gr;
    double cI = gI1 + gI2 * q->I1, cC = 2 * gT2 - gI2;
    int i, j;
    for (i = 0; i < 3; i++)
        for (j = 0; j < 3; j++)
            S[3 * i + j] = cC * q->Cb[3 * i + j] + gI4 * n0[i] * n0[j] + gI5 * (n0[i] * q->a[j] + q->a[i] * n0[j]);
    S[0] += cI; S[4] += cI; S[8] += cI;
}

/* P = 2 F S + 2/3 J^2/3 (f - S:Cb) F^-T */
LCE__TSM_INLINE void lce__tsm_pk1(const double F[9], const lce__tsm_inv *q, const double S[9], double f, double P[9])
{
    double cof[9], J, sc = 0, c;
    int i;
    for (i = 0; i < 9; i++) sc += S[i] * q->Cb[i];
    lce_m3_mul(P, F, S);
    lce_m3_cof(cof, F);
    J = F[0] * cof[0] + F[1] * cof[1] + F[2] * cof[2];
    c = (2.0 / 3.0) * q->J23 * (f - sc) / J;
    for (i = 0; i < 9; i++) P[i] = 2 * P[i] + c * cof[i];
}

/* 1-D B-spline stencil on axis a (degree 2 or 3): first coefficient index, value and derivative
   weights (derivative per unit of x), linear continuation outside [lo, hi]. Unused entries 0. */
static int lce__tsm_stencil(const lce_tab_smooth_t *s, int a, double x, double w[4], double dw[4])
{
    double sx = (x - s->lo[a]) * s->ih[a], sc = sx, e, u, u2, u3, m, ih = s->ih[a];
    int i, n = s->n[a];
    if (sc < 0) sc = 0;
    if (sc > n) sc = n;
    i = (int)sc;
    if (i > n - 1) i = n - 1;
    u = sc - i; e = sx - sc;
    u2 = u * u; m = 1 - u;
    if (s->deg == 2) {
        dw[0] = -m; dw[1] = 1 - 2 * u; dw[2] = u; dw[3] = 0;
        w[0] = 0.5 * m * m + dw[0] * e;
        w[1] = 0.5 + u - u2 + dw[1] * e;
        w[2] = 0.5 * u2 + dw[2] * e;
        w[3] = 0;
    } else {
        u3 = u2 * u;
        dw[0] = -0.5 * m * m;
        dw[1] = 1.5 * u2 - 2 * u;
        dw[2] = -1.5 * u2 + u + 0.5;
        dw[3] = 0.5 * u2;
        w[0] = m * m * m / 6 + dw[0] * e;
        w[1] = (3 * u3 - 6 * u2 + 4) / 6 + dw[1] * e;
        w[2] = (-3 * u3 + 3 * u2 + 3 * u + 1) / 6 + dw[2] * e;
        w[3] = u3 / 6 + dw[3] * e;
    }
    dw[0] *= ih; dw[1] *= ih; dw[2] *= ih; dw[3] *= ih;
    return i;
}

/* quadratic stencil (branch-free clamp; the same weights as lce__tsm_stencil for degree 2) */
LCE__TSM_INLINE int lce__tsm_st2(const lce_tab_smooth_t *s, int a, double x, double w[4], double dw[4])
{
    double sx = (x - s->lo[a]) * s->ih[a], n = (double)s->n[a], sc, u, e, m, ih = s->ih[a];
    int i;
    sc = sx < 0 ? 0 : sx;
    sc = sc > n ? n : sc;
    i = (int)sc;
    i -= i == s->n[a];
    u = sc - i; e = sx - sc; m = 1 - u;
    dw[0] = -m; dw[1] = 1 - 2 * u; dw[2] = u;
    w[0] = 0.5 * m * m + dw[0] * e;
    w[1] = 0.5 + u - u * u + dw[1] * e;
    w[2] = 0.5 * u * u + dw[2] * e;
    dw[0] *= ih; dw[1] *= ih; dw[2] *= ih;
    return i;
}

/* quadratic: f and its 4 partials, 3^4 coefficients, contracted axis by axis */
LCE__TSM_INLINE double lce__tsm_spline2(const lce_tab_smooth_t *s, double w[4][4], double dw[4][4],
                               const double *c, double g[4])
{
    const long s1 = s->N[0], s2 = s1 * s->N[1], s3 = s2 * s->N[2];
    double V = 0, G0 = 0, G1 = 0, G2 = 0, G3 = 0;
    int j1, j2, j3;
    for (j3 = 0; j3 < 3; j3++) {
        double S = 0, S0 = 0, S1 = 0, S2 = 0;
        for (j2 = 0; j2 < 3; j2++) {
            double R = 0, R0 = 0, R1 = 0;
            const double *row = c + j2 * s2 + j3 * s3;
            for (j1 = 0; j1 < 3; j1++, row += s1) {
                double r = w[0][0] * row[0] + w[0][1] * row[1] + w[0][2] * row[2];
                double dr = dw[0][0] * row[0] + dw[0][1] * row[1] + dw[0][2] * row[2];
                R += w[1][j1] * r; R0 += w[1][j1] * dr; R1 += dw[1][j1] * r;
            }
            S += w[2][j2] * R; S0 += w[2][j2] * R0; S1 += w[2][j2] * R1; S2 += dw[2][j2] * R;
        }
        V += w[3][j3] * S; G0 += w[3][j3] * S0; G1 += w[3][j3] * S1; G2 += w[3][j3] * S2; G3 += dw[3][j3] * S;
    }
    g[0] = G0; g[1] = G1; g[2] = G2; g[3] = G3;
    return V;
}

/* f and its 4 partials at x */
static double lce__tsm_spline(const lce_tab_smooth_t *s, const double x[4], double g[4])
{
    double w[4][4], dw[4][4], V = 0, G0 = 0, G1 = 0, G2 = 0, G3 = 0;
    int i[4], a, j1, j2, j3;
    const double *c = s->c;
    if (s->deg == 2) {
        i[0] = lce__tsm_st2(s, 0, x[0], w[0], dw[0]);
        i[1] = lce__tsm_st2(s, 1, x[1], w[1], dw[1]);
        i[2] = lce__tsm_st2(s, 2, x[2], w[2], dw[2]);
        i[3] = lce__tsm_st2(s, 3, x[3], w[3], dw[3]);
        c += i[0] + (long)s->N[0] * (i[1] + (long)s->N[1] * (i[2] + (long)s->N[2] * i[3]));
        return lce__tsm_spline2(s, w, dw, c, g);
    }
    for (a = 0; a < 4; a++) i[a] = lce__tsm_stencil(s, a, x[a], w[a], dw[a]);
    c += i[0] + (long)s->N[0] * (i[1] + (long)s->N[1] * (i[2] + (long)s->N[2] * i[3]));
    for (j3 = 0; j3 < 4; j3++) {
        double S = 0, S0 = 0, S1 = 0, S2 = 0;
        for (j2 = 0; j2 < 4; j2++) {
            double R = 0, R0 = 0, R1 = 0;
            for (j1 = 0; j1 < 4; j1++) {
                const double *row = c + (long)s->N[0] * (j1 + (long)s->N[1] * (j2 + (long)s->N[2] * j3));
                double r = w[0][0] * row[0] + w[0][1] * row[1] + w[0][2] * row[2] + w[0][3] * row[3];
                double dr = dw[0][0] * row[0] + dw[0][1] * row[1] + dw[0][2] * row[2] + dw[0][3] * row[3];
                R += w[1][j1] * r; R0 += w[1][j1] * dr; R1 += dw[1][j1] * r;
            }
            S += w[2][j2] * R; S0 += w[2][j2] * R0; S1 += w[2][j2] * R1; S2 += dw[2][j2] * R;
        }
        V += w[3][j3] * S; G0 += w[3][j3] * S0; G1 += w[3][j3] * S1; G2 += w[3][j3] * S2; G3 += dw[3][j3] * S;
    }
    g[0] = G0; g[1] = G1; g[2] = G2; g[3] = G3;
    return V;
}

LCEDEF void lce_tab_smooth_coords(const lce_tab_smooth_t *s, const double n0[3], const double F[9],
                                  double x[4], double dxdF[36])
{
    lce__tsm_inv q;
    double x0[3] = {1, 0, 0};
    int m;
    lce__tsm_invariants(s ? s->delta : 1e-3, s ? s->d4 : sqrt(sqrt(1e-3)), s ? s->xmap : 1, n0 ? n0 : x0, F,
                        lce_m3_det(F), &q);
    memcpy(x, q.x, sizeof q.x);
    if (dxdF)
        for (m = 0; m < 4; m++) {
            double g[4] = {0, 0, 0, 0}, S[9];
            g[m] = 1;
            lce__tsm_dCb(&q, n0 ? n0 : x0, g, S);
            lce__tsm_pk1(F, &q, S, 0.0, dxdF + 9 * m);
            /* f = 0 with the homogeneous factor: dx/dF = J^-2/3 (that) */
            {
                int k;
                for (k = 0; k < 9; k++) dxdF[9 * m + k] /= q.J23;
            }
        }
}

static void lce__tsm_count_oor(const lce_tab_smooth_t *s)
{
    lce__count_add(s->oor_count);
}

/* largest eigenvalue of the isochoric Cb exceeds l3max^2? (I1 > l3max^2 is necessary) */
static int lce__tsm_out(const lce_tab_smooth_t *s, const lce__tsm_inv *q)
{
    double L2 = s->l3max * s->l3max, w[3], V[9];
    if (q->I1 <= L2 * (1 + 1e-12)) return 0;
    lce_eig3_sym_fast(q->Cb, w, V, NULL);
    return w[2] > L2 * (1 + 1e-12);
}

LCEDEF lce_result lce_tab_smooth_eval(const lce_tab_smooth_t *s, const double n0[3], const double F[9],
                                      double *W, double P[9])
{
    static const double x0[3] = {1, 0, 0};
    const double *n = n0 ? n0 : x0;
    lce__tsm_inv q;
    double f, g[4], S[9], J;
    if (!s || !F) return LCE_ERR_ARGS;
    J = lce_m3_det(F);
    if (!(J > 0 && J < HUGE_VAL)) return J <= 0 ? LCE_ERR_INVERTED : LCE_ERR_NAN;
    lce__tsm_invariants(s->delta, s->d4, s->xmap, n, F, J, &q);
    if (lce__tsm_out(s, &q)) {
        lce__tsm_count_oor(s);
        if (s->oor == LCE_TAB_OOR_EXACT && s->oor_table)
            return lce_tab_exact(s->oor_table, n0, F, NULL, W, P, NULL, NULL);
        if (s->oor == LCE_TAB_OOR_NI) {
            double w = lce_ni_eval(s->mu, s->ls, s->alpha, n, F, P, NULL);
            if (W) *W = w;
            return LCE_OK;
        }
    }
    f = lce__tsm_spline(s, q.x, g);
    if (W) *W = q.J23 * f;
    if (P) {
        lce__tsm_dCb(&q, n, g, S);
        lce__tsm_pk1(F, &q, S, f, P);
    }
    return LCE_OK;
}

LCEDEF void lce_tab_smooth_set_oor(lce_tab_smooth_t *s, int policy, const lce_table_t *t)
{
    if (!s || policy < 0 || policy > 2) return;
    s->oor = policy;
    s->oor_table = t;
}
LCEDEF long lce_tab_smooth_out_of_range(const lce_tab_smooth_t *s)
{
    long v;
    if (!s) return 0;
    v = lce__count_read(s->oor_count);
    return v;
}
LCEDEF void lce_tab_smooth_reset_out_of_range(const lce_tab_smooth_t *s)
{
    if (!s) return;
    lce__count_reset(s->oor_count);
}

static lce_result lce__tsm_alloc(lce_tab_smooth_t **out, const int n[4], int deg)
{
    lce_tab_smooth_t *s;
    long nc;
    int a;
    for (a = 0; a < 4; a++) if (n[a] < 1 || n[a] > 4096) return LCE_ERR_ARGS;
    if (deg != 2 && deg != 3) return LCE_ERR_ARGS;
    s = (lce_tab_smooth_t *)LCE_MALLOC(sizeof *s);
    if (!s) return LCE_ERR_NOMEM;
    memset(s, 0, sizeof *s);
    s->deg = deg; s->K = deg + 1;
    for (a = 0; a < 4; a++) { s->n[a] = n[a]; s->N[a] = n[a] + deg; }
    nc = (long)s->N[0] * s->N[1] * s->N[2] * s->N[3];
    s->c = (double *)LCE_MALLOC(sizeof(double) * (size_t)nc);
    s->oor_count = (long *)LCE_MALLOC(sizeof(long));
    if (!s->c || !s->oor_count) { LCE_FREE(s->c); LCE_FREE(s->oor_count); LCE_FREE(s); return LCE_ERR_NOMEM; }
    memset(s->c, 0, sizeof(double) * (size_t)nc);
    *s->oor_count = 0;
    s->oor = LCE_TAB_OOR_CLAMP;
    *out = s;
    return LCE_OK;
}

LCEDEF void lce_tab_smooth_free(lce_tab_smooth_t *s)
{
    if (!s) return;
    LCE_FREE(s->c);
    LCE_FREE(s->oor_count);
    LCE_FREE(s);
}

/* box of the coordinates: x1 over [0, x1(u of the table's largest stretch at t = 0)],
   x2, x3, x4 over the bounds of the admissible set (|x2| <= 0.14 near I, |x3| <= 1, 0 <= x4 <= 1/2) */
static void lce__tsm_box(lce_tab_smooth_t *s)
{
    double L = s->l3max, c3 = L * L, c1 = 1.0 / (c3 * c3);
    double I1 = c1 + 2 * c3, I2 = 1 / c1 + 2 / c3;
    double um = I1 + I2 - 6;
    int a;
    s->d4 = sqrt(sqrt(s->delta));
    s->lo[0] = 0; s->hi[0] = s->xmap ? sqrt(sqrt(um + s->delta)) - sqrt(sqrt(s->delta)) : log1p(um / s->delta);
    s->lo[1] = -0.14; s->hi[1] = 0.14;
    s->lo[2] = -1; s->hi[2] = 1;
    s->lo[3] = 0; s->hi[3] = 0.5;
    for (a = 0; a < 4; a++) { s->h[a] = (s->hi[a] - s->lo[a]) / s->n[a]; s->ih[a] = 1.0 / s->h[a]; }
}

/* ---- the fit ---- */
typedef struct lce__tsm_sample {
    int i[4];
    double w[4][4], dw[4][4];
    double wv;          /* weight of the energy row (1/W) */
    double Wt;          /* target energy */
    double dx[36];      /* dx/dF (deviatoric) */
    double Pt[9];       /* target deviatoric stress */
} lce__tsm_sample;

typedef struct lce__tsm_fit {
    const lce_tab_smooth_t *s;
    lce__tsm_sample *sm;
    long ns, nc;
    double g, reg[4];   /* stress weight, regulariser per axis */
    const double *dsc;  /* column scaling */
    double *buf;        /* LCE__TSM_CHUNKS x nc: per-chunk sums of the adjoint */
} lce__tsm_fit;
#define LCE__TSM_CHUNKS 4 /* fixed: the fit does not depend on the thread count */

static long lce__tsm_base(const lce_tab_smooth_t *s, const int i[4], int j0, int j1, int j2, int j3)
{
    return (i[0] + j0) + (long)s->N[0] * ((i[1] + j1) + (long)s->N[1] * ((i[2] + j2) + (long)s->N[2] * (i[3] + j3)));
}

/* rows: per sample 1 energy row + 9 stress rows; then 4 nc regulariser rows (second differences,
   zero rows at the ends). y = A D x */
static void lce__tsm_apply(const lce__tsm_fit *F, const double *x, double *y)
{
    const lce_tab_smooth_t *s = F->s;
    const int K = s->K;
    long k, j;
    int a;
#ifdef _OPENMP
#pragma omp parallel for schedule(static)
#endif
    for (k = 0; k < F->ns; k++) {
        const lce__tsm_sample *p = &F->sm[k];
        double V = 0, G[4] = {0, 0, 0, 0};
        int j0, j1, j2, j3, c;
        for (j3 = 0; j3 < K; j3++)
            for (j2 = 0; j2 < K; j2++)
                for (j1 = 0; j1 < K; j1++)
                    for (j0 = 0; j0 < K; j0++) {
                        long id = lce__tsm_base(s, p->i, j0, j1, j2, j3);
                        double cx = x[id] * F->dsc[id];
                        double w01 = p->w[0][j0] * p->w[1][j1], w23 = p->w[2][j2] * p->w[3][j3];
                        V += w01 * w23 * cx;
                        G[0] += p->dw[0][j0] * p->w[1][j1] * w23 * cx;
                        G[1] += p->w[0][j0] * p->dw[1][j1] * w23 * cx;
                        G[2] += w01 * p->dw[2][j2] * p->w[3][j3] * cx;
                        G[3] += w01 * p->w[2][j2] * p->dw[3][j3] * cx;
                    }
        y[10 * k] = p->wv * V;
        for (c = 0; c < 9; c++)
            y[10 * k + 1 + c] = F->g * p->wv * (G[0] * p->dx[c] + G[1] * p->dx[9 + c] + G[2] * p->dx[18 + c] + G[3] * p->dx[27 + c]);
    }
    {
        double *yr = y + 10 * F->ns;
        long st[4];
        st[0] = 1; st[1] = s->N[0]; st[2] = st[1] * s->N[1]; st[3] = st[2] * s->N[2];
        for (a = 0; a < 4; a++) {
            double sr = sqrt(F->reg[a]);
            for (j = 0; j < F->nc; j++) {
                long ia = (j / st[a]) % s->N[a];
                yr[a * F->nc + j] = (ia == 0 || ia == s->N[a] - 1) ? 0.0 :
                    sr * (x[j - st[a]] * F->dsc[j - st[a]] - 2 * x[j] * F->dsc[j] + x[j + st[a]] * F->dsc[j + st[a]]);
            }
        }
    }
}

/* x = D A^T y (samples in LCE__TSM_CHUNKS fixed chunks, summed in a fixed order) */
static void lce__tsm_adjoint(const lce__tsm_fit *F, const double *y, double *x)
{
    const lce_tab_smooth_t *s = F->s;
    const int K = s->K;
    long j;
    int a, ch;
#ifdef _OPENMP
#pragma omp parallel for schedule(static, 1)
#endif
    for (ch = 0; ch < LCE__TSM_CHUNKS; ch++) {
        double *xb = F->buf + (long)ch * F->nc;
        long k, k0 = F->ns * ch / LCE__TSM_CHUNKS, k1 = F->ns * (ch + 1) / LCE__TSM_CHUNKS;
        memset(xb, 0, sizeof(double) * (size_t)F->nc);
        for (k = k0; k < k1; k++) {
            const lce__tsm_sample *p = &F->sm[k];
            double rv = p->wv * y[10 * k], q[4];
            int j0, j1, j2, j3, m, c;
            for (m = 0; m < 4; m++) {
                q[m] = 0;
                for (c = 0; c < 9; c++) q[m] += p->dx[9 * m + c] * y[10 * k + 1 + c];
                q[m] *= F->g * p->wv;
            }
            for (j3 = 0; j3 < K; j3++)
                for (j2 = 0; j2 < K; j2++)
                    for (j1 = 0; j1 < K; j1++)
                        for (j0 = 0; j0 < K; j0++) {
                            long id = lce__tsm_base(s, p->i, j0, j1, j2, j3);
                            double w01 = p->w[0][j0] * p->w[1][j1], w23 = p->w[2][j2] * p->w[3][j3];
                            xb[id] += rv * w01 * w23 + q[0] * p->dw[0][j0] * p->w[1][j1] * w23 +
                                      q[1] * p->w[0][j0] * p->dw[1][j1] * w23 + q[2] * w01 * p->dw[2][j2] * p->w[3][j3] +
                                      q[3] * w01 * p->w[2][j2] * p->dw[3][j3];
                        }
        }
    }
    for (j = 0; j < F->nc; j++) {
        double v = 0;
        for (ch = 0; ch < LCE__TSM_CHUNKS; ch++) v += F->buf[(long)ch * F->nc + j];
        x[j] = v;
    }
    {
        const double *yr = y + 10 * F->ns;
        long st[4];
        st[0] = 1; st[1] = s->N[0]; st[2] = st[1] * s->N[1]; st[3] = st[2] * s->N[2];
        for (a = 0; a < 4; a++)
            for (j = 0; j < F->nc; j++) {
                long ia = (j / st[a]) % s->N[a];
                double v;
                if (ia == 0 || ia == s->N[a] - 1) continue;
                v = sqrt(F->reg[a]) * yr[a * F->nc + j];
                x[j - st[a]] += v; x[j] -= 2 * v; x[j + st[a]] += v;
            }
    }
    for (j = 0; j < F->nc; j++) x[j] *= F->dsc[j];
}

static lce_result lce__tsm_add_sample(lce__tsm_fit *Fi, const double n0[3], const double F[9], double W,
                                      const double P[9])
{
    const lce_tab_smooth_t *s = Fi->s;
    lce__tsm_sample *p = &Fi->sm[Fi->ns];
    double x[4], cof[9], pf = 0, J;
    int a, c;
    lce_tab_smooth_coords(s, n0, F, x, p->dx);
    for (a = 0; a < 4; a++) p->i[a] = lce__tsm_stencil(s, a, x[a], p->w[a], p->dw[a]);
    p->Wt = W;
    p->wv = 1.0 / (fabs(W) > 1e-3 ? fabs(W) : 1e-3);
    lce_m3_cof(cof, F);
    J = lce_m3_det(F);
    for (c = 0; c < 9; c++) pf += P[c] * F[c];
    for (c = 0; c < 9; c++) p->Pt[c] = P[c] - pf / 3 * cof[c] / J;
    Fi->ns++;
    return LCE_OK;
}

/* a sample of the soft valley (kind 2 of lce_tab_smooth_samples), n0 = x: the stripe domains'
   deformations of the ground state Ls, whose relaxed energy has a plateau with a kink at each end
   (lambda ~ 1.02 and ~ ls^3/2 for stretches perpendicular to n0): a spline fitted to random F
   alone wiggles along it by 5-10 % of the plateau stress, the kinks lie between its knots */
static void lce__tsm_soft_F(double F[9], lce_rng_t *r, double ls, long k)
{
    double x[3] = {1, 0, 0}, e1[3], e2[3], d[3], *b[3], D[9], Ls[9], T[9], G[9], T2[9], R[9], lam, l, psi,
           pe = 1.5 * log(ls), z = lce_rng_uniform(r), s;
    int a, i, j;
    lam = (k % 3 == 0) ? 1 + 0.12 * z : (k % 3 == 1) ? 1 + (1.15 * exp(pe) - 1) * z : exp(pe) * (0.88 + 0.24 * z);
    l = exp(-0.5 * log(lam) + 0.2 * (2 * lce_rng_uniform(r) - 1));
    psi = LCE__PI * lce_rng_uniform(r);
    e1[0] = 0; e1[1] = cos(psi); e1[2] = sin(psi);
    e2[0] = 0; e2[1] = -sin(psi); e2[2] = cos(psi);
    d[0] = lam; d[1] = l; d[2] = 1 / (lam * l);
    b[0] = e1; b[1] = e2; b[2] = x;
    memset(D, 0, sizeof D);
    for (a = 0; a < 3; a++)
        for (i = 0; i < 3; i++)
            for (j = 0; j < 3; j++) D[3 * i + j] += d[a] * b[a][i] * b[a][j];
    lce_m3_spont(Ls, x, ls);
    lce_m3_mul(T, D, Ls);
    for (i = 0; i < 9; i++) G[i] = (i % 4 == 0) + ((k & 2) ? 0.0 : 0.02 * lce_rng_normal(r));
    lce_m3_mul(T2, G, T);
    s = 1 / cbrt(lce_m3_det(T2)); /* |G| << 1: det > 0 */
    for (i = 0; i < 9; i++) T2[i] *= s;
    lce_m3_rot_random(R, r);
    lce_m3_mul(F, R, T2);
}

/* random isochoric F: even k: L3 uniform in [1, l3max]; odd k: L3 - 1 log-uniform in
   [1e-4 (l3max - 1), l3max - 1] (small strains); t uniform, random frames; kind 2: the soft valley */
static void lce__tsm_random_F(double F[9], lce_rng_t *r, double l3max, double ls, long k, int kind)
{
    double R1[9], R2[9], D[9] = {0, 0, 0, 0, 0, 0, 0, 0, 0}, T[9], L3, L1, z;
    if (kind == 2) { lce__tsm_soft_F(F, r, ls, k); return; }
    z = lce_rng_uniform(r);
    L3 = (k & 1) ? 1 + (l3max - 1) * exp(log(1e-4) * z) : 1 + (l3max - 1) * z;
    L1 = lce_inv_l1_from_t(lce_rng_uniform(r), L3);
    if (kind == 1) {
        double th = 0.5 * LCE__PI * lce_rng_uniform(r), ph = 0.5 * LCE__PI * lce_rng_uniform(r);
        lce_inv_test_deformation(T, L1, L3, th, ph);
        lce_m3_rot_random(R1, r);
        lce_m3_mul(F, R1, T);
        return;
    }
    D[0] = L1; D[4] = 1 / (L1 * L3); D[8] = L3;
    lce_m3_rot_random(R1, r);
    lce_m3_rot_random(R2, r);
    lce_m3_mul(T, R1, D);
    lce_m3_mul(F, T, R2);
}

/* exact W, P at F: one CG from the nearest node's microstructure; if that lands above the
   cubic table value by more than 3e-4 W (another branch), or always (full: the soft valley, where
   the seeded CG misses the minimum in 2.7 % of the samples, half of them below that test), the
   seedless multi-start search too; the lower wins */
static lce_result lce__tsm_exact(const lce_table_t *t, const double F[9], int full, double *W, double P[9])
{
    lce_tab_micro_t mi;
    double Wc, W2, P2[9];
    /* the cubic interpolation, whatever the table's mode: a fit beside the table must not decide
       which samples get the full search (the samples would depend on the previous fit) */
    lce_result r = lce__tab_eval_grid(t, LCE_TAB_CUBIC, NULL, F, &Wc, NULL, &mi);
    if (r != LCE_OK) return r;
    r = lce_tab_exact(t, NULL, F, mi.l, W, P, NULL, NULL);
    if (r != LCE_OK || full || *W > Wc + 3e-4 * fabs(Wc)) {
        lce_result r2 = lce_tab_exact(t, NULL, F, NULL, &W2, P2, NULL, NULL);
        if (r2 == LCE_OK && (r != LCE_OK || W2 < *W)) { *W = W2; memcpy(P, P2, sizeof P2); r = LCE_OK; }
    }
    return r;
}

LCEDEF lce_result lce_tab_smooth_samples(double *out, long n, const lce_table_t *t, uint64_t seed,
                                         double l3max, int kind, int threads)
{
    long e;
    lce_tab_info_t in;
    if (!out || !t || n < 0 || !(l3max > 1) || kind < 0 || kind > 2) return LCE_ERR_ARGS;
    lce_tab_get_info(t, &in);
#ifdef _OPENMP
    if (threads > 0) omp_set_num_threads(threads);
#pragma omp parallel for schedule(dynamic, 4)
#else
    (void)threads;
#endif
    for (e = 0; e < n; e++) {
        lce_rng_t rr;
        double *q = out + 19 * e;
        lce_rng_split(&rr, seed, (uint64_t)e);
        lce__tsm_random_F(q, &rr, l3max, in.lambda_s, e, kind);
        if (kind == 2) { /* the soft valley's stretches are set by ls: keep L3 <= l3max */
            double C[9], w[3], V[9];
            lce_m3_mul_tn(C, q, q);
            if (lce_eig3_sym_fast(C, w, V, NULL) != LCE_OK || sqrt(fmax(w[0], fmax(w[1], w[2]))) > l3max) { q[9] = HUGE_VAL; continue; }
        }
        if (lce__tsm_exact(t, q, kind == 2, q + 9, q + 10) != LCE_OK) q[9] = HUGE_VAL;
    }
    return LCE_OK;
}

/* the fit's data: the table's nodes (the L3 = 1 slice, all the identity, once), then the given
   or freshly generated exact samples (those that failed are HUGE_VAL and skipped) */
static lce_result lce__tsm_collect(lce__tsm_fit *Fi, const lce_table_t *t, const lce_tab_info_t *in,
                                   lce_tab_smooth_options_t *o)
{
    double x0n[3] = {1, 0, 0};
    long i;
    Fi->sm = (lce__tsm_sample *)LCE_MALLOC(sizeof(lce__tsm_sample) *
                                           (size_t)(in->points + (o->samples ? o->nsamples : (long)o->extra + o->extra_angles + o->extra_soft)));
    if (!Fi->sm) return LCE_ERR_NOMEM;
    /* table nodes; the L3 = 1 slice (all the identity) once */
    for (i = 0; i < in->points; i++) {
        lce_tab_point_t pt;
        double v[4], Lt[9];
        lce_tab_point_coords(t, i, v, Lt);
        if ((i / in->n[0]) % in->n[1] == 0 && i != 0) continue;
        lce_tab_get_point(t, i, &pt);
        lce__tsm_add_sample(Fi, x0n, Lt, pt.W, pt.P);
    }
    /* extra exact samples near I */
    if (!(o->extra_l3 > 1)) o->extra_l3 = in->l3_max;
    if (o->samples) {
        long e;
        for (e = 0; e < o->nsamples; e++)
            if (o->samples[19 * e + 9] < HUGE_VAL) lce__tsm_add_sample(Fi, x0n, o->samples + 19 * e, o->samples[19 * e + 9], o->samples + 19 * e + 10);
    } else if ((long)o->extra + o->extra_angles + o->extra_soft > 0) {
        long ne = (long)o->extra + o->extra_angles + o->extra_soft, e;
        double *eF = (double *)LCE_MALLOC(sizeof(double) * 19 * (size_t)ne);
        if (!eF) { LCE_FREE(Fi->sm); Fi->sm = NULL; return LCE_ERR_NOMEM; }
        lce_tab_smooth_samples(eF, o->extra, t, o->seed, o->extra_l3, 0, o->threads);
        lce_tab_smooth_samples(eF + 19 * (long)o->extra, o->extra_angles, t, o->seed + 1, o->extra_l3, 1, o->threads);
        lce_tab_smooth_samples(eF + 19 * ((long)o->extra + o->extra_angles), o->extra_soft, t, o->seed + 2, o->extra_l3, 2,
                               o->threads);
        for (e = 0; e < ne; e++)
            if (eF[19 * e + 9] < HUGE_VAL) lce__tsm_add_sample(Fi, x0n, eF + 19 * e, eF[19 * e + 9], eF + 19 * e + 10);
        LCE_FREE(eF);
    }
    return LCE_OK;
}

/* the column scaling dg_j = 1 / |A e_j|: |A e_j|^2 is the diagonal of A^T A, summed over the
   samples' value and gradient rows, plus the regulariser's (6 (reg1 + 3 reg) / 4) */
static void lce__tsm_colscale(lce__tsm_fit *Fi, double *dg)
{
    const lce_tab_smooth_t *s = Fi->s;
    int K = s->K;
    long k;
    memset(dg, 0, sizeof(double) * (size_t)Fi->nc);
    for (k = 0; k < Fi->ns; k++) {
        const lce__tsm_sample *p = &Fi->sm[k];
        int j0, j1, j2, j3, c;
        for (j3 = 0; j3 < K; j3++)
            for (j2 = 0; j2 < K; j2++)
                for (j1 = 0; j1 < K; j1++)
                    for (j0 = 0; j0 < K; j0++) {
                        long id = lce__tsm_base(s, p->i, j0, j1, j2, j3);
                        double b = p->w[0][j0] * p->w[1][j1] * p->w[2][j2] * p->w[3][j3];
                        double db[4], e2 = 0;
                        db[0] = p->dw[0][j0] * p->w[1][j1] * p->w[2][j2] * p->w[3][j3];
                        db[1] = p->w[0][j0] * p->dw[1][j1] * p->w[2][j2] * p->w[3][j3];
                        db[2] = p->w[0][j0] * p->w[1][j1] * p->dw[2][j2] * p->w[3][j3];
                        db[3] = p->w[0][j0] * p->w[1][j1] * p->w[2][j2] * p->dw[3][j3];
                        for (c = 0; c < 9; c++) {
                            double z = db[0] * p->dx[c] + db[1] * p->dx[9 + c] + db[2] * p->dx[18 + c] + db[3] * p->dx[27 + c];
                            e2 += z * z;
                        }
                        dg[id] += p->wv * p->wv * (b * b + Fi->g * Fi->g * e2);
                    }
    }
    for (k = 0; k < Fi->nc; k++) dg[k] = 1.0 / sqrt(dg[k] + 6 * (Fi->reg[0] + 3 * Fi->reg[1]) / 4);
    Fi->dsc = dg;
}

/* start: the quasi-interpolant c_j = sum_i B_j(x_i) W_i / sum_i B_j(x_i) (coefficients no
   sample touches: the mean of their filled axis neighbours, sweep by sweep), so that CGLS
   only has to correct it (it is slow on the smooth error components); x = D^-1 c.
   num, den: nc doubles of work */
static void lce__tsm_start(const lce__tsm_fit *Fi, double *x, double *num, double *den)
{
    const lce_tab_smooth_t *s = Fi->s;
    int K = s->K, a, pass;
    long st4[4], left = 1, k;
    memset(num, 0, sizeof(double) * (size_t)Fi->nc);
    memset(den, 0, sizeof(double) * (size_t)Fi->nc);
    for (k = 0; k < Fi->ns; k++) {
        const lce__tsm_sample *p = &Fi->sm[k];
        int j0, j1, j2, j3;
        for (j3 = 0; j3 < K; j3++)
            for (j2 = 0; j2 < K; j2++)
                for (j1 = 0; j1 < K; j1++)
                    for (j0 = 0; j0 < K; j0++) {
                        long id = lce__tsm_base(s, p->i, j0, j1, j2, j3);
                        double b = p->w[0][j0] * p->w[1][j1] * p->w[2][j2] * p->w[3][j3];
                        if (b <= 0) continue;
                        num[id] += b * p->Wt; den[id] += b;
                    }
    }
    for (k = 0; k < Fi->nc; k++) x[k] = den[k] > 1e-3 ? num[k] / den[k] : HUGE_VAL;
    st4[0] = 1; st4[1] = s->N[0]; st4[2] = st4[1] * s->N[1]; st4[3] = st4[2] * s->N[2];
    for (pass = 0; pass < 1000 && left; pass++) {
        left = 0;
        memcpy(num, x, sizeof(double) * (size_t)Fi->nc);
        for (k = 0; k < Fi->nc; k++) {
            double sum = 0;
            int cnt = 0;
            if (num[k] < HUGE_VAL) continue;
            for (a = 0; a < 4; a++) {
                long ia = (k / st4[a]) % s->N[a];
                if (ia > 0 && num[k - st4[a]] < HUGE_VAL) { sum += num[k - st4[a]]; cnt++; }
                if (ia < s->N[a] - 1 && num[k + st4[a]] < HUGE_VAL) { sum += num[k + st4[a]]; cnt++; }
            }
            if (cnt) x[k] = sum / cnt; else left++;
        }
    }
    for (k = 0; k < Fi->nc; k++) x[k] = x[k] < HUGE_VAL ? x[k] / Fi->dsc[k] : 0.0; /* y = D^-1 c */
}

/* CGLS on min |A D y - b| from y = x (res: nrow, qv: nrow, sv, pv: nc of work), at most
   o->max_iter iterations or |A^T r|^2 <= 1e-28 of its start; *it_out: the iterations run.
   LCE_ERR_INTERRUPTED when the progress callback asks */
static lce_result lce__tsm_cgls(const lce__tsm_fit *Fi, const lce_tab_smooth_options_t *o, double *x, double *res,
                                double *qv, double *sv, double *pv, long nrow, int *it_out)
{
    double gam, gam0;
    long k;
    int it;
    memset(res, 0, sizeof(double) * (size_t)nrow);
    for (k = 0; k < Fi->ns; k++) {
        int c;
        res[10 * k] = Fi->sm[k].wv * Fi->sm[k].Wt;
        for (c = 0; c < 9; c++) res[10 * k + 1 + c] = Fi->g * Fi->sm[k].wv * Fi->sm[k].Pt[c];
    }
    lce__tsm_apply(Fi, x, qv);
    for (k = 0; k < nrow; k++) res[k] -= qv[k];
    lce__tsm_adjoint(Fi, res, sv);
    memcpy(pv, sv, sizeof(double) * (size_t)Fi->nc);
    gam = 0;
    for (k = 0; k < Fi->nc; k++) gam += sv[k] * sv[k];
    gam0 = gam;
    for (it = 0; it < o->max_iter && gam > 1e-28 * gam0; it++) {
        double qq = 0, al, gn = 0;
        lce__tsm_apply(Fi, pv, qv);
        for (k = 0; k < nrow; k++) qq += qv[k] * qv[k];
        if (!(qq > 0)) break;
        al = gam / qq;
        for (k = 0; k < Fi->nc; k++) x[k] += al * pv[k];
        for (k = 0; k < nrow; k++) res[k] -= al * qv[k];
        lce__tsm_adjoint(Fi, res, sv);
        for (k = 0; k < Fi->nc; k++) gn += sv[k] * sv[k];
        for (k = 0; k < Fi->nc; k++) pv[k] = sv[k] + gn / gam * pv[k];
        gam = gn;
        if (o->progress && o->progress(o->user, 2, it + 1, o->max_iter)) return LCE_ERR_INTERRUPTED;
    }
    *it_out = it;
    return LCE_OK;
}

/* the fit's residuals at the samples (coefficients x): rms and largest weighted energy error,
   rms stress error relative to |P| (+ 1e-3) */
static void lce__tsm_fit_stats(const lce__tsm_fit *Fi, const double *x, lce_tab_smooth_stats_t *st)
{
    const lce_tab_smooth_t *s = Fi->s;
    double sw = 0, mw = 0, sp = 0;
    int K = s->K;
    long k;
    memset(st, 0, sizeof *st);
    for (k = 0; k < Fi->ns; k++) {
        const lce__tsm_sample *p = &Fi->sm[k];
        double gg[4], f, e, dp = 0, np = 0, Pf[9];
        int c;
        /* reconstruct f from the stencil */
        {
            double V = 0, G[4] = {0, 0, 0, 0};
            int j0, j1, j2, j3;
            for (j3 = 0; j3 < K; j3++)
                for (j2 = 0; j2 < K; j2++)
                    for (j1 = 0; j1 < K; j1++)
                        for (j0 = 0; j0 < K; j0++) {
                            double cx = x[lce__tsm_base(s, p->i, j0, j1, j2, j3)];
                            V += p->w[0][j0] * p->w[1][j1] * p->w[2][j2] * p->w[3][j3] * cx;
                            G[0] += p->dw[0][j0] * p->w[1][j1] * p->w[2][j2] * p->w[3][j3] * cx;
                            G[1] += p->w[0][j0] * p->dw[1][j1] * p->w[2][j2] * p->w[3][j3] * cx;
                            G[2] += p->w[0][j0] * p->w[1][j1] * p->dw[2][j2] * p->w[3][j3] * cx;
                            G[3] += p->w[0][j0] * p->w[1][j1] * p->w[2][j2] * p->dw[3][j3] * cx;
                        }
            f = V; memcpy(gg, G, sizeof G);
        }
        e = fabs(f - p->Wt) * p->wv;
        sw += e * e; if (e > mw) mw = e;
        for (c = 0; c < 9; c++) {
            Pf[c] = gg[0] * p->dx[c] + gg[1] * p->dx[9 + c] + gg[2] * p->dx[18 + c] + gg[3] * p->dx[27 + c];
            dp += (Pf[c] - p->Pt[c]) * (Pf[c] - p->Pt[c]);
            np += p->Pt[c] * p->Pt[c];
        }
        sp += dp / (np + 1e-3);
    }
    st->samples = Fi->ns; st->coefficients = Fi->nc;
    st->rms_W = sqrt(sw / Fi->ns); st->max_W = mw; st->rms_P = sqrt(sp / Fi->ns);
}

LCEDEF lce_result lce_tab_smooth_fit(lce_tab_smooth_t **out, const lce_table_t *t,
                                     const lce_tab_smooth_options_t *opt, lce_tab_smooth_stats_t *st)
{
    lce_tab_smooth_options_t o = opt ? *opt : lce_tab_smooth_options_default();
    lce_tab_smooth_t *s = NULL;
    lce_tab_info_t in;
    lce__tsm_fit Fi;
    lce_result r;
    double *D = NULL, *x = NULL, *res = NULL, *sv = NULL, *pv = NULL, *qv = NULL, t0 = lce_wall_seconds();
    long nrow;
    int it = 0;
    if (!out || !t) return LCE_ERR_ARGS;
#ifdef _OPENMP
    if (o.threads > 0) omp_set_num_threads(o.threads);
#endif
    lce_tab_get_info(t, &in);
    if (!in.complete || o.extra < 0 || o.extra_angles < 0 || o.extra_soft < 0 || o.nsamples < 0 || !(o.delta > 0) || o.max_iter < 0) return LCE_ERR_ARGS;
    r = lce__tsm_alloc(&s, o.n, o.degree);
    if (r != LCE_OK) return r;
    s->order = in.order; s->mu = in.mu; s->ls = in.lambda_s; s->alpha = in.alpha; s->l3max = in.l3_max;
    s->delta = o.delta;
    s->xmap = o.xmap ? 1 : 0;
    lce__tsm_box(s);
    memset(&Fi, 0, sizeof Fi);
    Fi.s = s;
    Fi.nc = (long)s->N[0] * s->N[1] * s->N[2] * s->N[3];
    Fi.g = o.grad_weight;
    Fi.reg[0] = o.reg1 >= 0 ? o.reg1 : o.reg;
    Fi.reg[1] = Fi.reg[2] = Fi.reg[3] = o.reg;
    r = lce__tsm_collect(&Fi, t, &in, &o);
    if (r != LCE_OK) { lce_tab_smooth_free(s); return r; }
    if (o.progress && o.progress(o.user, 1, Fi.ns, Fi.ns)) { LCE_FREE(Fi.sm); lce_tab_smooth_free(s); return LCE_ERR_INTERRUPTED; }
    nrow = 10 * Fi.ns + 4 * Fi.nc;
    D = (double *)LCE_MALLOC(sizeof(double) * (size_t)Fi.nc * (3 + LCE__TSM_CHUNKS));
    res = (double *)LCE_MALLOC(sizeof(double) * (size_t)nrow * 2);
    if (!D || !res) { LCE_FREE(D); LCE_FREE(res); LCE_FREE(Fi.sm); lce_tab_smooth_free(s); return LCE_ERR_NOMEM; }
    x = s->c; sv = D + Fi.nc; pv = D + 2 * Fi.nc; qv = res + nrow; Fi.buf = D + 3 * Fi.nc;
    lce__tsm_colscale(&Fi, D);
    lce__tsm_start(&Fi, x, sv, pv);
    /* CGLS on min |A D y - b|, c = D y */
    r = lce__tsm_cgls(&Fi, &o, x, res, qv, sv, pv, nrow, &it);
    if (r != LCE_OK) { LCE_FREE(D); LCE_FREE(res); LCE_FREE(Fi.sm); lce_tab_smooth_free(s); return r; }
    {
        long k;
        for (k = 0; k < Fi.nc; k++) x[k] *= Fi.dsc[k];
    }
    if (st) {
        lce__tsm_fit_stats(&Fi, x, st);
        st->iterations = it;
        st->seconds = lce_wall_seconds() - t0;
    }
    LCE_FREE(D); LCE_FREE(res); LCE_FREE(Fi.sm);
    *out = s;
    return LCE_OK;
}

/* ---- file I/O ---- */
static const unsigned char lce__tsm_magic[8] = {0x89, 'L', 'C', 'E', 'S', '\r', '\n', 0x1a};
#define LCE__TSM_VERSION 1u

LCEDEF lce_result lce_tab_smooth_save(const lce_tab_smooth_t *s, const char *path)
{
    FILE *fp;
    uint32_t hi[6];
    double hd[7];
    uint64_t h = LCE_FNV1A_INIT;
    long nc;
    int a, ok;
    char tmp[1100];
    if (!s || !path || strlen(path) > 1000) return LCE_ERR_ARGS;
    nc = (long)s->N[0] * s->N[1] * s->N[2] * s->N[3];
    hi[0] = LCE__TSM_VERSION; hi[1] = (uint32_t)s->order;
    for (a = 0; a < 4; a++) hi[2 + a] = (uint32_t)s->n[a];
    hd[0] = s->mu; hd[1] = s->ls; hd[2] = s->alpha; hd[3] = s->l3max; hd[4] = s->delta; hd[5] = s->deg; hd[6] = s->xmap;
    h = lce_fnv1a(h, hi, sizeof hi); h = lce_fnv1a(h, hd, sizeof hd);
    h = lce_fnv1a(h, s->c, sizeof(double) * (size_t)nc);
    sprintf(tmp, "%s.tmp", path);
    fp = fopen(tmp, "wb");
    if (!fp) return LCE_ERR_IO;
    ok = fwrite(lce__tsm_magic, 1, 8, fp) == 8 && fwrite(hi, sizeof hi, 1, fp) == 1 && fwrite(hd, sizeof hd, 1, fp) == 1 &&
         fwrite(s->c, sizeof(double), (size_t)nc, fp) == (size_t)nc && fwrite(&h, 8, 1, fp) == 1;
    if (fclose(fp) != 0) ok = 0;
    if (!ok || rename(tmp, path) != 0) { remove(tmp); return LCE_ERR_IO; }
    return LCE_OK;
}

LCEDEF lce_result lce_tab_smooth_load(lce_tab_smooth_t **out, const char *path, const lce_table_t *t,
                                      char *err, size_t errsize)
{
    FILE *fp;
    unsigned char mg[8];
    uint32_t hi[6];
    double hd[7];
    uint64_t h = LCE_FNV1A_INIT, hf;
    lce_tab_smooth_t *s = NULL;
    int n[4], a;
    long nc;
    lce_result r;
    const char *why = NULL;
    if (err && errsize) err[0] = 0;
    if (!out || !path) return LCE_ERR_ARGS;
    *out = NULL;
    fp = fopen(path, "rb");
    if (!fp) { if (err) snprintf(err, errsize, "%s: cannot open", path); return LCE_ERR_IO; }
    if (fread(mg, 1, 8, fp) != 8 || memcmp(mg, lce__tsm_magic, 8) || fread(hi, sizeof hi, 1, fp) != 1 ||
        fread(hd, sizeof hd, 1, fp) != 1) why = "not a smooth-table file (bad magic or truncated header)";
    else if (hi[0] != LCE__TSM_VERSION) why = "unsupported version";
    if (why) { fclose(fp); if (err) snprintf(err, errsize, "%s: %s", path, why); return LCE_ERR_FORMAT; }
    for (a = 0; a < 4; a++) n[a] = (int)hi[2 + a];
    r = lce__tsm_alloc(&s, n, hd[5] == 2.0 ? 2 : 3);
    if (r != LCE_OK) { fclose(fp); if (err) snprintf(err, errsize, "%s: bad grid or no memory", path); return r == LCE_ERR_ARGS ? LCE_ERR_FORMAT : r; }
    nc = (long)s->N[0] * s->N[1] * s->N[2] * s->N[3];
    if (fread(s->c, sizeof(double), (size_t)nc, fp) != (size_t)nc || fread(&hf, 8, 1, fp) != 1) why = "truncated";
    fclose(fp);
    if (!why) {
        h = lce_fnv1a(h, hi, sizeof hi); h = lce_fnv1a(h, hd, sizeof hd);
        h = lce_fnv1a(h, s->c, sizeof(double) * (size_t)nc);
        if (h != hf) why = "checksum mismatch";
    }
    if (!why) {
        s->order = (int)hi[1]; s->mu = hd[0]; s->ls = hd[1]; s->alpha = hd[2]; s->l3max = hd[3]; s->delta = hd[4]; s->xmap = hd[6] != 0;
        if (!(s->delta > 0) || !(s->l3max > 1)) why = "bad parameters";
    }
    if (!why && t) {
        lce_tab_info_t in;
        lce_tab_get_info(t, &in);
        if (in.order != s->order || in.mu != s->mu || in.lambda_s != s->ls || in.alpha != s->alpha || in.l3_max != s->l3max)
            why = "parameters differ from the table's";
    }
    if (why) { lce_tab_smooth_free(s); if (err) snprintf(err, errsize, "%s: %s", path, why); return LCE_ERR_FORMAT; }
    lce__tsm_box(s);
    *out = s;
    return LCE_OK;
}

/* ---- the law interface ---- */
static lce_result lce__tsm_law_fn(const void *ctx, const double F[9], double *W, double P[9], double n[3])
{
    const lce__tsm_view *vw = (const lce__tsm_view *)ctx;
    double w;
    lce_result r = lce_tab_smooth_eval(vw->s, vw->n0, F, &w, P);
    int k;
    if (r != LCE_OK) return r;
    if (W) *W = w * vw->mu_scale;
    if (P) for (k = 0; k < 9; k++) P[k] *= vw->mu_scale;
    if (n) {
        if (vw->t) {
            lce_tab_micro_t mi;
            int j, jb = 0;
            if (lce_tab_eval(vw->t, vw->n0, F, NULL, NULL, &mi) == LCE_OK) {
                for (j = 1; j < 4; j++) if (mi.vf[j] > mi.vf[jb]) jb = j;
                lce_ni_eval(1.0, vw->s->ls, vw->s->alpha, vw->n0, mi.Lv + 9 * jb, NULL, n);
                return LCE_OK;
            }
        }
        lce_ideal_eval(1.0, vw->s->ls, F, NULL, n);
    }
    return LCE_OK;
}

/* The smooth law inside the bulk wrapper of section 4 in one pass (lce__law_eval's fast path).
   f depends on Cb = J^-2/3 C alone, so the wrapper's W(F J^-1/3) is f(x(Cb)) itself: no scaled
   F, and  d f / dF = 2 J^-2/3 F S - 2/3 (S:Cb) F^-T  with S = df/dCb (the same S as
   lce_tab_smooth_eval); F^-T = cof F / J. The mixture's NH part mu/2 tr(Cb) adds mu/2 to the
   diagonal of S. The same W and P as the generic route to round-off (test_smooth), one cube root
   and one cofactor fewer. Returns 1 when done, 0 when the generic route has to do it (another law,
   or an out-of-range F under a policy that hands over: the generic route then counts it). */
static int lce__tsm_wrapped(const lce_material_t *m, const double F[9], double J, double *W, double P[9])
{
    const lce__tsm_view *vw;
    const lce_tab_smooth_t *s;
    lce__tsm_inv q;
    double g[4], S[9], fs, wf, ms, cof[9], sc = 0, k, c;
    int i;
    if (m->relaxed != lce__tsm_law_fn || !m->relaxed_ctx) return 0;
    vw = (const lce__tsm_view *)m->relaxed_ctx;
    s = vw->s;
    lce__tsm_invariants(s->delta, s->d4, s->xmap, vw->n0, F, J, &q);
    if (lce__tsm_out(s, &q)) {
        if (s->oor != LCE_TAB_OOR_CLAMP) return 0;
        lce__tsm_count_oor(s);
    }
    fs = lce__tsm_spline(s, q.x, g);
    wf = m->f >= 1.0 ? 1.0 : m->f;
    ms = wf * vw->mu_scale;
    *W = ms * fs + (1.0 - wf) * 0.5 * m->mu * q.I1 + 0.5 * m->bulk * (J - 1.0) * (J - 1.0);
    if (P) {
        lce__tsm_dCb(&q, vw->n0, g, S);
        for (i = 0; i < 9; i++) S[i] *= ms;
        if (wf < 1.0) { double h = 0.5 * (1.0 - wf) * m->mu; S[0] += h; S[4] += h; S[8] += h; }
        for (i = 0; i < 9; i++) sc += S[i] * q.Cb[i];
        lce_m3_mul(P, F, S);
        lce_m3_cof(cof, F);
        k = 2.0 / q.J23;
        c = m->bulk * (J - 1.0) - (2.0 / 3.0) * sc / J;
        for (i = 0; i < 9; i++) P[i] = k * P[i] + c * cof[i];
    }
    return 1;
}

LCEDEF lce_result lce_tab_smooth_material(lce_material_t *m, const lce_tab_smooth_t *s_in, const lce_table_t *t)
{
    lce_tab_smooth_t *s = (lce_tab_smooth_t *)s_in; /* views live in the (heap) object */
    lce__tsm_view *vw = NULL;
    double n0[3];
    int i;
    if (!m || !s) return LCE_ERR_ARGS;
    memcpy(n0, m->n0, sizeof n0);
    if (!(lce_v3_normalize(n0) > 0)) { n0[0] = 1; n0[1] = n0[2] = 0; }
    for (i = 0; i < s->nviews; i++) {
        lce__tsm_view *c = &s->views[i];
        if (c->t == t && c->n0[0] == n0[0] && c->n0[1] == n0[1] && c->n0[2] == n0[2] && c->mu_scale == m->mu / s->mu) {
            vw = c;
            break;
        }
    }
    if (!vw) {
        if (s->nviews >= LCE__TSM_MAXVIEW) return LCE_ERR_NOMEM;
        vw = &s->views[s->nviews++];
        vw->s = s; vw->t = t;
        memcpy(vw->n0, n0, sizeof n0);
        vw->mu_scale = m->mu / s->mu;
    }
    m->law = s->order == 1 ? LCE_LAW_R1 : LCE_LAW_R2;
    m->lambda_s = s->ls;
    m->alpha = s->alpha;
    m->relaxed = lce__tsm_law_fn;
    m->relaxed_ctx = vw;
    return LCE_OK;
}

/* ======================================================================================
   8. FINITE ELEMENTS (SI "Finite element minimization")
   ====================================================================================== */
/* METHOD
   MESH. The slab Lx x Ly x Lz occupies -Lz < z < 0 in the reference state. It has nx x ny x nz
     nodes: node (i, j, k) sits at X = (i hx, j hy, -Lz + k hz) with hx = Lx/nx, hy = Ly/ny
     (periodic in x and y: node nx is node 0) and hz = Lz/(nz-1). Index i + nx (j + ny k).
     Layer k = 0 (z = -Lz) is clamped; the top k = nz-1 is free (or clamped: clamp_top).
     The current position is x = Fbar X + u with u periodic; Fbar = I (default) keeps the
     in-plane period fixed, any other Fbar imposes a macroscopic deformation (patch tests).
   SPLIT. Each cuboid (i, j, k) is cut into the 6 tetrahedra of a Kuhn (Freudenthal) split:
     the 6 monotone paths along the edges from a start corner to the opposite corner, one per
     order of the three axes. The start corner is (sx, sy, 0) with sx = i mod 2, sy = j mod 2
     (LCE_FEM_SPLIT_MIRRORED, the default): the cuboids alternate between the four mirror
     images of the split, so the mesh is its own mirror image under x -> -x and under y -> -y
     (up to a one-cell shift) and favours neither +theta nor -theta. Whatever sx(i), sy(j) are,
     faces between cuboids match (the diagonal of an x-face depends only on sy(j), of a y-face
     only on sx(i), of a z-face on both, and these are shared only by cuboids with the same
     values), so the mesh is conforming across the periodic seams for odd or even nx, ny.
     With odd nx (ny) the mirror symmetry is exact up to one seam column (row) of repeated
     parity. LCE_FEM_SPLIT_KUHN uses start corner (0,0,0) everywhere: a biased reference mesh.
     Tetrahedron t = 6 cell + p, cell = i + nx (j + ny k), p the axis order (xyz, xzy, yxz,
     yzx, zxy, zyx). All tets have V0 = hx hy hz / 6.
   ELEMENTS. F = Ds Dm^-1 = Fbar + sum_a u_a (x) g_a (g_a = grad N_a, axis-aligned for these
     tets, so each column of F is one difference quotient along the path), energy V0 W(F),
     nodal force f_a = -dE/du_a = -V0 P g_a, P = lce_law_pk1. NH and NH-spont use an inlined
     kernel (same formulas, checked against lce_law_pk1 in tests) with J^-1/3 by a short
     series plus Halley steps (2 ulp) instead of pow/cbrt; other laws go through lce_law_pk1
     (so R1/R2/USER tables plug in unchanged).
   KERNELS. The inlined kernels work per cuboid on its 12 edges: each edge is one step along
     an axis, its difference quotient (Fbar column included) is a column of F of every tet
     that contains the edge (F = [X Y Z] is assembled, never multiplied: cof F = [Y x Z, Z x X,
     X x Y]), and the force of a tet is V0 w_d P e_d on its path edges, so the P columns are
     summed per edge and each edge passes its sum to its two corners (no 3x3 products, 12 edge
     differences for 6 tets). NH / NH-spont (with GNU C: gcc, clang) run two cuboids of a row
     at once, one per lane of a 2-double vector (SSE2), lane by lane the scalar kernel's
     operations in its order, so the result equals the scalar kernel's (tested; the last
     cuboid of an odd row and other compilers use the scalar kernel). W_NI runs the six tets
     of a cuboid in three phases so their long dependency chains (sqrt, cos(acos(r)/3),
     division) overlap, with cos(acos(r)/3) by a fit plus a Halley step instead of libm. The
     nodal volumes are a separate sweep (it must finish before any pressure is known).
     Per-tet costs of each kernel and layout: build/bench_fem (make bench).
   VOLUMETRIC TERM. With bulk B > 0 the wrapper W(F J^-1/3) + B/2 (J-1)^2 (SI (S3)) is split:
     the isochoric part per element, the bulk part on nodes (LCE_FEM_VOL_NODAL, default, as in
     the paper's code of Tallinen et al.): E_vol = sum_n V0_n B/2 (J_n - 1)^2 with the nodal
     volume change J_n = V_n / V0_n, V_n = sum of V_t/4 over the node's tets. Its force is
     exactly -dE/du (pressure B (mean J_n of the tet's nodes - 1) cof F per tet). One volume
     constraint per node instead of six per cuboid: constant-strain tets do not lock. With
     LCE_FEM_VOL_ELEMENT (B/2 (J-1)^2 per tet) the B = 100 mu slab locks: the plane-strain
     crease mesh 40x1x21 stays flat up to lambda_s = 3.1, while the nodal form creases at ~2.3
     (Biot: 2.24). Homogeneous states, patch tests and energies of uniform F are identical.
   ELEMENT-VOLUME MODES (vol_element = beta). Nodal averaging leaves the element volumes free as
     long as their nodal means stay at 1: fields of element J that alternate from tet to tet
     cost no bulk energy. For NH the isochoric stiffness mu resists them; the relaxed laws have
     none along their soft directions, so a patterned W_R2 slab fills with them (15x31x11 cell,
     f = 1: element J 0.61 .. 1.59 while nodal J stays within 0.996 .. 1.003), the Hessian is
     singular along them and the static solver stalls (residual ~1e-3 after 20,000 evaluations,
     energy still falling). They also lower the energy: E/V 1.574593 against 1.576598 with
     beta = 0.02 (the flat state: 1.579557). With beta > 0 a fraction beta of B/2 (J-1)^2 is per
     element, the rest nodal: E_vol = (1 - beta) sum_n V0_n B/2 (J_n - 1)^2 + beta sum_t V0 B/2
     (J_t - 1)^2, pressure B ((1 - beta)(mean J_n - 1) + beta (J_t - 1)). beta B = 2 mu (beta =
     0.02) is the stiffness of a soft NH element: no locking, and the same cell converges to
     residual 1e-9 in 8000 evaluations (element J 0.85 .. 1.16). Default 0 (the paper's form,
     bitwise the former results); docs/VALIDATION.md has the measurements.
   PARALLEL ASSEMBLY. Rows of cuboids (fixed j, k) are coloured by (k mod 2, j mod 2; a third
     y-colour for the last row when ny is odd); rows of one colour share no node, a row is
     done by one thread in order of i, and the colours are done in a fixed order. Every nodal
     sum is therefore formed in the same order for any thread count: results are bitwise
     independent of the number of threads (tested for 1, 2, 3). Energies are summed per row,
     then in row order. Cost: up to 6 colour barriers per pass (two passes with nodal J), which
     hurts when the cores are shared with other jobs; meshes under 20000 tets run on one thread.
   DYNAMICS. Lumped masses m_a = rho sum V0/4 over the tets at a. Symplectic Euler:
       v += dt (f/m - gamma v);  u += dt v     (SI: "damped Newtonian dynamics").
     Stable step dt = c h sqrt(rho / (B + 4 mu_eff / 3)), h = min(hx, hy, hz), mu_eff =
     mu max(lambda_s, lambda_s^-2) (the stiffest shear modulus of the laws here); default
     c = 0.5 (FIRE grows its step up to fire_dtmax = 1.6 times this, c = 0.8). Measured
     stability limit of the undamped integrator on this mesh: c = 1.0 (unstable at 1.1;
     make bench, section 5).
     Default damping gamma = 2 omega_1, omega_1 = pi/(2 Lz) sqrt(mu_eff/rho) (the lowest
     shear mode of the clamped slab: critical damping of the slowest mode).
     FIRE (Bitzek et al. 2006, with the FIRE 2.0 half-step back on P < 0) reaches the same
     equilibria with adaptive step and damping. Relaxing from the reference state FIRE needs a
     few times fewer steps than damped dynamics (same E/V), but in a creased state it can need
     far more (step counts: make bench), so damped dynamics is the library default. lce-fem's
     "solver = auto" (default) uses the static solver (8.3b) for a stage that starts flat and
     damped dynamics once patterned; the static solver throughout with self-contact or with
     its tangent preconditioner (precond = tangent, which make run's scene uses).
     Near an instability the flat state is a saddle with tiny forces: use a small ftol (1e-8)
     and a perturbation of a few % of hz, or the solver stops on the saddle.
     Converged when max_a |f_a| / (mu hbar^2) < ftol (hbar = (hx hy hz)^1/3: a residual stress
     in units of mu) and kinetic energy / (mu V) < ketol.
   FAILURE. J <= 0 or a non-finite energy in any tetrahedron: the routine returns
     LCE_ERR_INVERTED / LCE_ERR_NAN, fills fem->fail (lowest failing tet index, its cuboid,
     nodes, J) and, in lce_fem_relax, steps the nodes back to the last good state.
*/

/* ---- 8.1 mesh ----------------------------------------------------------------------------- */

static const int lce__fem_perm[6][3] = {{0,1,2},{0,2,1},{1,0,2},{1,2,0},{2,0,1},{2,1,0}};

LCEDEF lce_fem_mesh_options_t lce_fem_mesh_options_default(void)
{
    lce_fem_mesh_options_t o;
    o.L[0] = 0.5; o.L[1] = 0.5; o.L[2] = 0.1;
    o.n[0] = 51; o.n[1] = 51; o.n[2] = 11;
    o.clamp_top = 0;
    o.split = LCE_FEM_SPLIT_MIRRORED;
    o.volumetric = LCE_FEM_VOL_NODAL;
    o.vol_element = 0;
    o.contact = 0;
    return o;
}

LCEDEF long lce_fem_node(const lce_fem_t *fem, int i, int j, int k)
{
    i %= fem->nx; if (i < 0) i += fem->nx;
    j %= fem->ny; if (j < 0) j += fem->ny;
    return (long)i + (long)fem->nx * ((long)j + (long)fem->ny * k);
}

LCEDEF int lce_fem_node_fixed(const lce_fem_t *fem, long node)
{
    long k = node / ((long)fem->nx * fem->ny);
    return k == 0 || (fem->clamp_top && k == fem->nz - 1);
}

/* start corner (bit 0 x, bit 1 y) of cuboid (i, j) */
static int lce__fem_start(const lce_fem_t *fem, int i, int j)
{
    if (fem->split == LCE_FEM_SPLIT_KUHN) return 0;
    return (i & 1) | ((j & 1) << 1);
}

/* the 4 corners (bit 0 x, 1 y, 2 z) of path p from start s */
static void lce__fem_corners(int s, int p, int c[4])
{
    c[0] = s;
    c[1] = c[0] ^ (1 << lce__fem_perm[p][0]);
    c[2] = c[1] ^ (1 << lce__fem_perm[p][1]);
    c[3] = c[2] ^ (1 << lce__fem_perm[p][2]);
}

LCEDEF void lce_fem_tet_nodes(const lce_fem_t *fem, long t, int node[4])
{
    long cell = t / 6;
    int p = (int)(t % 6), i = (int)(cell % fem->nx), j = (int)((cell / fem->nx) % fem->ny);
    int k = (int)(cell / ((long)fem->nx * fem->ny)), c[4], a;
    lce__fem_corners(lce__fem_start(fem, i, j), p, c);
    for (a = 0; a < 4; a++)
        node[a] = (int)lce_fem_node(fem, i + (c[a] & 1), j + ((c[a] >> 1) & 1), k + ((c[a] >> 2) & 1));
}

LCEDEF void lce_fem_node_ref(const lce_fem_t *fem, long node, double X[3])
{
    long nxy = (long)fem->nx * fem->ny;
    int i = (int)(node % fem->nx), j = (int)((node / fem->nx) % fem->ny), k = (int)(node / nxy);
    X[0] = i * fem->h[0];
    X[1] = j * fem->h[1];
    X[2] = -fem->L[2] + k * fem->h[2];
}

LCEDEF void lce_fem_free(lce_fem_t *fem)
{
    if (!fem) return;
    LCE_FREE(fem->u); LCE_FREE(fem->v); LCE_FREE(fem->f); LCE_FREE(fem->mass); LCE_FREE(fem->Jn);
    LCE_FREE(fem->rows); LCE_FREE(fem->row_E); LCE_FREE(fem->row_bad);
    LCE_FREE(fem->row_badJ); LCE_FREE(fem->row_badr);
    LCE_FREE(fem->cbuf); LCE_FREE(fem->cibuf);
    if (fem->static_state) { lce_fem_static_free(fem->static_state); LCE_FREE(fem->static_state); }
    memset(fem, 0, sizeof *fem);
}

LCEDEF lce_result lce_fem_create(lce_fem_t *fem, const lce_fem_mesh_options_t *o)
{
    long n, cell;
    int j, k, c, r, p, a;
    if (!fem || !o) return LCE_ERR_ARGS;
    memset(fem, 0, sizeof *fem);
    for (a = 0; a < 3; a++) if (!(o->L[a] > 0) || !(o->L[a] < 1e300)) return LCE_ERR_ARGS;
    if (o->n[0] < 1 || o->n[1] < 1 || o->n[2] < 2) return LCE_ERR_ARGS;
    if (!(o->vol_element >= 0 && o->vol_element <= 1)) return LCE_ERR_ARGS;
    if (!(o->contact >= 0 && o->contact <= 1e6)) return LCE_ERR_ARGS;
    if ((double)o->n[0] * o->n[1] * o->n[2] > 2e8) return LCE_ERR_ARGS;
    fem->nx = o->n[0]; fem->ny = o->n[1]; fem->nz = o->n[2];
    for (a = 0; a < 3; a++) fem->L[a] = o->L[a];
    fem->h[0] = o->L[0] / fem->nx; fem->h[1] = o->L[1] / fem->ny; fem->h[2] = o->L[2] / (fem->nz - 1);
    fem->clamp_top = o->clamp_top ? 1 : 0;
    fem->split = o->split == LCE_FEM_SPLIT_KUHN ? LCE_FEM_SPLIT_KUHN : LCE_FEM_SPLIT_MIRRORED;
    fem->volumetric = o->volumetric == LCE_FEM_VOL_ELEMENT ? LCE_FEM_VOL_ELEMENT : LCE_FEM_VOL_NODAL;
    fem->vol_element = o->vol_element;
    fem->contact = o->clamp_top ? 0 : o->contact;
    fem->nnodes = (long)fem->nx * fem->ny * fem->nz;
    fem->ncells = (long)fem->nx * fem->ny * (fem->nz - 1);
    fem->ntets = 6 * fem->ncells;
    lce_m3_identity(fem->Fbar);
    n = fem->nnodes;
    fem->nrows = fem->ny * (fem->nz - 1);
    fem->u = (double *)LCE_MALLOC(3 * n * sizeof(double));
    fem->v = (double *)LCE_MALLOC(3 * n * sizeof(double));
    fem->f = (double *)LCE_MALLOC(3 * n * sizeof(double));
    fem->mass = (double *)LCE_MALLOC(n * sizeof(double));
    fem->Jn = (double *)LCE_MALLOC(n * sizeof(double));
    fem->rows = (int *)LCE_MALLOC(2 * fem->nrows * sizeof(int));
    fem->row_E = (double *)LCE_MALLOC(fem->nrows * sizeof(double));
    fem->row_bad = (long *)LCE_MALLOC(fem->nrows * sizeof(long));
    fem->row_badJ = (double *)LCE_MALLOC(fem->nrows * sizeof(double));
    fem->row_badr = (int *)LCE_MALLOC(fem->nrows * sizeof(int));
    if (!fem->u || !fem->v || !fem->f || !fem->mass || !fem->Jn || !fem->rows || !fem->row_E ||
        !fem->row_bad || !fem->row_badJ || !fem->row_badr) {
        lce_fem_free(fem);
        return LCE_ERR_NOMEM;
    }
    memset(fem->u, 0, 3 * n * sizeof(double));
    memset(fem->v, 0, 3 * n * sizeof(double));
    memset(fem->f, 0, 3 * n * sizeof(double));
    memset(fem->mass, 0, n * sizeof(double));
    /* rows in colour order: colour = 3 (k mod 2) + cy, cy = j mod 2, or 2 for the last row of
       an odd ny > 1 (it touches row 0's nodes through the seam) */
    r = 0;
    fem->ncolours = 6;
    for (c = 0; c < 6; c++) {
        fem->colour_start[c] = r;
        for (k = 0; k < fem->nz - 1; k++)
            for (j = 0; j < fem->ny; j++) {
                int cy = (fem->ny > 1 && (fem->ny & 1) && j == fem->ny - 1) ? 2 : (j & 1);
                if (3 * (k & 1) + cy != c) continue;
                fem->rows[2 * r] = j; fem->rows[2 * r + 1] = k; r++;
            }
    }
    fem->colour_start[6] = r;
    /* lumped volumes: V0/4 to each vertex of each tet */
    for (cell = 0; cell < fem->ncells; cell++)
        for (p = 0; p < 6; p++) {
            int nd[4];
            lce_fem_tet_nodes(fem, 6 * cell + p, nd);
            for (a = 0; a < 4; a++) fem->mass[nd[a]] += fem->h[0] * fem->h[1] * fem->h[2] / 24.0;
        }
    fem->fail.tet = -1;
    lce_fem_solver_reset(fem);
    return LCE_OK;
}


/* ---- 8.2 force kernels -------------------------------------------------------------------- */
#if defined(__GNUC__) || defined(__clang__)
#define LCE__FEM_INLINE static __inline__ __attribute__((always_inline))
#else
#define LCE__FEM_INLINE static
#endif
/* J^-1/3: for |J-1| <= 1/4 the series 1 - d/3 + 2d^2/9 - 14d^3/81 (d = J-1, error below
   35 d^4/243) and Halley-type corrections y <- y (1 + e/3 + 2e^2/9), e = 1 - J y^3 (cubic
   convergence): one suffices for |d| <= 0.05 (error ~1e-17), two up to 0.25, and two are
   always done (no data-dependent branch, which mispredicts when |J-1| straddles 0.05, as in
   a noisy state); elsewhere 1/cbrt. Within 2 ulp of 1/cbrt (tested); cheaper than pow. */
LCE__FEM_INLINE double lce__fem_invcbrt(double J)
{
    double d = J - 1.0, y, e;
    if (!(fabs(d) <= 0.25)) return 1.0 / cbrt(J);
    y = 1.0 + d * (-1.0 / 3.0 + d * (2.0 / 9.0 + d * (-14.0 / 81.0)));
    e = 1.0 - J * (y * y) * y;
    y = y + y * e * (1.0 / 3.0 + e * (2.0 / 9.0));
    e = 1.0 - J * (y * y) * y;
    return y + y * e * (1.0 / 3.0 + e * (2.0 / 9.0));
}

typedef struct lce__fem_law {
    const lce_material_t *m;
    int fast;              /* 1: inlined NH / NH-spont with bulk > 0 */
    double mu, B, a, b, n0[3]; /* G = a I + b n0 n0 = Ls^-2 */
    int diag;              /* n0 along a coordinate axis: G = diag(g) */
    int nodal;             /* volumetric term from nodal-averaged J (LCE_FEM_VOL_NODAL) */
    double be, bn, wel;    /* nodal mode: element fraction beta, (1 - beta) B, weight of the element
                              term B/2 (J-1)^2 (beta; 1 in element mode) */
    int ni;                /* inlined W_NI kernel (law NI, bulk > 0) */
    double ls, alpha, f, apa; /* W_NI: lambda_s, alpha, mixture f, a + alpha = ls^-3 - 1 + alpha */
    const double *Jn;      /* nodal J = V_node / V0_node (nodal mode) */
    double g[3];
} lce__fem_law;

/* tests set this to 1 to force the generic lce_law_pk1 path (to check the inlined kernel) */
static int lce__fem_generic_only = 0;

static void lce__fem_law_setup(lce__fem_law *K, const lce_material_t *m, const lce_fem_t *fem)
{
    memset(K, 0, sizeof *K);
    K->m = m;
    K->B = m->bulk;
    K->nodal = fem->volumetric == LCE_FEM_VOL_NODAL && m->bulk > 0;
    K->be = K->nodal ? fem->vol_element : 0.0;
    K->bn = (1.0 - K->be) * m->bulk;
    K->wel = K->nodal ? K->be : 1.0;
    K->Jn = fem->Jn;
    if (m->law == LCE_LAW_NI && m->bulk > 0 && !lce__fem_generic_only) {
        double nn = lce_v3_norm(m->n0);
        K->ni = 1;
        K->mu = m->mu; K->ls = m->lambda_s; K->alpha = m->alpha; K->f = m->f;
        K->apa = 1.0 / (m->lambda_s * m->lambda_s * m->lambda_s) - 1.0 + m->alpha;
        K->n0[0] = m->n0[0] / nn; K->n0[1] = m->n0[1] / nn; K->n0[2] = m->n0[2] / nn;
    }
    if ((m->law == LCE_LAW_NH || m->law == LCE_LAW_NH_SPONT) && m->bulk > 0 && !lce__fem_generic_only) {
        K->fast = 1;
        K->mu = m->mu;
        if (m->law == LCE_LAW_NH) { K->a = 1; K->b = 0; }
        else {
            double nn = lce_v3_norm(m->n0);
            K->a = m->lambda_s;
            K->b = 1.0 / (m->lambda_s * m->lambda_s) - m->lambda_s;
            K->n0[0] = m->n0[0] / nn; K->n0[1] = m->n0[1] / nn; K->n0[2] = m->n0[2] / nn;
        }
        {
            int q, nz = 0;
            for (q = 0; q < 3; q++) nz += K->n0[q] != 0.0;
            K->diag = nz <= 1;
            for (q = 0; q < 3; q++) K->g[q] = K->a + K->b * K->n0[q] * K->n0[q];
        }
    }
}

/* cos(acos(r) / 3) for r in [-1, 1] (the largest root of 4 c^3 - 3 c = r) without acos and
   cos (the longest latency chain of the W_NI tet): a degree-6 fit in s = sqrt((1 + r)/2), on which the root is
   analytic (error <= 1.9e-7), then one Halley step on 4 c^3 - 3 c - r (cubic convergence:
   error ~1e-18 for c > 0.55). Below c = 0.55 (r < -0.976: the two largest eigenvalues nearly
   coincide, where 12 c^2 - 3 -> 0 slows any root polish) it uses acos and cos. Within 1.5 ulp
   of cos(acos(r)/3) on [-1, 1] (tested). */
LCE__FEM_INLINE double lce__fem_cos_acos3(double r)
{
    const double s = sqrt(0.5 * (1.0 + r));
    double c = 0.5000001859693854 + s * (0.5773319020745261 + s * (-0.11080547089777192 +
               s * (0.051474763345995864 + s * (-0.026399749348671873 + s * (0.010501753595178798 +
               s * -0.002103491010188918)))));
    if (c > 0.55) {
        const double c2 = c * c, fv = (4.0 * c2 - 3.0) * c - r, d1 = 12.0 * c2 - 3.0;
        return c - 2.0 * fv * d1 / (2.0 * d1 * d1 - fv * 24.0 * c);
    }
    return cos(acos(r) * (1.0 / 3.0));
}

/* Inlined W_NI with the wrapper, SI (S3) and (S9), same formulas as lce_law_pk1:
   Fb = c F (c = J^-1/3), M = c^2 M0, M0 = (a+alpha) F F^T - alpha (F n0)(F n0)^T, a = ls^-3 - 1;
   W_NI(Fb) = mu ls/2 c^2 (tr F F^T + m0), m0 = lowest eigenvalue of M0, eigenvector u (the
   director); dW/dFb = mu ls c (F + u (x) g), g = (a+alpha) F^T u - alpha (n0.F^T u) n0; mixture
   f W_NI + (1-f) mu/2 tr(Fb Fb^T). The eigenpair: A = -M0 is positive definite (for a + alpha < 0)
   and m0 = -lambda_max(A), by the trigonometric formula (accurate for lambda_max even when the
   two lower eigenvalues coincide, as at F = I; cos(acos(r)/3) by lce__fem_cos_acos3) and u
   from the sign-aligned sum of the cross products of rows of A - lambda_max I (error ~ eps |A| /
   gap); when the gap to the next eigenvalue is below
   1e-4 |A|, or a + alpha >= 0, lce__eig3_lowest (the core's robust path) is used instead.
   Three phases (lce__fem_ni_1, _2, _3), each run over the six tets of a cuboid in turn, so
   that the long dependency chains (sqrt, cos(acos/3), sqrt, division) of six independent
   tets overlap. */
typedef struct lce__fem_ni_st {
    double F[9], C[9], J, c, trB, A[6], qm, d[3], pp, r, u[3], m0;
    int trig;              /* 1: the trigonometric path applies (A > 0, p2 > 0) */
} lce__fem_ni_st;

/* phase 1 (F given): cof F, J, J^-1/3, B = F F^T, A and the trigonometric invariants.
   Returns 0, 1 (J <= 0), 2 (J NaN). */
LCE__FEM_INLINE int lce__fem_ni_1(const lce__fem_law *K, lce__fem_ni_st *S)
{
    const double *F = S->F, *n0 = K->n0;
    double *C = S->C, *A = S->A, Bm[6], Fn[3], J;
    const double s1 = -K->apa, al = K->alpha;
    C[0] = F[4] * F[8] - F[5] * F[7]; C[1] = F[5] * F[6] - F[3] * F[8]; C[2] = F[3] * F[7] - F[4] * F[6];
    C[3] = F[2] * F[7] - F[1] * F[8]; C[4] = F[0] * F[8] - F[2] * F[6]; C[5] = F[1] * F[6] - F[0] * F[7];
    C[6] = F[1] * F[5] - F[2] * F[4]; C[7] = F[2] * F[3] - F[0] * F[5]; C[8] = F[0] * F[4] - F[1] * F[3];
    J = F[0] * C[0] + F[1] * C[1] + F[2] * C[2];
    S->J = J;
    if (!(J > 0)) return J != J ? 2 : 1;
    S->c = lce__fem_invcbrt(J);
    /* B = F F^T (xx, yy, zz, xy, xz, yz) and F n0 */
    Bm[0] = F[0] * F[0] + F[1] * F[1] + F[2] * F[2];
    Bm[1] = F[3] * F[3] + F[4] * F[4] + F[5] * F[5];
    Bm[2] = F[6] * F[6] + F[7] * F[7] + F[8] * F[8];
    Bm[3] = F[0] * F[3] + F[1] * F[4] + F[2] * F[5];
    Bm[4] = F[0] * F[6] + F[1] * F[7] + F[2] * F[8];
    Bm[5] = F[3] * F[6] + F[4] * F[7] + F[5] * F[8];
    S->trB = Bm[0] + Bm[1] + Bm[2];
    Fn[0] = F[0] * n0[0] + F[1] * n0[1] + F[2] * n0[2];
    Fn[1] = F[3] * n0[0] + F[4] * n0[1] + F[5] * n0[2];
    Fn[2] = F[6] * n0[0] + F[7] * n0[1] + F[8] * n0[2];
    A[0] = s1 * Bm[0] + al * Fn[0] * Fn[0];
    A[1] = s1 * Bm[1] + al * Fn[1] * Fn[1];
    A[2] = s1 * Bm[2] + al * Fn[2] * Fn[2];
    A[3] = s1 * Bm[3] + al * Fn[0] * Fn[1];
    A[4] = s1 * Bm[4] + al * Fn[0] * Fn[2];
    A[5] = s1 * Bm[5] + al * Fn[1] * Fn[2];
    S->trig = 0;
    if (s1 > 0) {
        const double qm = (A[0] + A[1] + A[2]) * (1.0 / 3.0), d0 = A[0] - qm, d1 = A[1] - qm, d2 = A[2] - qm;
        const double p2 = (d0 * d0 + d1 * d1 + d2 * d2 + 2 * (A[3] * A[3] + A[4] * A[4] + A[5] * A[5])) * (1.0 / 6.0);
        if (p2 > 0) {
            const double pp = sqrt(p2), ip = 1.0 / pp;
            /* r = det(A - q I) / (2 p^3) */
            double r = 0.5 * ip * ip * ip *
                (d0 * (d1 * d2 - A[5] * A[5]) - A[3] * (A[3] * d2 - A[5] * A[4]) + A[4] * (A[3] * A[5] - d1 * A[4]));
            S->r = r > 1 ? 1 : r < -1 ? -1 : r;
            S->qm = qm; S->pp = pp; S->d[0] = d0; S->d[1] = d1; S->d[2] = d2;
            S->trig = 1;
        }
    }
    return 0;
}

/* phase 2: the lowest eigenpair m0, u of M0 = -A */
LCE__FEM_INLINE void lce__fem_ni_2(lce__fem_ni_st *S)
{
    const double *A = S->A;
    int ok = 0, q;
    if (S->trig) {
        const double cp = lce__fem_cos_acos3(S->r), pp = S->pp, qm = S->qm;
        const double sp = sqrt(1.0 - cp * cp > 0 ? 1.0 - cp * cp : 0.0);
        const double lam = qm + 2 * pp * cp;
        const double gap = 2 * pp * (1.5 * cp - 0.8660254037844386 * sp); /* lambda_max - lambda_mid */
        if (gap > 1e-4 * (qm + 2 * pp)) {
            double rw[3][3], v[3][3], t[3], nt, sg;
            rw[0][0] = A[0] - lam; rw[0][1] = A[3]; rw[0][2] = A[4];
            rw[1][0] = A[3]; rw[1][1] = A[1] - lam; rw[1][2] = A[5];
            rw[2][0] = A[4]; rw[2][1] = A[5]; rw[2][2] = A[2] - lam;
#define LCE__FEM_CROSS(o, a, b) (o[0] = a[1] * b[2] - a[2] * b[1], o[1] = a[2] * b[0] - a[0] * b[2], \
                                o[2] = a[0] * b[1] - a[1] * b[0])
            LCE__FEM_CROSS(v[0], rw[0], rw[1]);
            LCE__FEM_CROSS(v[1], rw[0], rw[2]);
            LCE__FEM_CROSS(v[2], rw[1], rw[2]);
#undef LCE__FEM_CROSS
            /* the three cross products are parallel to u: add them with aligned signs (no
               data-dependent branch; the sum is at least as long as the longest one) */
            sg = copysign(1.0, v[0][0] * v[1][0] + v[0][1] * v[1][1] + v[0][2] * v[1][2]);
            for (q = 0; q < 3; q++) t[q] = v[0][q] + sg * v[1][q];
            sg = copysign(1.0, t[0] * v[2][0] + t[1] * v[2][1] + t[2] * v[2][2]);
            for (q = 0; q < 3; q++) t[q] += sg * v[2][q];
            nt = t[0] * t[0] + t[1] * t[1] + t[2] * t[2];
            if (nt > 0) {
                const double in = 1.0 / sqrt(nt);
                S->u[0] = t[0] * in; S->u[1] = t[1] * in; S->u[2] = t[2] * in;
                S->m0 = -lam;
                ok = 1;
            }
        }
    }
    if (!ok) {
        double M0[9];
        M0[0] = -A[0]; M0[4] = -A[1]; M0[8] = -A[2];
        M0[1] = M0[3] = -A[3]; M0[2] = M0[6] = -A[4]; M0[5] = M0[7] = -A[5];
        lce__eig3_lowest(M0, &S->m0, S->u);
    }
}

/* phase 3: W (isochoric part; plus wel B/2 (J-1)^2) and P with the pressure B (J - 1)
   (element), B (Ja - 1) (nodal) or their mixture (1 - beta, beta). Returns 0 or 2 (non-finite W). */
LCE__FEM_INLINE int lce__fem_ni_3(const lce__fem_law *K, const lce__fem_ni_st *S, double Ja,
                                  double *Wout, double *P)
{
    const double *F = S->F, *u = S->u, *n0 = K->n0, c = S->c, c2 = c * c, J = S->J;
    double g[3], Ftu[3], Pb[9], W, pf, sc;
    int q;
    /* g = (a+alpha) F^T u - alpha (n0.F^T u) n0 */
    Ftu[0] = F[0] * u[0] + F[3] * u[1] + F[6] * u[2];
    Ftu[1] = F[1] * u[0] + F[4] * u[1] + F[7] * u[2];
    Ftu[2] = F[2] * u[0] + F[5] * u[1] + F[8] * u[2];
    {
        double cn = K->alpha * (n0[0] * Ftu[0] + n0[1] * Ftu[1] + n0[2] * Ftu[2]);
        g[0] = K->apa * Ftu[0] - cn * n0[0];
        g[1] = K->apa * Ftu[1] - cn * n0[1];
        g[2] = K->apa * Ftu[2] - cn * n0[2];
    }
    {
        /* dW/dFb = f mu ls c (F + u (x) g) + (1-f) mu c F;  Pb : Fb; W */
        const double kl = K->f * K->mu * K->ls * c, kn = (1.0 - K->f) * K->mu * c;
        for (q = 0; q < 3; q++) {
            Pb[3 * q] = (kl + kn) * F[3 * q] + kl * u[q] * g[0];
            Pb[3 * q + 1] = (kl + kn) * F[3 * q + 1] + kl * u[q] * g[1];
            Pb[3 * q + 2] = (kl + kn) * F[3 * q + 2] + kl * u[q] * g[2];
        }
        W = 0.5 * K->f * K->mu * K->ls * c2 * (S->trB + S->m0) + 0.5 * (1.0 - K->f) * K->mu * c2 * S->trB;
        pf = 0.0;
        for (q = 0; q < 9; q++) pf += Pb[q] * F[q];
        pf *= c * (1.0 / 3.0); /* (Pb : Fb) / 3 */
    }
    /* SI (S3): P = c Pb + (B p - (Pb:Fb)/3 c^3) cof F, p = J - 1 (element) or Ja - 1 (nodal) */
    sc = K->B * (!K->nodal ? J - 1.0 : K->be == 0 ? Ja - 1.0 : (1.0 - K->be) * (Ja - 1.0) + K->be * (J - 1.0))
         - pf * c2 * c;
    for (q = 0; q < 9; q++) P[q] = c * Pb[q] + sc * S->C[q];
    if (K->wel != 0) W += 0.5 * K->wel * K->B * (J - 1) * (J - 1);
    *Wout = W;
    if (!(W - W == 0)) return 2;
    return 0;
}

/* corners of path p in the frame of its start corner: 0, bit(d1), bit(d1)|bit(d2), 7 */
static const int lce__fem_lc[6][4] = {{0,1,3,7},{0,1,5,7},{0,2,3,7},{0,2,6,7},{0,4,5,7},{0,4,6,7}};

/* The 12 edges of a cuboid in its start corner's frame (corner bits: 0 x, 1 y, 2 z), each a step
   along one axis, named by tail and head corner (LCE__E13: corner 1 to 3, along y). Tet p of the Kuhn split (axis order lce__fem_perm[p]) has
   its x, y, z columns of F on the edges lce__fem_tcol[p][0..2]: F e_d = Fbar e_d + (u_head -
   u_tail) w_d. Its force is -V0 P g_a: with f = q1, q2-q1, q3-q2, -q3 along the path
   (q = V0 w_d P e_d), every edge gets the sum of V0 w_d P e_d over the tets that contain it
   and passes it to its tail (+) and head (-). */
enum { LCE__E01, LCE__E02, LCE__E04, LCE__E13, LCE__E15, LCE__E23, LCE__E26, LCE__E45, LCE__E46,
       LCE__E37, LCE__E57, LCE__E67 };
static const int lce__fem_tcol[6][3] = {
    {LCE__E01, LCE__E13, LCE__E37}, {LCE__E01, LCE__E57, LCE__E15}, {LCE__E23, LCE__E02, LCE__E37},
    {LCE__E67, LCE__E02, LCE__E26}, {LCE__E45, LCE__E57, LCE__E04}, {LCE__E67, LCE__E46, LCE__E04}};

/* the 12 edge columns (Fbar e_d included) of one cuboid, written out (constant indices; for
   double or lce__v2 e, U, w) */
#define LCE__FEM_EDGE1(q, t, h, d) \
    (e[q][0] = Fb[d] + (U[h][0] - U[t][0]) * w[d], e[q][1] = Fb[3 + d] + (U[h][1] - U[t][1]) * w[d], \
     e[q][2] = Fb[6 + d] + (U[h][2] - U[t][2]) * w[d])
#define LCE__FEM_EDGES() \
    (LCE__FEM_EDGE1(LCE__E01, 0, 1, 0), LCE__FEM_EDGE1(LCE__E02, 0, 2, 1), LCE__FEM_EDGE1(LCE__E04, 0, 4, 2), \
     LCE__FEM_EDGE1(LCE__E13, 1, 3, 1), LCE__FEM_EDGE1(LCE__E15, 1, 5, 2), LCE__FEM_EDGE1(LCE__E23, 2, 3, 0), \
     LCE__FEM_EDGE1(LCE__E26, 2, 6, 2), LCE__FEM_EDGE1(LCE__E45, 4, 5, 0), LCE__FEM_EDGE1(LCE__E46, 4, 6, 1), \
     LCE__FEM_EDGE1(LCE__E37, 3, 7, 2), LCE__FEM_EDGE1(LCE__E57, 5, 7, 1), LCE__FEM_EDGE1(LCE__E67, 6, 7, 0))
/* edge sums Q (sum of P e_d over the edge's tets) to corner forces Fc = sum over the corner's
   edges of V0 w_d Q (+ at the tail, - at the head), in edge order; T = double or lce__v2 */
#define LCE__FEM_SCATTER(T, Q, w, V0, Fc) do { \
    const T sx_ = (V0) * w[0], sy_ = (V0) * w[1], sz_ = (V0) * w[2]; \
    int r_; \
    for (r_ = 0; r_ < 3; r_++) { \
        const T a01 = Q[LCE__E01][r_] * sx_, a02 = Q[LCE__E02][r_] * sy_, a04 = Q[LCE__E04][r_] * sz_; \
        const T a13 = Q[LCE__E13][r_] * sy_, a15 = Q[LCE__E15][r_] * sz_, a23 = Q[LCE__E23][r_] * sx_; \
        const T a26 = Q[LCE__E26][r_] * sz_, a45 = Q[LCE__E45][r_] * sx_, a46 = Q[LCE__E46][r_] * sy_; \
        const T a37 = Q[LCE__E37][r_] * sz_, a57 = Q[LCE__E57][r_] * sy_, a67 = Q[LCE__E67][r_] * sx_; \
        Fc[0][r_] = a01 + a02 + a04; Fc[1][r_] = -a01 + a13 + a15; Fc[2][r_] = -a02 + a23 + a26; \
        Fc[4][r_] = -a04 + a45 + a46; Fc[3][r_] = -a13 - a23 + a37; Fc[5][r_] = -a15 - a45 + a57; \
        Fc[6][r_] = -a26 - a46 + a67; Fc[7][r_] = -a37 - a57 - a67; \
    } } while (0)
LCE__FEM_INLINE void lce__fem_edges(const double U[8][3], const double w[3], const double *Fb,
                                    double e[12][3])
{
    LCE__FEM_EDGES();
}
/* Fc = the corner forces of the edge sums Q (overwritten) */
LCE__FEM_INLINE void lce__fem_edge_scatter(double Q[12][3], const double w[3], double V0, double Fc[8][3])
{
    LCE__FEM_SCATTER(double, Q, w, V0, Fc);
}

/* NH / NH-spont tet from its edge columns X, Y, Z (F = [X Y Z]): cof F = [Y x Z, Z x X,
   X x Y], J = X . (Y x Z), I1 = tr(F G F^T), (F G) e_d = a F e_d + b n0_d (F n0) (= g_d F e_d
   when n0 is on an axis). Phase 1 computes cof, J, I1 (and F n0); phase 3 adds
   P e_d = c2 (F G) e_d + sc cof F e_d to the edge sums QX, QY, QZ (bit d of `set`: the tet is
   the first of edge column d, so Q = instead of +=). One text for both element types T:
   double (one cuboid) and the two-lane lce__v2 (two cuboids), so the lanes do exactly the
   scalar kernel's operations in its order. */
#define LCE__FEM_DEFINE_NH_TET(T, TET1, TET3) \
LCE__FEM_INLINE void TET1(const lce__fem_law *K, const T *X, const T *Y, const T *Z, T C[3][3], \
                          T *J, T *I1, T Fn[3]) \
{ \
    C[0][0] = Y[1] * Z[2] - Y[2] * Z[1]; C[0][1] = Y[2] * Z[0] - Y[0] * Z[2]; C[0][2] = Y[0] * Z[1] - Y[1] * Z[0]; \
    C[1][0] = Z[1] * X[2] - Z[2] * X[1]; C[1][1] = Z[2] * X[0] - Z[0] * X[2]; C[1][2] = Z[0] * X[1] - Z[1] * X[0]; \
    C[2][0] = X[1] * Y[2] - X[2] * Y[1]; C[2][1] = X[2] * Y[0] - X[0] * Y[2]; C[2][2] = X[0] * Y[1] - X[1] * Y[0]; \
    *J = X[0] * C[0][0] + X[1] * C[0][1] + X[2] * C[0][2]; \
    if (K->diag) { \
        *I1 = K->g[0] * (X[0] * X[0] + X[1] * X[1] + X[2] * X[2]) + \
              K->g[1] * (Y[0] * Y[0] + Y[1] * Y[1] + Y[2] * Y[2]) + \
              K->g[2] * (Z[0] * Z[0] + Z[1] * Z[1] + Z[2] * Z[2]); \
    } else { \
        Fn[0] = X[0] * K->n0[0] + Y[0] * K->n0[1] + Z[0] * K->n0[2]; \
        Fn[1] = X[1] * K->n0[0] + Y[1] * K->n0[1] + Z[1] * K->n0[2]; \
        Fn[2] = X[2] * K->n0[0] + Y[2] * K->n0[1] + Z[2] * K->n0[2]; \
        *I1 = K->a * (X[0] * X[0] + X[1] * X[1] + X[2] * X[2] + Y[0] * Y[0] + Y[1] * Y[1] + Y[2] * Y[2] + \
                      Z[0] * Z[0] + Z[1] * Z[1] + Z[2] * Z[2]) + \
              K->b * (Fn[0] * Fn[0] + Fn[1] * Fn[1] + Fn[2] * Fn[2]); \
    } \
} \
LCE__FEM_INLINE void TET3(const lce__fem_law *K, const T *X, const T *Y, const T *Z, const T C[3][3], \
                          const T Fn[3], T c2, T sc, T *QX, T *QY, T *QZ, int set) \
{ \
    T px[3], py[3], pz[3]; \
    int r; \
    if (K->diag) { \
        const T sx = c2 * K->g[0], sy = c2 * K->g[1], sz = c2 * K->g[2]; \
        for (r = 0; r < 3; r++) { \
            px[r] = sx * X[r] + sc * C[0][r]; \
            py[r] = sy * Y[r] + sc * C[1][r]; \
            pz[r] = sz * Z[r] + sc * C[2][r]; \
        } \
    } else { \
        const T s = c2 * K->a, tx = c2 * K->b * K->n0[0], ty = c2 * K->b * K->n0[1], tz = c2 * K->b * K->n0[2]; \
        for (r = 0; r < 3; r++) { \
            px[r] = s * X[r] + tx * Fn[r] + sc * C[0][r]; \
            py[r] = s * Y[r] + ty * Fn[r] + sc * C[1][r]; \
            pz[r] = s * Z[r] + tz * Fn[r] + sc * C[2][r]; \
        } \
    } \
    for (r = 0; r < 3; r++) { \
        if (set & 1) QX[r] = px[r]; else QX[r] += px[r]; \
        if (set & 2) QY[r] = py[r]; else QY[r] += py[r]; \
        if (set & 4) QZ[r] = pz[r]; else QZ[r] += pz[r]; \
    } \
}
LCE__FEM_DEFINE_NH_TET(double, lce__fem_nh_tet1, lce__fem_nh_tet3)

/* NH / NH-spont cuboid: the six tets (phases: cof, J, I1; J^-1/3; stress into edge sums).
   W = mu/2 J^-2/3 I1 (+ B/2 (J-1)^2 per element), P = mu J^-2/3 F G + (B p - mu J^-2/3 I1 /
   (3J)) cof F, 1/J = (J^-1/3)^3. Returns the first tet (0..5) with J <= 0 or NaN (J in *Jbad),
   or -1; adds the energy to *E and, if Fc, the corner forces. */
LCE__FEM_INLINE int lce__fem_cell_nh(const lce__fem_law *K, const double U[8][3], const double w[3],
                                     const double *Fb, const double *JL, double V0, double Fc[8][3],
                                     double *E, double *Jbad)
{
    double e[12][3], Q[12][3], C[6][3][3], J[6], I1[6], cj[6], Fn[6][3], Es = 0;
    int p, bad = 0;
    lce__fem_edges(U, w, Fb, e);
#define LCE__T1(p, x, y, z) lce__fem_nh_tet1(K, e[x], e[y], e[z], C[p], &J[p], &I1[p], Fn[p])
    LCE__T1(0, LCE__E01, LCE__E13, LCE__E37); LCE__T1(1, LCE__E01, LCE__E57, LCE__E15);
    LCE__T1(2, LCE__E23, LCE__E02, LCE__E37); LCE__T1(3, LCE__E67, LCE__E02, LCE__E26);
    LCE__T1(4, LCE__E45, LCE__E57, LCE__E04); LCE__T1(5, LCE__E67, LCE__E46, LCE__E04);
#undef LCE__T1
    for (p = 0; p < 6; p++) bad |= !(J[p] > 0);
    if (bad) {
        for (p = 0; p < 6; p++) if (!(J[p] > 0)) { *Jbad = J[p]; return p; }
    }
    for (p = 0; p < 6; p++) cj[p] = lce__fem_invcbrt(J[p]);
    if (Fc) memset(Q, 0, sizeof Q);
    {
        /* nodal mode: pressure B (mean nodal J of the 4 vertices - 1); the energy
           B/2 (Jn - 1)^2 is summed over nodes (lce_fem_forces) */
        const double j07 = JL[0] + JL[7];
        double c2[6], sc[6];
        for (p = 0; p < 6; p++) {
            const int *cc = lce__fem_lc[p];
            const double c = cj[p], Jm = J[p] - 1.0;
            const double Jn = 0.25 * (j07 + JL[cc[1]] + JL[cc[2]]) - 1.0;
            const double Jp = !K->nodal ? Jm : K->be == 0 ? Jn : (1.0 - K->be) * Jn + K->be * Jm;
            c2[p] = K->mu * c * c;
            sc[p] = K->B * Jp - c2[p] * I1[p] * (c * c * c) * (1.0 / 3.0);
            Es += 0.5 * c2[p] * I1[p] + (K->wel == 0 ? 0.0 : 0.5 * K->wel * K->B * Jm * Jm);
        }
        *E += V0 * Es;
        if (!Fc) return -1;
#define LCE__T3(p, x, y, z) lce__fem_nh_tet3(K, e[x], e[y], e[z], (const double (*)[3])C[p], Fn[p], c2[p], sc[p], Q[x], Q[y], Q[z], 0)
        LCE__T3(0, LCE__E01, LCE__E13, LCE__E37); LCE__T3(1, LCE__E01, LCE__E57, LCE__E15);
        LCE__T3(2, LCE__E23, LCE__E02, LCE__E37); LCE__T3(3, LCE__E67, LCE__E02, LCE__E26);
        LCE__T3(4, LCE__E45, LCE__E57, LCE__E04); LCE__T3(5, LCE__E67, LCE__E46, LCE__E04);
#undef LCE__T3
    }
    lce__fem_edge_scatter(Q, w, V0, Fc);
    return -1;
}

#if defined(__GNUC__) && !defined(LCE_FEM_NO_VECTOR)
/* Two cuboids (i, i+1) of a row at once, one per lane of a 2-double GNU C vector (SSE2 on
   x86-64, NEON on arm64; other compilers use the scalar kernel only). Every lane does exactly
   the operations of lce__fem_cell_nh in the same order, and the cells are added to E and f in
   the same order as the scalar loop, so the result is identical to it (tested). */
#define LCE__FEM_V2 1
typedef double lce__v2 __attribute__((vector_size(16)));
/* tests set this to 1 to force the scalar NH kernel */
static int lce__fem_scalar_only = 0;
LCE__FEM_INLINE lce__v2 lce__v2_make(double a, double b)
{
    lce__v2 v = {a, b};
    return v;
}

LCE__FEM_DEFINE_NH_TET(lce__v2, lce__fem_nh_tet1_v2, lce__fem_nh_tet3_v2)

/* the pair (i, i+1), i + 1 < nx: 1 if done (energies to *E, forces to f), 0 if some tet has
   J <= 0 or a non-finite energy (nothing written: the scalar path then reports it) */
static int lce__fem_pair_nh(const lce_fem_t *fem, const lce__fem_law *K, const double *u, double *f,
                            int i, int j, const long off[4], const double ih[3], double V0, double *E)
{
    const double *Fb = fem->Fbar;
    long nd[2][8];
    lce__v2 U[8][3], JL[8], w[3], e[12][3], Q[12][3], C[6][3][3], J[6], I1[6], cj[6], Fn[6][3], c2[6], sc[6];
    lce__v2 Fc[8][3], Es = {0, 0}, j07;
    int l, c, p, ok = 1;
    {
        /* gather each lane into scalars, then pack (writing single lanes of a vector in memory
           stalls store forwarding) */
        double Us[2][8][3], Js[2][8], ws[2][2];
        for (l = 0; l < 2; l++) {
            const int ii = i + l, ip = ii + 1 == fem->nx ? 0 : ii + 1, s = lce__fem_start(fem, ii, j);
            for (c = 0; c < 8; c++) {
                const int g = c ^ s;
                const long n = ((g & 1) ? ip : ii) + off[g >> 1];
                nd[l][c] = n;
                Us[l][c][0] = u[3 * n]; Us[l][c][1] = u[3 * n + 1]; Us[l][c][2] = u[3 * n + 2];
                Js[l][c] = K->nodal ? K->Jn[n] : 0.0;
            }
            ws[l][0] = (s & 1) ? -ih[0] : ih[0];
            ws[l][1] = (s & 2) ? -ih[1] : ih[1];
        }
        for (c = 0; c < 8; c++) {
            U[c][0] = lce__v2_make(Us[0][c][0], Us[1][c][0]);
            U[c][1] = lce__v2_make(Us[0][c][1], Us[1][c][1]);
            U[c][2] = lce__v2_make(Us[0][c][2], Us[1][c][2]);
            JL[c] = lce__v2_make(Js[0][c], Js[1][c]);
        }
        w[0] = lce__v2_make(ws[0][0], ws[1][0]);
        w[1] = lce__v2_make(ws[0][1], ws[1][1]);
        w[2] = lce__v2_make(ih[2], ih[2]);
    }
    LCE__FEM_EDGES();
#define LCE__T1(p, x, y, z) lce__fem_nh_tet1_v2(K, e[x], e[y], e[z], C[p], &J[p], &I1[p], Fn[p])
    LCE__T1(0, LCE__E01, LCE__E13, LCE__E37); LCE__T1(1, LCE__E01, LCE__E57, LCE__E15);
    LCE__T1(2, LCE__E23, LCE__E02, LCE__E37); LCE__T1(3, LCE__E67, LCE__E02, LCE__E26);
    LCE__T1(4, LCE__E45, LCE__E57, LCE__E04); LCE__T1(5, LCE__E67, LCE__E46, LCE__E04);
#undef LCE__T1
    for (p = 0; p < 6; p++)
        for (l = 0; l < 2; l++) {
            if (!(J[p][l] > 0)) return 0;
            if (!(fabs(J[p][l] - 1.0) <= 0.25)) ok = 0;
        }
    if (ok)
        for (p = 0; p < 6; p++) { /* lce__fem_invcbrt, both lanes in its series range */
            const lce__v2 x = J[p], d = x - 1.0;
            lce__v2 y = 1.0 + d * (-1.0 / 3.0 + d * (2.0 / 9.0 + d * (-14.0 / 81.0))), r;
            r = 1.0 - x * (y * y) * y;
            y = y + y * r * (1.0 / 3.0 + r * (2.0 / 9.0));
            r = 1.0 - x * (y * y) * y;
            cj[p] = y + y * r * (1.0 / 3.0 + r * (2.0 / 9.0));
        }
    else
        for (p = 0; p < 6; p++) { cj[p][0] = lce__fem_invcbrt(J[p][0]); cj[p][1] = lce__fem_invcbrt(J[p][1]); }
    j07 = JL[0] + JL[7];
    for (p = 0; p < 6; p++) {
        const int *cc = lce__fem_lc[p];
        const lce__v2 c = cj[p], Jm = J[p] - 1.0;
        const lce__v2 Jn = 0.25 * (j07 + JL[cc[1]] + JL[cc[2]]) - 1.0;
        const lce__v2 Jp = !K->nodal ? Jm : K->be == 0 ? Jn : (1.0 - K->be) * Jn + K->be * Jm;
        c2[p] = K->mu * c * c;
        sc[p] = K->B * Jp - c2[p] * I1[p] * (c * c * c) * (1.0 / 3.0);
        if (K->wel == 0) Es += 0.5 * c2[p] * I1[p] + 0.0;
        else Es += 0.5 * c2[p] * I1[p] + 0.5 * K->wel * K->B * Jm * Jm;
    }
    if (!(Es[0] - Es[0] == 0) || !(Es[1] - Es[1] == 0)) return 0;
    *E += V0 * Es[0];
    *E += V0 * Es[1];
    if (!f) return 1;
#define LCE__T3(p, x, y, z, set) lce__fem_nh_tet3_v2(K, e[x], e[y], e[z], (const lce__v2 (*)[3])C[p], Fn[p], c2[p], sc[p], Q[x], Q[y], Q[z], set)
    LCE__T3(0, LCE__E01, LCE__E13, LCE__E37, 7); LCE__T3(1, LCE__E01, LCE__E57, LCE__E15, 6);
    LCE__T3(2, LCE__E23, LCE__E02, LCE__E37, 3); LCE__T3(3, LCE__E67, LCE__E02, LCE__E26, 5);
    LCE__T3(4, LCE__E45, LCE__E57, LCE__E04, 5); LCE__T3(5, LCE__E67, LCE__E46, LCE__E04, 2);
#undef LCE__T3
    LCE__FEM_SCATTER(lce__v2, Q, w, V0, Fc);
    for (l = 0; l < 2; l++)
        for (c = 0; c < 8; c++) {
            const long n = nd[l][c];
            f[3 * n] += Fc[c][0][l]; f[3 * n + 1] += Fc[c][1][l]; f[3 * n + 2] += Fc[c][2][l];
        }
    return 1;
}
#endif

/* W_NI cuboid: the six tets in three phases (F, M and its invariants; the eigenvalue; energy and
   stress) so their long dependency chains overlap. Returns -1, or the first failing tet p with
   its J and the reason (1 inverted, 2 non-finite) in *Jbad, *why; adds V0 W to *E and, if Fc,
   writes the corner forces. */
static int lce__fem_cell_ni(const lce__fem_law *K, const double U[8][3], const double w[3],
                            const double *Fb, const double *JL, double V0, double Fc[8][3],
                            double *E, double *Jbad, int *why)
{
    double e[12][3], Q[12][3];
    lce__fem_ni_st S[6];
    int p, d;
    lce__fem_edges(U, w, Fb, e);
    for (p = 0; p < 6; p++) {
        const double *X = e[lce__fem_tcol[p][0]], *Y = e[lce__fem_tcol[p][1]], *Z = e[lce__fem_tcol[p][2]];
        double *F = S[p].F;
        int rp;
        F[0] = X[0]; F[1] = Y[0]; F[2] = Z[0];
        F[3] = X[1]; F[4] = Y[1]; F[5] = Z[1];
        F[6] = X[2]; F[7] = Y[2]; F[8] = Z[2];
        rp = lce__fem_ni_1(K, &S[p]);
        if (rp) { *Jbad = S[p].J; *why = rp; return p; }
    }
    for (p = 0; p < 6; p++) lce__fem_ni_2(&S[p]);
    if (Fc) memset(Q, 0, sizeof Q);
    for (p = 0; p < 6; p++) {
        const int *cc = lce__fem_lc[p];
        const double Ja = K->nodal ? 0.25 * (JL[0] + JL[cc[1]] + JL[cc[2]] + JL[7]) : 0.0;
        double W = 0, P[9];
        if (lce__fem_ni_3(K, &S[p], Ja, &W, P)) { *Jbad = S[p].J; *why = 2; return p; }
        *E += V0 * W;
        if (!Fc) continue;
        for (d = 0; d < 3; d++) {
            double *Qd = Q[lce__fem_tcol[p][d]];
            Qd[0] += P[d]; Qd[1] += P[3 + d]; Qd[2] += P[6 + d];
        }
    }
    if (Fc) lce__fem_edge_scatter(Q, w, V0, Fc);
    return -1;
}

/* Any other law (tables, user laws) through lce_law_pk1, tet by tet along its path; with the
   nodal volumetric term the element's B/2 (J-1)^2 is swapped for the nodal one. Same contract
   as lce__fem_cell_ni (why = 3: another error of the law, e.g. a table's LCE_ERR_RANGE);
   corner forces are added to Fc. */
static int lce__fem_cell_law(const lce__fem_law *K, const double U[8][3], const double w[3],
                             const double *Fb, const double *JL, double V0, double Fc[8][3],
                             double *E, double *Jbad, int *why)
{
    int p, a, d;
    for (p = 0; p < 6; p++) {
        const int *cc = lce__fem_lc[p], *dd = lce__fem_perm[p];
        double F[9], P[9], W = 0, J = 1, q[3][3];
        lce_result lr;
        /* F e_d = Fbar e_d + (u_end - u_begin) sign/h along each step of the path */
        for (a = 0; a < 3; a++) {
            const int dc = dd[a], c0 = cc[a], c1 = cc[a + 1];
            const double wd = w[dc];
            F[dc] = Fb[dc] + (U[c1][0] - U[c0][0]) * wd;
            F[3 + dc] = Fb[3 + dc] + (U[c1][1] - U[c0][1]) * wd;
            F[6 + dc] = Fb[6 + dc] + (U[c1][2] - U[c0][2]) * wd;
        }
        lr = lce_law_pk1(K->m, F, &W, Fc ? P : NULL, NULL);
        if (lr != LCE_OK || !(W - W == 0)) {
            *Jbad = lce_m3_det(F);
            *why = lr == LCE_ERR_INVERTED ? 1 : (lr == LCE_ERR_NAN || lr == LCE_OK) ? 2 : 3;
            return p;
        }
        if (K->nodal) {
            /* swap (1 - beta) of the element's B/2 (J-1)^2 for the nodal one:
               W - (1 - beta) B/2 (J-1)^2, P + (1 - beta) B (Ja - J) cof F */
            double Cf[9], Ja = 0.25 * (JL[cc[0]] + JL[cc[1]] + JL[cc[2]] + JL[cc[3]]);
            J = lce_m3_det(F);
            W -= 0.5 * K->bn * (J - 1) * (J - 1);
            if (Fc) {
                int q2;
                lce_m3_cof(Cf, F);
                for (q2 = 0; q2 < 9; q2++) P[q2] += K->bn * (Ja - J) * Cf[q2];
            }
        }
        *E += V0 * W;
        if (!Fc) continue;
        /* q_a = V0 P e_{d_a} sign/h; f = q1, q2-q1, q3-q2, -q3 along the path */
        for (a = 0; a < 3; a++) {
            const double wd = V0 * w[dd[a]];
            q[a][0] = P[dd[a]] * wd; q[a][1] = P[3 + dd[a]] * wd; q[a][2] = P[6 + dd[a]] * wd;
        }
        for (d = 0; d < 3; d++) {
            Fc[cc[0]][d] += q[0][d];
            Fc[cc[1]][d] += q[1][d] - q[0][d];
            Fc[cc[2]][d] += q[2][d] - q[1][d];
            Fc[cc[3]][d] -= q[2][d];
        }
    }
    return -1;
}

/* one row of cuboids (j, k): energies and (if f) forces */
static void lce__fem_row(const lce_fem_t *fem, const lce__fem_law *K, const double *u, double *f,
                         int r)
{
    const int j = fem->rows[2 * r], k = fem->rows[2 * r + 1], nx = fem->nx, ny = fem->ny;
    const int jp = j + 1 == ny ? 0 : j + 1;
    const double V0 = fem->h[0] * fem->h[1] * fem->h[2] / 6.0;
    const double ih[3] = {1.0 / fem->h[0], 1.0 / fem->h[1], 1.0 / fem->h[2]};
    const double *Fb = fem->Fbar;
    long off[4];
    double E = 0, badJ = 0;
    long bad = -1;
    int badr = 0, i, c;
    off[0] = (long)nx * (j + (long)ny * k);
    off[1] = (long)nx * (jp + (long)ny * k);
    off[2] = (long)nx * (j + (long)ny * (k + 1));
    off[3] = (long)nx * (jp + (long)ny * (k + 1));
    for (i = 0; i < nx; i++) {
        const int ip = i + 1 == nx ? 0 : i + 1;
        const int s = lce__fem_start(fem, i, j);
        long nd[8];
        double U[8][3], Fc[8][3], w[3], JL[8];
#ifdef LCE__FEM_V2
        if (K->fast && i + 1 < nx && !lce__fem_scalar_only && lce__fem_pair_nh(fem, K, u, f, i, j, off, ih, V0, &E)) {
            i++;
            continue;
        }
#endif
        /* gather in the start corner's frame: local corner c is global corner c ^ s */
        for (c = 0; c < 8; c++) {
            int g = c ^ s;
            long n = ((g & 1) ? ip : i) + off[g >> 1];
            nd[c] = n;
            U[c][0] = u[3 * n]; U[c][1] = u[3 * n + 1]; U[c][2] = u[3 * n + 2];
            Fc[c][0] = Fc[c][1] = Fc[c][2] = 0;
            JL[c] = K->nodal ? K->Jn[n] : 0.0;
        }
        /* difference quotient weight of a step along d: sign / h (a path leaves its start
           corner, so it runs towards -x where sx = 1) */
        w[0] = (s & 1) ? -ih[0] : ih[0];
        w[1] = (s & 2) ? -ih[1] : ih[1];
        w[2] = ih[2];
        if (K->fast) {
            double Jb = 0, E0 = E;
            int pb = lce__fem_cell_nh(K, (const double (*)[3])U, w, Fb, JL, V0, f ? Fc : NULL, &E, &Jb);
            if (pb >= 0) {
                if (bad < 0) { bad = 6 * (i + (long)nx * (j + (long)ny * k)) + pb; badJ = Jb; badr = Jb != Jb ? 2 : 1; }
                E = E0;
                continue;
            }
            if (!(E - E == 0) && bad < 0) { /* non-finite energy: name the first such tet */
                bad = 6 * (i + (long)nx * (j + (long)ny * k)); badJ = 1; badr = 2;
            }
        } else {
            double Jb = 0;
            int why = 0;
            const int pb = K->ni ? lce__fem_cell_ni(K, (const double (*)[3])U, w, Fb, JL, V0, f ? Fc : NULL, &E, &Jb, &why)
                                 : lce__fem_cell_law(K, (const double (*)[3])U, w, Fb, JL, V0, f ? Fc : NULL, &E, &Jb, &why);
            if (pb >= 0) {
                if (bad < 0) { bad = 6 * (i + (long)nx * (j + (long)ny * k)) + pb; badJ = Jb; badr = why; }
                continue;
            }
        }
        if (f)
            for (c = 0; c < 8; c++) {
                long n = nd[c];
                f[3 * n] += Fc[c][0]; f[3 * n + 1] += Fc[c][1]; f[3 * n + 2] += Fc[c][2];
            }
    }
    fem->row_E[r] = E;
    fem->row_bad[r] = bad;
    fem->row_badJ[r] = badJ;
    fem->row_badr[r] = badr;
}

#ifdef LCE__FEM_V2
/* nodal volumes of the pair of cuboids (i, i+1), i + 1 < nx, lane by lane as the scalar loop */
static void lce__fem_pair_vol(const lce_fem_t *fem, const double *u, double *Vn, int i, int j,
                              const long off[4], const double ih[3], double V4)
{
    const double *Fb = fem->Fbar;
    long nd[2][8];
    double Us[2][8][3], ws[2][2];
    lce__v2 U[8][3], w[3], e[12][3], vt[6], Vc[8];
    int l, c;
    for (l = 0; l < 2; l++) {
        const int ii = i + l, ip = ii + 1 == fem->nx ? 0 : ii + 1, s = lce__fem_start(fem, ii, j);
        for (c = 0; c < 8; c++) {
            const int g = c ^ s;
            const long n = ((g & 1) ? ip : ii) + off[g >> 1];
            nd[l][c] = n;
            Us[l][c][0] = u[3 * n]; Us[l][c][1] = u[3 * n + 1]; Us[l][c][2] = u[3 * n + 2];
        }
        ws[l][0] = (s & 1) ? -ih[0] : ih[0];
        ws[l][1] = (s & 2) ? -ih[1] : ih[1];
    }
    for (c = 0; c < 8; c++) {
        U[c][0] = lce__v2_make(Us[0][c][0], Us[1][c][0]);
        U[c][1] = lce__v2_make(Us[0][c][1], Us[1][c][1]);
        U[c][2] = lce__v2_make(Us[0][c][2], Us[1][c][2]);
    }
    w[0] = lce__v2_make(ws[0][0], ws[1][0]);
    w[1] = lce__v2_make(ws[0][1], ws[1][1]);
    w[2] = lce__v2_make(ih[2], ih[2]);
    LCE__FEM_EDGES();
#define LCE__DET(x, y, z) (e[x][0] * (e[y][1] * e[z][2] - e[y][2] * e[z][1]) + \
                           e[x][1] * (e[y][2] * e[z][0] - e[y][0] * e[z][2]) + \
                           e[x][2] * (e[y][0] * e[z][1] - e[y][1] * e[z][0]))
    vt[0] = V4 * LCE__DET(LCE__E01, LCE__E13, LCE__E37);
    vt[1] = V4 * LCE__DET(LCE__E01, LCE__E57, LCE__E15);
    vt[2] = V4 * LCE__DET(LCE__E23, LCE__E02, LCE__E37);
    vt[3] = V4 * LCE__DET(LCE__E67, LCE__E02, LCE__E26);
    vt[4] = V4 * LCE__DET(LCE__E45, LCE__E57, LCE__E04);
    vt[5] = V4 * LCE__DET(LCE__E67, LCE__E46, LCE__E04);
#undef LCE__DET
    Vc[1] = vt[0] + vt[1]; Vc[2] = vt[2] + vt[3]; Vc[4] = vt[4] + vt[5];
    Vc[3] = vt[0] + vt[2]; Vc[5] = vt[1] + vt[4]; Vc[6] = vt[3] + vt[5];
    Vc[0] = Vc[7] = Vc[1] + Vc[2] + Vc[4];
    for (l = 0; l < 2; l++)
        for (c = 0; c < 8; c++) Vn[nd[l][c]] += Vc[c][l];
}
#endif

/* nodal volumes: V_node = sum over its tets of V_t / 4 (same rows and colours as the forces) */
static void lce__fem_row_vol(const lce_fem_t *fem, const double *u, double *Vn, int r)
{
    const int j = fem->rows[2 * r], k = fem->rows[2 * r + 1], nx = fem->nx, ny = fem->ny;
    const int jp = j + 1 == ny ? 0 : j + 1;
    const double V4 = fem->h[0] * fem->h[1] * fem->h[2] / 24.0;
    const double ih[3] = {1.0 / fem->h[0], 1.0 / fem->h[1], 1.0 / fem->h[2]};
    const double *Fb = fem->Fbar;
    long off[4];
    int i, c;
    off[0] = (long)nx * (j + (long)ny * k);
    off[1] = (long)nx * (jp + (long)ny * k);
    off[2] = (long)nx * (j + (long)ny * (k + 1));
    off[3] = (long)nx * (jp + (long)ny * (k + 1));
    for (i = 0; i < nx; i++) {
        const int ip = i + 1 == nx ? 0 : i + 1;
        const int s = lce__fem_start(fem, i, j);
        long nd[8];
        double U[8][3], Vc[8], w[3];
#ifdef LCE__FEM_V2
        if (i + 1 < nx && !lce__fem_scalar_only) {
            lce__fem_pair_vol(fem, u, Vn, i, j, off, ih, V4);
            i++;
            continue;
        }
#endif
        for (c = 0; c < 8; c++) {
            int g = c ^ s;
            long n = ((g & 1) ? ip : i) + off[g >> 1];
            nd[c] = n;
            U[c][0] = u[3 * n]; U[c][1] = u[3 * n + 1]; U[c][2] = u[3 * n + 2];
            Vc[c] = 0;
        }
        w[0] = (s & 1) ? -ih[0] : ih[0];
        w[1] = (s & 2) ? -ih[1] : ih[1];
        w[2] = ih[2];
        {
            /* V_t / 4 = V0 J / 4 to the four vertices: corners 0 and 7 are in all six tets,
               1 (2, 4) in tets 0, 1 (2, 3; 4, 5), 3 (5, 6) in tets 0, 2 (1, 4; 3, 5) */
            double e[12][3], vt[6];
            lce__fem_edges((const double (*)[3])U, w, Fb, e);
#define LCE__DET(x, y, z) (e[x][0] * (e[y][1] * e[z][2] - e[y][2] * e[z][1]) + \
                           e[x][1] * (e[y][2] * e[z][0] - e[y][0] * e[z][2]) + \
                           e[x][2] * (e[y][0] * e[z][1] - e[y][1] * e[z][0]))
            vt[0] = V4 * LCE__DET(LCE__E01, LCE__E13, LCE__E37);
            vt[1] = V4 * LCE__DET(LCE__E01, LCE__E57, LCE__E15);
            vt[2] = V4 * LCE__DET(LCE__E23, LCE__E02, LCE__E37);
            vt[3] = V4 * LCE__DET(LCE__E67, LCE__E02, LCE__E26);
            vt[4] = V4 * LCE__DET(LCE__E45, LCE__E57, LCE__E04);
            vt[5] = V4 * LCE__DET(LCE__E67, LCE__E46, LCE__E04);
#undef LCE__DET
            Vc[1] = vt[0] + vt[1]; Vc[2] = vt[2] + vt[3]; Vc[4] = vt[4] + vt[5];
            Vc[3] = vt[0] + vt[2]; Vc[5] = vt[1] + vt[4]; Vc[6] = vt[3] + vt[5];
            Vc[0] = Vc[7] = Vc[1] + Vc[2] + Vc[4];
        }
        for (c = 0; c < 8; c++) Vn[nd[c]] += Vc[c];
    }
}

/* ---- 8.2b self-contact of the free surface -------------------------------------------------
   WHY. Past the Biot point the free surface folds into a crease, and nothing in the energy keeps
     the two sides of the fold apart: on 60 x 1 x 61 nodes at lambda_s = 2.42 they pass through
     each other by ~6 h (docs/VALIDATION.md), which lowers the energy more the finer the mesh.
   WHAT. E_c = k/2 sum_a |p_a - q_a|^2 over the top nodes a behind the surface: q_a the closest
     point (face, edge or vertex) of the top triangles that touch neither a nor its neighbours,
     within d_max = min(hx, hy, hz) of p_a, and "behind" when p_a - q_a points against the normal
     of the triangle attaining q_a (the sum of their normals when several do: an edge or a
     vertex). The distance to the closest point is continuous as q moves across edges, so the
     energy is continuous (a face-only projection left jumps that drove damped dynamics into a
     limit cycle); dE/dp_a = k (p_a - q), dE/dx_i = -w_i k (p_a - q) for the triangle's vertices
     with q = sum w_i x_i (q is a minimiser: its own variation drops out). Leaving out the
     neighbours' triangles keeps a flat surface free of contacts (the nearest others are 2 h
     away); a fold's sides still meet at its tip. k = kappa (B + 4 mu_eff/3) hx hy / hz: kappa
     times a top node's share of its elements' stiffness, so kappa = 0.5 leaves the explicit step
     stable, and a contact pressure p penetrates ~ (p/B) h / kappa. Deeper penetrations than
     d_max are not seen (a start already interpenetrated stays so).
   HOW. Deformed top positions p = Fbar X + u; periodic images by the lattice vectors Fbar (Lx, 0, 0)
     and Fbar (0, Ly, 0). The top triangles are the tets' faces: the top face of cuboid (i, j)
     split along the diagonal of its start corner's frame (local corners 4-7). They are binned by
     their bounding boxes (+ d_max) in lattice coordinates on a grid of about two cells; each node
     tests the triangles of its bin, the image nearest to it. Serial, in node order:
     deterministic and thread-count independent; O(nx ny) work and memory. */
/* barycentric weights w of the point of triangle (a, b, c) closest to p (face, edge or vertex;
   Ericson, Real-Time Collision Detection, 5.1.5) */
static void lce__tri_closest(const double p[3], const double a[3], const double b[3], const double c[3], double w[3])
{
    double ab[3], ac[3], ap[3], bp[3], cp[3], d1, d2, d3, d4, d5, d6, va, vb, vc, den, v, t;
    int q;
    for (q = 0; q < 3; q++) { ab[q] = b[q] - a[q]; ac[q] = c[q] - a[q]; ap[q] = p[q] - a[q]; bp[q] = p[q] - b[q]; cp[q] = p[q] - c[q]; }
    d1 = lce_v3_dot(ab, ap); d2 = lce_v3_dot(ac, ap);
    if (d1 <= 0 && d2 <= 0) { w[0] = 1; w[1] = w[2] = 0; return; }
    d3 = lce_v3_dot(ab, bp); d4 = lce_v3_dot(ac, bp);
    if (d3 >= 0 && d4 <= d3) { w[1] = 1; w[0] = w[2] = 0; return; }
    vc = d1 * d4 - d3 * d2;
    if (vc <= 0 && d1 >= 0 && d3 <= 0) { v = d1 / (d1 - d3); w[0] = 1 - v; w[1] = v; w[2] = 0; return; }
    d5 = lce_v3_dot(ab, cp); d6 = lce_v3_dot(ac, cp);
    if (d6 >= 0 && d5 <= d6) { w[2] = 1; w[0] = w[1] = 0; return; }
    vb = d5 * d2 - d1 * d6;
    if (vb <= 0 && d2 >= 0 && d6 <= 0) { t = d2 / (d2 - d6); w[0] = 1 - t; w[2] = t; w[1] = 0; return; }
    va = d3 * d6 - d5 * d4;
    if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) { t = (d4 - d3) / ((d4 - d3) + (d5 - d6)); w[1] = 1 - t; w[2] = t; w[0] = 0; return; }
    den = 1 / (va + vb + vc);
    w[1] = vb * den; w[2] = vc * den; w[0] = 1 - w[1] - w[2];
}

static double lce__fem_mu_eff(const lce_material_t *m);
static double lce__fem_contact_k(const lce_fem_t *fem, const lce_material_t *m)
{
    return fem->contact * (m->bulk + 4.0 * lce__fem_mu_eff(m) / 3.0) * fem->h[0] * fem->h[1] / fem->h[2];
}

/* lattice coordinates (fractions of the periods) of an xy point: A = [a1 a2] (xy parts) */
static void lce__fem_lat(const double iA[4], const double p[3], double st[2])
{
    st[0] = iA[0] * p[0] + iA[1] * p[1];
    st[1] = iA[2] * p[0] + iA[3] * p[1];
}

/* the top triangles, fixed by the mesh: per triangle 3 x (top node, image bits: 1 +a1, 2 +a2),
   counter-clockwise seen from +z in the reference; the tets' top faces {4,5,7} and {4,6,7} of
   the start corner's frame (xy bits) */
static void lce__fem_top_tris(const lce_fem_t *fem, int *tv)
{
    const int nx = fem->nx, ny = fem->ny;
    long t;
    for (t = 0; t < 2 * (long)nx * ny; t++) {
        const int i = (int)((t / 2) % nx), j = (int)((t / 2) / nx), s0 = lce__fem_start(fem, i, j);
        int c[3], v;
        c[0] = s0; c[1] = (t & 1) ? (2 ^ s0) : (1 ^ s0); c[2] = 3 ^ s0;
        if (((c[1] & 1) - (c[0] & 1)) * (((c[2] >> 1) & 1) - ((c[0] >> 1) & 1)) -
            (((c[1] >> 1) & 1) - ((c[0] >> 1) & 1)) * ((c[2] & 1) - (c[0] & 1)) < 0) { v = c[1]; c[1] = c[2]; c[2] = v; }
        for (v = 0; v < 3; v++) {
            const int di = c[v] & 1, dj = (c[v] >> 1) & 1;
            tv[6 * t + 2 * v] = (i + di) % nx + nx * ((j + dj) % ny);
            tv[6 * t + 2 * v + 1] = (i + di >= nx ? 1 : 0) | (j + dj >= ny ? 2 : 0);
        }
    }
}

/* position of vertex v of triangle t (its image by the lattice vectors a1, a2 included) */
static void lce__fem_tri_vertex(const double *P, const int *tv, const double a1[3], const double a2[3], long t, int v,
                                double x[3])
{
    const int nd = tv[6 * t + 2 * v], im = tv[6 * t + 2 * v + 1];
    int q;
    for (q = 0; q < 3; q++) x[q] = P[3 * nd + q] + ((im & 1) ? a1[q] : 0) + ((im & 2) ? a2[q] : 0);
}

static lce_result lce__fem_contact(lce_fem_t *fem, const lce_material_t *m, const double *u, double *f, double *E)
{
    const int nx = fem->nx, ny = fem->ny, top = fem->nz - 1;
    const long nt = (long)nx * ny, ntri = 2 * nt, base = nt * top;
    const double k = lce__fem_contact_k(fem, m), dmax = fmin(fmin(fem->h[0], fem->h[1]), fem->h[2]);
    const int nbx = nx / 2 > 1 ? nx / 2 : 1, nby = ny / 2 > 1 ? ny / 2 : 1;
    const long nb = (long)nbx * nby;
    double a1[3], a2[3], iA[4], det, Ec = 0, depth = 0, *P;
    int *tv, *rb, *start, *item, q;
    long a, t, b, nitem = 0, nc = 0, need_i;
    for (q = 0; q < 3; q++) { a1[q] = fem->Fbar[3 * q] * fem->L[0]; a2[q] = fem->Fbar[3 * q + 1] * fem->L[1]; }
    det = a1[0] * a2[1] - a1[1] * a2[0];
    if (!(fabs(det) > 0)) return LCE_ERR_ARGS;
    iA[0] = a2[1] / det; iA[1] = -a2[0] / det; iA[2] = -a1[1] / det; iA[3] = a1[0] / det;
    /* scratch: positions (3 nt doubles); the triangles (6 ntri ints, built once), their bin
       ranges (4 ntri), bin starts (nb + 1) and the bins' items (grown as needed) */
    if (!fem->cbuf) {
        if (!(fem->cbuf = (double *)LCE_MALLOC((size_t)(3 * nt) * sizeof(double)))) return LCE_ERR_NOMEM;
    }
    need_i = 10 * ntri + nb + 1;
    if (!fem->cibuf) {
        if (!(fem->cibuf = (int *)LCE_MALLOC((size_t)need_i * sizeof(int)))) return LCE_ERR_NOMEM;
        fem->ncibuf = need_i;
        lce__fem_top_tris(fem, fem->cibuf);
    }
    P = fem->cbuf;
    for (a = 0; a < nt; a++) {
        double X[3];
        lce_fem_node_ref(fem, base + a, X);
        for (q = 0; q < 3; q++)
            P[3 * a + q] = fem->Fbar[3 * q] * X[0] + fem->Fbar[3 * q + 1] * X[1] + fem->Fbar[3 * q + 2] * X[2] + u[3 * (base + a) + q];
    }
    /* each triangle's bins: its lattice bounding box widened by dmax (bounded by the inverse's
       row norms), all bins when it spans a period; counted, then filled in triangle order */
    tv = fem->cibuf; rb = tv + 6 * ntri; start = rb + 4 * ntri;
    memset(start, 0, (size_t)(nb + 1) * sizeof(int));
    for (t = 0; t < ntri; t++) {
        double lo[2] = {1e300, 1e300}, hi[2] = {-1e300, -1e300};
        const double ms = dmax * (fabs(iA[0]) + fabs(iA[1])), mt = dmax * (fabs(iA[2]) + fabs(iA[3]));
        int v, *r = rb + 4 * t, bx, by;
        for (v = 0; v < 3; v++) {
            double pv[3], st[2];
            lce__fem_tri_vertex(P, tv, a1, a2, t, v, pv);
            lce__fem_lat(iA, pv, st);
            for (q = 0; q < 2; q++) { if (st[q] < lo[q]) lo[q] = st[q]; if (st[q] > hi[q]) hi[q] = st[q]; }
        }
        r[0] = (int)floor((lo[0] - ms) * nbx); r[1] = (int)floor((hi[0] + ms) * nbx);
        r[2] = (int)floor((lo[1] - mt) * nby); r[3] = (int)floor((hi[1] + mt) * nby);
        if (r[1] - r[0] >= nbx) { r[0] = 0; r[1] = nbx - 1; }
        if (r[3] - r[2] >= nby) { r[2] = 0; r[3] = nby - 1; }
        for (by = r[2]; by <= r[3]; by++)
            for (bx = r[0]; bx <= r[1]; bx++) start[((bx % nbx) + nbx) % nbx + (long)nbx * (((by % nby) + nby) % nby) + 1]++;
    }
    for (b = 0; b < nb; b++) start[b + 1] += start[b];
    nitem = start[nb];
    if (fem->ncibuf < need_i + nitem) {
        int *ni = (int *)LCE_MALLOC((size_t)(need_i + nitem) * sizeof(int));
        if (!ni) return LCE_ERR_NOMEM;
        memcpy(ni, fem->cibuf, (size_t)need_i * sizeof(int));
        LCE_FREE(fem->cibuf); fem->cibuf = ni; fem->ncibuf = need_i + nitem;
        tv = fem->cibuf; rb = tv + 6 * ntri; start = rb + 4 * ntri;
    }
    item = start + nb + 1;
    for (t = 0; t < ntri; t++) {
        const int *r = rb + 4 * t;
        int bx, by;
        for (by = r[2]; by <= r[3]; by++)
            for (bx = r[0]; bx <= r[1]; bx++) {
                b = ((bx % nbx) + nbx) % nbx + (long)nbx * (((by % nby) + nby) % nby);
                item[start[b]++] = (int)t;
            }
    }
    for (b = nb; b > 0; b--) start[b] = start[b - 1];  /* the fill advanced each start to the next */
    start[0] = 0;
    /* nodes against the triangles of their bin: the closest point q of the nearby surface
       (face, edge or vertex of the nearest triangle; the distance is continuous as q moves from
       one triangle to the next), penetrating when p_a - q points against the summed normals of
       the triangles that attain it (a pseudo-normal: on an edge or vertex several do) */
    for (a = 0; a < nt; a++) {
        const double *pa = P + 3 * a;
        double st[2], dbest = 1e300, d2, sgn = 0, bq[3] = {0, 0, 0}, bw[3] = {0, 0, 0};
        long b, it, bt = -1;
        const int ia = (int)(a % nx), ja = (int)(a / nx);
        int wx, wy;
        lce__fem_lat(iA, pa, st);
        wx = (int)floor(st[0] * nbx); wy = (int)floor(st[1] * nby);
        wx = ((wx % nbx) + nbx) % nbx; wy = ((wy % nby) + nby) % nby;
        b = wx + (long)nbx * wy;
        for (it = start[b]; it < start[b + 1]; it++) {
            const long tt = item[it];
            double pv[3][3], cst[2], e1[3], e2[3], N[3], A2, w[3], qp[3], dq[3], dd;
            int v, mi, mj;
            /* not the triangles touching a's neighbours (on a flat surface the nearest others are
               2 h away, beyond dmax): a fold's sides meet at most at its tip */
            for (v = 0; v < 3; v++) {
                const int nd = tv[6 * tt + 2 * v];
                int di = (nd % nx - ia) % nx, dj = (nd / nx - ja) % ny;
                if (di > nx / 2) di -= nx;
                if (di < -(nx / 2)) di += nx;
                if (dj > ny / 2) dj -= ny;
                if (dj < -(ny / 2)) dj += ny;
                if (di >= -1 && di <= 1 && dj >= -1 && dj <= 1) break;
            }
            if (v < 3) continue;
            for (v = 0; v < 3; v++) lce__fem_tri_vertex(P, tv, a1, a2, tt, v, pv[v]);
            /* the image of the triangle nearest to a */
            {
                double c[3], sh[3];
                for (q = 0; q < 3; q++) c[q] = (pv[0][q] + pv[1][q] + pv[2][q]) / 3 - pa[q];
                lce__fem_lat(iA, c, cst);
                mi = (int)floor(cst[0] + 0.5); mj = (int)floor(cst[1] + 0.5);
                for (q = 0; q < 3; q++) sh[q] = mi * a1[q] + mj * a2[q];
                for (v = 0; v < 3; v++) for (q = 0; q < 3; q++) pv[v][q] -= sh[q];
            }
            for (q = 0; q < 3; q++) { e1[q] = pv[1][q] - pv[0][q]; e2[q] = pv[2][q] - pv[0][q]; }
            lce_v3_cross(N, e1, e2);
            A2 = lce_v3_norm(N);
            if (!(A2 > 0)) continue;
            lce__tri_closest(pa, pv[0], pv[1], pv[2], w);
            for (q = 0; q < 3; q++) { qp[q] = w[0] * pv[0][q] + w[1] * pv[1][q] + w[2] * pv[2][q]; dq[q] = pa[q] - qp[q]; }
            dd = lce_v3_dot(dq, dq);
            if (dd > dmax * dmax) continue;
            if (bt >= 0 && dd > dbest * (1 + 1e-9) + 1e-300) continue;
            if (bt >= 0 && dd >= dbest * (1 - 1e-9)) {  /* a tie: the same point of the surface */
                sgn += lce_v3_dot(dq, N) / A2;
                continue;
            }
            bt = tt; dbest = dd; sgn = lce_v3_dot(dq, N) / A2;
            for (q = 0; q < 3; q++) { bq[q] = dq[q]; bw[q] = w[q]; }
        }
        if (bt < 0 || !(sgn < 0)) continue;
        d2 = dbest;
        nc++;
        if (sqrt(d2) > depth) depth = sqrt(d2);
        Ec += 0.5 * k * d2;
        if (f) {
            /* E = k/2 |p_a - q|^2, q = sum w_i x_i the closest point: dE/dp_a = k (p_a - q),
               dE/dx_i = -w_i k (p_a - q) (q is a minimiser: its own variation drops out) */
            int v;
            for (q = 0; q < 3; q++) {
                f[3 * (base + a) + q] -= k * bq[q];
                for (v = 0; v < 3; v++) f[3 * (base + tv[6 * bt + 2 * v]) + q] += k * bw[v] * bq[q];
            }
        }
    }
    fem->ncontact = nc;
    fem->contact_depth = depth;
    *E += Ec;
    return LCE_OK;
}

/* lce_fem_forces: total energy E = sum V0 W(F) at displacement u (3 nnodes) and, if f is not
   NULL, the forces f = -dE/du (zero on clamped nodes). f == NULL evaluates energies only.
   Returns LCE_OK, or LCE_ERR_INVERTED / LCE_ERR_NAN with fem->fail naming the element, or an
   error from the law (LCE_ERR_RANGE of a table). Cost: O(ntets); NH, NH-spont and W_NI use
   inlined kernels, other laws go through lce_law_pk1 (per-tet costs: make bench). */
LCEDEF lce_result lce_fem_forces(lce_fem_t *fem, const lce_material_t *m, const double *u,
                                 double *f, double *E)
{
    lce__fem_law K;
    long nxy, a, best = -1;
    int r, rb = 0, c;
    double Et = 0, bJ = 0;
    if (!fem || !m || !u) return LCE_ERR_ARGS;
    lce__fem_law_setup(&K, m, fem);
    if (f) memset(f, 0, 3 * fem->nnodes * sizeof(double));
    if (K.nodal) memset(fem->Jn, 0, fem->nnodes * sizeof(double));
#ifdef _OPENMP
#pragma omp parallel private(c, r, a) if (fem->ntets >= 20000)
#endif
    {
        if (K.nodal) {
            /* SI (S3) with the bulk term on nodal volumes (Tallinen et al.'s averaged nodal
               volume change: one volume constraint per node, so no volumetric locking):
               E_vol = (1 - beta) sum_n V0_n B/2 (J_n - 1)^2, J_n = V_n / V0_n (beta = vol_element) */
            for (c = 0; c < fem->ncolours; c++) {
                if (fem->colour_start[c] == fem->colour_start[c + 1]) continue; /* no barrier */
#ifdef _OPENMP
#pragma omp for schedule(dynamic, 2)
#endif
                for (r = fem->colour_start[c]; r < fem->colour_start[c + 1]; r++)
                    lce__fem_row_vol(fem, u, fem->Jn, r);
            }
#ifdef _OPENMP
#pragma omp for schedule(static)
#endif
            for (a = 0; a < fem->nnodes; a++) fem->Jn[a] /= fem->mass[a];
        }
        for (c = 0; c < fem->ncolours; c++) {
            if (fem->colour_start[c] == fem->colour_start[c + 1]) continue; /* no barrier */
#ifdef _OPENMP
#pragma omp for schedule(dynamic, 2)
#endif
            for (r = fem->colour_start[c]; r < fem->colour_start[c + 1]; r++)
                lce__fem_row(fem, &K, u, f, r);
        }
    }
    if (K.nodal) {
        /* node sum in node order: independent of the thread count */
        double Ev = 0;
        for (a = 0; a < fem->nnodes; a++) Ev += fem->mass[a] * (fem->Jn[a] - 1) * (fem->Jn[a] - 1);
        Et += 0.5 * K.bn * Ev;
    }
    for (r = 0; r < fem->nrows; r++) {
        Et += fem->row_E[r];
        if (fem->row_bad[r] >= 0 && (best < 0 || fem->row_bad[r] < best)) {
            best = fem->row_bad[r]; bJ = fem->row_badJ[r]; rb = fem->row_badr[r];
        }
    }
    if (fem->contact > 0 && best < 0) {
        lce_result rc = lce__fem_contact(fem, m, u, f, &Et);
        if (rc != LCE_OK) return rc;
    }
    if (f) {
        nxy = (long)fem->nx * fem->ny;
        memset(f, 0, 3 * nxy * sizeof(double));
        if (fem->clamp_top) memset(f + 3 * nxy * (fem->nz - 1), 0, 3 * nxy * sizeof(double));
    }
    if (E) *E = Et;
    if (best >= 0) {
        long cell = best / 6;
        fem->fail.tet = best;
        fem->fail.cell[0] = (int)(cell % fem->nx);
        fem->fail.cell[1] = (int)((cell / fem->nx) % fem->ny);
        fem->fail.cell[2] = (int)(cell / ((long)fem->nx * fem->ny));
        lce_fem_tet_nodes(fem, best, fem->fail.node);
        fem->fail.J = bJ;
        fem->fail.why = rb == 1 ? LCE_ERR_INVERTED : rb == 2 ? LCE_ERR_NAN : LCE_ERR_RANGE;
        return fem->fail.why;
    }
    return LCE_OK;
}

LCEDEF lce_result lce_fem_element_fields(lce_fem_t *fem, const lce_material_t *m, double *Jo,
                                         double *Wo, double *dir)
{
    long t;
    int hasdir = lce_law_has_director(m);
    lce_result res = LCE_OK;
    if (!fem || !m) return LCE_ERR_ARGS;
#ifdef _OPENMP
#pragma omp parallel for schedule(static)
#endif
    for (t = 0; t < fem->ntets; t++) {
        long cell = t / 6;
        int p = (int)(t % 6), i = (int)(cell % fem->nx), j = (int)((cell / fem->nx) % fem->ny);
        int k = (int)(cell / ((long)fem->nx * fem->ny)), cc[4], a, s = lce__fem_start(fem, i, j);
        double F[9], W = 0, n[3] = {0, 0, 0};
        lce_result lr;
        lce__fem_corners(s, p, cc);
        for (a = 0; a < 3; a++) {
            int d = lce__fem_perm[p][a], q;
            long n0 = lce_fem_node(fem, i + (cc[a] & 1), j + ((cc[a] >> 1) & 1), k + ((cc[a] >> 2) & 1));
            long n1 = lce_fem_node(fem, i + (cc[a + 1] & 1), j + ((cc[a + 1] >> 1) & 1), k + ((cc[a + 1] >> 2) & 1));
            double wd = (((s >> d) & 1) ? -1.0 : 1.0) / fem->h[d];
            for (q = 0; q < 3; q++) F[3 * q + d] = fem->Fbar[3 * q + d] + (fem->u[3 * n1 + q] - fem->u[3 * n0 + q]) * wd;
        }
        lr = lce_law_pk1(m, F, &W, NULL, hasdir ? n : NULL);
        if (lr != LCE_OK) { W = NAN; res = lr; }
        if (Jo) Jo[t] = lce_m3_det(F);
        if (Wo) Wo[t] = W;
        if (dir) { dir[3 * t] = n[0]; dir[3 * t + 1] = n[1]; dir[3 * t + 2] = n[2]; }
    }
    return res;
}

static double lce__fem_mu_eff(const lce_material_t *m)
{
    double ls = m->lambda_s > 0 ? m->lambda_s : 1.0, s = ls > 1.0 / (ls * ls) ? ls : 1.0 / (ls * ls);
    if (m->law == LCE_LAW_NH) s = 1.0;
    return m->mu * s;
}

LCEDEF double lce_fem_dt_stable(const lce_fem_t *fem, const lce_material_t *m, double rho, double c)
{
    double h = fem->h[0];
    if (fem->h[1] < h) h = fem->h[1];
    if (fem->h[2] < h) h = fem->h[2];
    return c * h * sqrt(rho / (m->bulk + 4.0 * lce__fem_mu_eff(m) / 3.0));
}

LCEDEF void lce_fem_perturb(lce_fem_t *fem, double amp, lce_rng_t *rng)
{
    long a;
    int q;
    for (a = 0; a < fem->nnodes; a++) {
        if (lce_fem_node_fixed(fem, a)) continue;
        for (q = 0; q < 3; q++) fem->u[3 * a + q] += amp * (2.0 * lce_rng_uniform(rng) - 1.0);
    }
}

LCEDEF void lce_fem_perturb_wave(lce_fem_t *fem, double amp, int i, int j)
{
    long a;
    for (a = 0; a < fem->nnodes; a++) {
        double X[3];
        if (lce_fem_node_fixed(fem, a)) continue;
        lce_fem_node_ref(fem, a, X);
        fem->u[3 * a + 2] += amp * (1.0 + X[2] / fem->L[2]) *
                             cos(2.0 * LCE__PI * ((double)i * X[0] / fem->L[0] + (double)j * X[1] / fem->L[1]));
    }
}


/* Mesh sequencing. The fractional position of node (i, j, k) on the grid of `from` is computed
   from the indices (i nx'/nx, ...), not from X / h', so that nodes the grids share land on a
   node of `from` exactly (weights 0 and 1, no round-off). */
LCEDEF lce_result lce_fem_interpolate(lce_fem_t *fem, const lce_fem_t *from)
{
    const long nxy = (long)fem->nx * fem->ny;
    double S[3], A[9];
    long a;
    int q, r;
    if (!fem->u || !from->u || fabs(fem->L[2] - from->L[2]) > 1e-12 * fem->L[2] || fem->clamp_top != from->clamp_top)
        return LCE_ERR_ARGS;
    S[0] = fem->L[0] / from->L[0]; S[1] = fem->L[1] / from->L[1]; S[2] = 1.0;
    /* x = S (Fbar' S^-1 X + u') = Fbar X + u:  u = S u' + (S Fbar' S^-1 - Fbar) X */
    for (q = 0; q < 3; q++)
        for (r = 0; r < 3; r++) A[3 * q + r] = S[q] * from->Fbar[3 * q + r] / S[r] - fem->Fbar[3 * q + r];
    for (a = 0; a < fem->nnodes; a++) {
        const int i = (int)(a % fem->nx), j = (int)((a / fem->nx) % fem->ny), k = (int)(a / nxy);
        double s[3], X[3], up[3] = {0, 0, 0};
        int i0[3], c;
        if (lce_fem_node_fixed(fem, a)) { fem->u[3 * a] = fem->u[3 * a + 1] = fem->u[3 * a + 2] = 0; continue; }
        s[0] = (double)((long)i * from->nx) / fem->nx;
        s[1] = (double)((long)j * from->ny) / fem->ny;
        s[2] = (double)((long)k * (from->nz - 1)) / (fem->nz - 1);
        for (q = 0; q < 3; q++) { i0[q] = (int)floor(s[q]); s[q] -= i0[q]; }
        if (i0[2] > from->nz - 2) { i0[2] = from->nz - 2; s[2] = 1.0; } /* the top layer */
        for (c = 0; c < 8; c++) {
            const double w = (c & 1 ? s[0] : 1 - s[0]) * (c & 2 ? s[1] : 1 - s[1]) * (c & 4 ? s[2] : 1 - s[2]);
            const long nd = lce_fem_node(from, i0[0] + (c & 1), i0[1] + ((c >> 1) & 1), i0[2] + ((c >> 2) & 1));
            if (w == 0) continue;
            for (q = 0; q < 3; q++) up[q] += w * from->u[3 * nd + q];
        }
        lce_fem_node_ref(fem, a, X);
        for (q = 0; q < 3; q++) fem->u[3 * a + q] = S[q] * up[q] + A[3 * q] * X[0] + A[3 * q + 1] * X[1] + A[3 * q + 2] * X[2];
    }
    lce_fem_solver_reset(fem);
    return LCE_OK;
}


/* ---- 8.3 solvers -------------------------------------------------------------------------- */
LCEDEF lce_fem_solve_options_t lce_fem_solve_options_default(void)
{
    lce_fem_solve_options_t o;
    memset(&o, 0, sizeof o);
    o.method = LCE_FEM_DAMPED;
    o.rho = 1.0;
    o.dt_factor = 0.5;
    o.damping = -1.0;
    o.ftol = 1e-6;
    o.ketol = 1e-14;
    o.max_steps = 200000;
    o.fire_dtmax = 1.6;
    o.etol = 0; o.ewindow = 500;
    o.monitor_every = 100;
    return o;
}

LCEDEF void lce_fem_solver_reset(lce_fem_t *fem)
{
    if (fem->v) memset(fem->v, 0, 3 * fem->nnodes * sizeof(double));
    fem->steps = 0;
    fem->fire_dt = 0.5;
    fem->fire_alpha = 0.1;
    fem->fire_npos = 0;
    fem->last_dt = 0;
    if (fem->static_state) lce_fem_static_reset(fem->static_state);
}

/* lce_fem_relax: step (damped dynamics or FIRE) from the current u, v and solver state until
   converged (LCE_OK), max_steps (LCE_ERR_NOCONV), a stop request (LCE_ERR_INTERRUPTED), or a
   failed element (LCE_ERR_INVERTED / LCE_ERR_NAN: u is stepped back to the last good state,
   fem->fail names the element). Deterministic: the same state gives the same result, so an
   interrupted and resumed run (via lce_fem_save / lce_fem_load) equals an uninterrupted one. */
/* the static solver's state of fem, created with the default options on first use */
static lce_result lce__fem_static_state(lce_fem_t *fem)
{
    lce_result r;
    if (fem->static_state) return LCE_OK;
    fem->static_state = (struct lce_fem_static *)LCE_MALLOC(sizeof(lce_fem_static_t));
    if (!fem->static_state) return LCE_ERR_NOMEM;
    if ((r = lce_fem_static_create(fem->static_state, fem, NULL)) != LCE_OK) {
        LCE_FREE(fem->static_state);
        fem->static_state = NULL;
    }
    return r;
}

LCEDEF lce_result lce_fem_relax(lce_fem_t *fem, const lce_material_t *m,
                                const lce_fem_solve_options_t *opts, lce_fem_stats_t *st)
{
    lce_fem_solve_options_t o = opts ? *opts : lce_fem_solve_options_default();
    lce_fem_stats_t s;
    double dt0, gamma, hbar2, Vtot, *u = fem->u, *v = fem->v, *f = fem->f;
    long n3 = 3 * fem->nnodes, a, step0 = fem->steps;
    const long nfix = (long)fem->nx * fem->ny;
    lce_result r;
    if (o.method == LCE_FEM_STATIC) {
        long ev = 0;
        lce_fem_static_options_t so = lce_fem_static_options_default();
        if (o.tangent) { so.precond = 5; so.tangent_modes = o.tangent; }
        so.fourier_measured = o.fourier_measured;
        so.fourier_keep = o.fourier_keep;
        so.fourier_material = o.fourier_material;
        if ((r = lce__fem_static_state(fem)) != LCE_OK) return r;
        r = lce_fem_minimize(fem, m, &o, &so, fem->static_state, st, &ev);
        if (st) st->evals = ev;
        return r;
    }
    if (!(o.rho > 0) || !(o.dt_factor > 0) || o.max_steps < 0) return LCE_ERR_ARGS;
    if (o.monitor_every <= 0) o.monitor_every = 100;
    dt0 = lce_fem_dt_stable(fem, m, o.rho, o.dt_factor);
    gamma = o.damping >= 0 ? o.damping
                           : 2.0 * (LCE__PI / (2.0 * fem->L[2])) * sqrt(lce__fem_mu_eff(m) / o.rho);
    hbar2 = pow(fem->h[0] * fem->h[1] * fem->h[2], 2.0 / 3.0);
    Vtot = fem->L[0] * fem->L[1] * fem->L[2];
    memset(&s, 0, sizeof s);
    fem->fail.why = LCE_OK; fem->fail.tet = -1;
    for (;;) {
        double fmax2 = 0, ke = 0;
        s.steps = fem->steps;
        if (o.stop && *o.stop) { r = LCE_ERR_INTERRUPTED; break; }
        r = lce_fem_forces(fem, m, u, f, &s.energy);
        if (r != LCE_OK) {
            /* undo the last update: back to the last state whose forces were finite */
            if (fem->last_dt > 0)
                for (a = 0; a < n3; a++) u[a] -= fem->last_dt * v[a];
            fem->last_dt = 0;
            break;
        }
        for (a = 3 * nfix; a < n3; a += 3) {
            double f2 = f[a] * f[a] + f[a + 1] * f[a + 1] + f[a + 2] * f[a + 2];
            if (f2 > fmax2) fmax2 = f2;
            ke += fem->mass[a / 3] * (v[a] * v[a] + v[a + 1] * v[a + 1] + v[a + 2] * v[a + 2]);
        }
        s.kinetic = 0.5 * o.rho * ke;
        s.fres = sqrt(fmax2) / (m->mu * hbar2);
        s.keres = s.kinetic / (m->mu * Vtot);
        s.converged = s.fres < o.ftol && s.keres < o.ketol;
        if (s.converged) { r = LCE_OK; break; }
        if (fem->steps - step0 >= o.max_steps) { r = LCE_ERR_NOCONV; break; }
        if (o.monitor && fem->steps % o.monitor_every == 0 &&
            o.monitor(o.monitor_ctx, fem, &s)) { r = LCE_ERR_INTERRUPTED; break; }
        if (o.method == LCE_FEM_DAMPED) {
            double dt = dt0;
            for (a = 0; a < n3; a++) {
                v[a] += dt * (f[a] / (o.rho * fem->mass[a / 3]) - gamma * v[a]);
                u[a] += dt * v[a];
            }
            fem->last_dt = s.dt = dt;
        } else {
            /* FIRE: mix v towards f while the power f.v is positive, grow dt; else stop */
            double P = 0, vn = 0, fn = 0, dt;
            for (a = 0; a < n3; a++) { P += f[a] * v[a]; vn += v[a] * v[a]; fn += f[a] * f[a]; }
            if (P > 0) {
                double mix = fn > 0 ? fem->fire_alpha * sqrt(vn / fn) : 0;
                for (a = 0; a < n3; a++) v[a] = (1.0 - fem->fire_alpha) * v[a] + mix * f[a];
                if (fem->fire_npos > 20) {
                    fem->fire_dt *= 1.1;
                    if (fem->fire_dt > o.fire_dtmax) fem->fire_dt = o.fire_dtmax;
                    fem->fire_alpha *= 0.99;
                }
                fem->fire_npos++;
            } else {
                /* FIRE 2.0 (Guenole et al. 2020): step back half a step, stop, shrink dt */
                double hb = 0.5 * fem->last_dt;
                for (a = 0; a < n3; a++) u[a] -= hb * v[a];
                memset(v, 0, n3 * sizeof(double));
                fem->fire_dt *= 0.5;
                if (fem->fire_dt < 0.5) fem->fire_dt = 0.5; /* the stable step is known: no need to go lower */
                fem->fire_alpha = 0.1;
                fem->fire_npos = 0;
            }
            dt = fem->fire_dt * dt0;
            for (a = 0; a < n3; a++) {
                v[a] += dt * f[a] / (o.rho * fem->mass[a / 3]);
                u[a] += dt * v[a];
            }
            fem->last_dt = s.dt = dt;
        }
        fem->steps++;
    }
    s.steps = fem->steps;
    s.evals = fem->steps - step0 + 1;
    if (st) *st = s;
    return r;
}

/* ---- 8.3b static equilibrium: preconditioned L-BFGS on the energy (and the candidates measured) ---
   WHAT. The equilibria the paper finds by damped dynamics are minima of E(u) = sum V0 W(F) (plus
     the nodal bulk term): lce_fem_minimize minimises E with its gradient g = -f from
     lce_fem_forces, nothing else (no assembled matrix; H v by force differences in Newton).
   WHY NOT DAMPED DYNAMICS. Its cost is set by the condition number of the stiffness,
     kappa ~ (B / mu) (L / h)^2 ~ 1e5 for the crease slab: ~sqrt(kappa) log(1/ftol) steps at the
     explicit step bound. L-BFGS or CG without a preconditioner have the same sqrt(kappa) law
     (measured 1046 evaluations against 5105 on the flat slab, 30x1x31: 5x, not 10x). A
     preconditioner has to remove the (L / h)^2 and the B / mu: the Fourier one below does.
   FOURIER PRECONDITIONER (precond = 2, default). P = the stiffness of the slab linearised about
     the homogeneous state x = Fbar X, for a translation-invariant discretisation: Fourier modes
     exp(i (kx X + ky Y)) in the periodic directions (with the symbols (exp(i k h) - 1)/h of the
     mesh's difference quotients), linear elements in z (the in-plane derivatives at both end
     nodes, weight 1/2 each), and the tangent C = dP/dF of the law at Fbar (central differences
     of lce_law_pk1, step 1e-6, projected on its positive part with a floor 1e-2 mu_eff: the
     prestress of lambda_s makes the tangent indefinite in rotations). The relaxed laws (R1, R2,
     USER) use the NH tangent with the same mu and bulk (their own tangent at F = I is soft).
     Each mode's 3 (nz-1) x 3 (nz-1) Hermitian block-tridiagonal matrix is factored once per call
     by a band Cholesky (real embedding, bandwidth 11; modes (p, q) and (-p, -q) are conjugate
     and solved once). One application: two mixed-radix FFTs of 3 nz fields of nx x ny plus
     nx ny nz / 2 band solves, O(nx ny nz (log(nx ny) + 36)); it costs 2-4 force evaluations of
     wall time on the meshes here, applied once per L-BFGS iteration (plus one every 10th
     iteration for the scaling gamma). On the flat slab it is nearly the exact inverse Hessian:
     150 evaluations instead of 5105 (30x1x31), 264 instead of 5114 (30x15x31).
     fourier_measured = 1: the blocks from the slab's own stiffness at its flat state, measured
     by force differences (MEASURED below): exact on the Kuhn split, where a noisy flat stage
     then takes ~22 evaluations instead of ~460.
     precond = 1: the lumped nodal stiffness diagonal D_a = sum V0 (B + 4 mu_eff/3) |grad N_a|^2
     (measured no better than the identity, precond = 0, on these uniform meshes).
   WHERE IT DOES NOT HELP. A creased state: near the fold the elements are rotated and strained
     far from Fbar (element J 0.34 .. 1.63 under the nodal-J bulk term at lambda_s = 2.45), the
     homogeneous P misses their stiffness, and the residual at the crease tip decays by one decade
     per ~300 evaluations; the crease stage 2.40 -> 2.45 takes ~2400-2800 evaluations (damped
     dynamics: 3596), 1075 with memory 200, ~2900 with truncated Newton. A local exact solve
     around the crease does not repair it (600-1600 evaluations); the exact tangent of the whole
     slab does (119 evaluations, precond = 5: TANGENT PRECONDITIONER below).
   L-BFGS (Nocedal 1980; default). Two-loop recursion with `memory` pairs s = x+ - x,
     y = g+ - g, initial matrix H0 = gamma P^-1, gamma = s.y / (y.P^-1 y) of the newest pair
     (refreshed every 10th iteration with the Fourier P, every iteration otherwise). Clamped
     nodes: P^-1 = 0 there, so they never move. A pair with s.y <= 1e-12 |s||y| is skipped.
   TRUNCATED NEWTON (for comparison). PCG (same P) on H d = -g to the relative residual
     eta = min(0.1, sqrt(fres)), H p = (g(u + e p) - g(u)) / e with the largest nodal
     |e p| = 3e-8 min(h) (one force evaluation per product, counted), stopped at negative
     curvature; then the line search with a0 = 1.
   NONLINEAR CG (Polak-Ribiere+, preconditioned by P, restart when beta < 0 or no descent) and
     FIRE 2.0 (Guenole et al. 2020: semi-implicit Euler on the lumped masses, mixing
     v <- (1-alpha) v + alpha |v| f/|f| after the velocity update, dt growth 1.1 after 20 steps
     of positive power, on P = f.v <= 0: x -= dt v / 2, v = 0, dt /= 2, alpha = 0.25; its dt is
     bounded by the explicit limit, so it keeps the sqrt(kappa) law) are offered for comparison.
   LINE SEARCH. phi(a) = E(x + a d), phi'(a) = g(x + a d).d, both from one lce_fem_forces call.
     Trial a0 = 1 (the quasi-Newton step), capped so that no node moves more than
     max_step min(h). Accepted when either
       Wolfe:              phi(a) <= phi(0) + 1e-4 a phi'(0)  and  phi'(a) >= 0.9 phi'(0)
       approximate Wolfe:  phi(a) <= phi(0) + slack |phi(0)|  and  0.9 phi'(0) <= phi'(a) <= -0.8 phi'(0)
     (Hager and Zhang 2005: near convergence the energy change falls below the round-off of the
     sum, the derivative test does not). Otherwise the bracket [lo, hi] is shrunk: a trial with an
     inverted or non-finite element (LCE_ERR_INVERTED / LCE_ERR_NAN) is a rejected step,
     hi = a, a = (lo + hi)/2; else a secant step on phi' (safeguarded to the inner 80% of the
     bracket), or an extrapolation (at most 4x, never beyond the cap, where a still-descending
     step is accepted). After max_trials trials the best lower end of the bracket is taken, or
     the memory is dropped and the iteration restarts from the preconditioned steepest descent.
   FORCES-ONLY MODE. A law whose stress is not exactly dE/dF (today's table route of the relaxed
     law) can make the energy rise where the forces still say "downhill". energy = -1 (auto)
     watches for that contradiction (phi(a) > phi(0) + slack while phi'(a) < 0 after a
     backtrack, twice in one line search) and then accepts on the derivative alone
     (0.9 phi'(0) <= phi'(a) <= -0.8 phi'(0)): a secant search for a zero of f.d, which drives
     the forces to zero whatever the energy does. energy = 0 forces it from the start.
   CONVERGENCE. As lce_fem_relax: max_a |f_a| / (mu hbar^2) < ftol (no kinetic energy: static).
     A flat state past its instability is a saddle: without a perturbation at the stage start the
     solver converges onto it (it removes noise far better than damped dynamics does), so a
     ramp needs noise at each stage (lce-fem's noise_each_stage = 1) to crease.
   DETERMINISM. Vector operations are serial, in node order, except the two-loop's, which run in
     fixed chunks summed in chunk order; lce_fem_forces is bitwise thread-independent, so the
     iterates are too (tested for 1 and 2 threads).
   RESUME. All of the iteration's state is in lce_fem_static_t (and fem->u, fem->steps);
     lce_fem_static_pack with memory = 1 gives a bitwise resume (tested). Packed without memory
     the resumed run starts its memory afresh (then it equals an uninterrupted run only if that
     checkpoint fell on a restart). The preconditioner is rebuilt at each call (from Fbar and
     the law: the same on resume).
   ETA. eta_evals = (log10 fres - log10 ftol) / rate, rate = the decrease of log10 of the best
     fres per evaluation over the second half of the evaluations so far (linear convergence).
     Measured (make validate): at 25% / 50% of a run it predicts 205 / 178 evaluations left
     where 231 / 150 were (flat 30x15x31) and 2859 / 1581 for 2074 / 1374 (creased stage). */

/* the L-BFGS two-loop's chunk (entries) and the size from which it runs in parallel (tests lower it
   to reach that path on small meshes) */
#define LCE__FST_CHUNK 2048
#ifndef LCE__FST_PAR_N
#define LCE__FST_PAR_N 100000
#endif

LCEDEF lce_fem_static_options_t lce_fem_static_options_default(void)
{
    lce_fem_static_options_t o;
    memset(&o, 0, sizeof o);
    o.method = LCE_FEM_STATIC_LBFGS;
    o.memory = 20;
    o.precond = 2;
    o.max_step = 0.5;
    o.energy = -1;
    o.energy_slack = 1e-11;
    o.max_trials = 20;
    o.fire_dtmax = 0.8;
    o.tangent_modes = 1;
    return o;
}

LCEDEF void lce_fem_static_reset(lce_fem_static_t *st)
{
    if (!st) return;
    st->npairs = st->head = st->iter = 0;
    st->have_g = 0; st->force_mode = 0;
    st->E = 0; st->gamma = 1; st->last_a = 0;
    st->fire_dt = 0.5; st->fire_alpha = 0.25; st->fire_npos = 0;
    st->evals = st->rejected = st->restarts = 0;
    st->eta_evals = -1;
    st->nsamp = 0; st->samp_stride = 1;
    st->best_fres = -1;
    st->e_mark = 0; st->ev_mark = -1;
    st->tan_resume = 0; st->fourier_resume = 0;
    if (st->d) memset(st->d, 0, st->n3 * sizeof(double));
}

LCEDEF void lce_fem_static_free(lce_fem_static_t *st)
{
    if (!st) return;
    LCE_FREE(st->g); LCE_FREE(st->d); LCE_FREE(st->S); LCE_FREE(st->Y); LCE_FREE(st->rho);
    LCE_FREE(st->dinv); LCE_FREE(st->xt); LCE_FREE(st->gt); LCE_FREE(st->work); LCE_FREE(st->part);
    LCE_FREE(st->twx); LCE_FREE(st->twy); LCE_FREE(st->hre); LCE_FREE(st->him); LCE_FREE(st->line); LCE_FREE(st->blue[0]); LCE_FREE(st->blue[1]);
    LCE_FREE(st->band); LCE_FREE(st->rhs); LCE_FREE(st->stencil); LCE_FREE(st->T); LCE_FREE(st->factors);
    LCE_FREE(st->tanpos); LCE_FREE(st->tanL); LCE_FREE(st->tanx); LCE_FREE(st->tanw); LCE_FREE(st->tanu); LCE_FREE(st->tantw);
    memset(st, 0, sizeof *st);
}

LCEDEF lce_result lce_fem_static_create(lce_fem_static_t *st, const lce_fem_t *fem, const lce_fem_static_options_t *so)
{
    lce_fem_static_options_t o = so ? *so : lce_fem_static_options_default();
    size_t n;
    if (!st || !fem || !fem->u) return LCE_ERR_ARGS;
    memset(st, 0, sizeof *st);
    if (o.memory < 1 || o.method < 0 || o.method > LCE_FEM_STATIC_NEWTON) return LCE_ERR_ARGS;
    st->tanq_max = o.tangent_modes;
    st->n3 = 3 * fem->nnodes;
    st->memory = o.method == LCE_FEM_STATIC_LBFGS ? o.memory : o.method == LCE_FEM_STATIC_NEWTON ? 3 : 2;
    st->method = o.method;
    n = (size_t)st->n3 * sizeof(double);
    st->g = (double *)LCE_MALLOC(n); st->d = (double *)LCE_MALLOC(n);
    st->S = (double *)LCE_MALLOC(n * st->memory); st->Y = (double *)LCE_MALLOC(n * st->memory);
    st->rho = (double *)LCE_MALLOC(st->memory * sizeof(double));
    st->dinv = (double *)LCE_MALLOC(n); st->xt = (double *)LCE_MALLOC(n);
    st->gt = (double *)LCE_MALLOC(n);
    st->work = (double *)LCE_MALLOC((size_t)(st->n3 > st->memory ? st->n3 : st->memory) * sizeof(double));
    st->part = (double *)LCE_MALLOC((size_t)2 * ((st->n3 + LCE__FST_CHUNK - 1) / LCE__FST_CHUNK) * sizeof(double));
    if (!st->g || !st->d || !st->S || !st->Y || !st->rho || !st->dinv || !st->xt || !st->gt || !st->work || !st->part) {
        lce_fem_static_free(st);
        return LCE_ERR_NOMEM;
    }
    memset(st->S, 0, n * st->memory); memset(st->Y, 0, n * st->memory);
    memset(st->rho, 0, st->memory * sizeof(double));
    lce_fem_static_reset(st);
    return LCE_OK;
}

/* D^-1 of the lumped nodal stiffness (see the essay); 0 on clamped nodes */
static void lce__fst_precond(const lce_fem_t *fem, const lce_material_t *m, int precond, double *dinv)
{
    long t, a, nn = fem->nnodes;
    double k = m->bulk + 4.0 * lce__fem_mu_eff(m) / 3.0, V0 = fem->h[0] * fem->h[1] * fem->h[2] / 6.0;
    double *D = dinv;
    for (a = 0; a < nn; a++) D[3 * a] = 0;
    if (precond) {
        for (t = 0; t < fem->ntets; t++) {
            int nd[4], p = (int)(t % 6);
            const int *ax = lce__fem_perm[p];
            double w0 = 1.0 / (fem->h[ax[0]] * fem->h[ax[0]]), w1 = 1.0 / (fem->h[ax[1]] * fem->h[ax[1]]);
            double w2 = 1.0 / (fem->h[ax[2]] * fem->h[ax[2]]);
            lce_fem_tet_nodes(fem, t, nd);
            D[3 * nd[0]] += V0 * k * w0;
            D[3 * nd[1]] += V0 * k * (w0 + w1);
            D[3 * nd[2]] += V0 * k * (w1 + w2);
            D[3 * nd[3]] += V0 * k * w2;
        }
    }
    for (a = 0; a < nn; a++) {
        double v = lce_fem_node_fixed(fem, a) ? 0.0 : precond ? (D[3 * a] > 0 ? 1.0 / D[3 * a] : 0.0) : 1.0;
        dinv[3 * a] = dinv[3 * a + 1] = dinv[3 * a + 2] = v;
    }
}


/* ---- Fourier preconditioner -------------------------------------------------------------
   P = the stiffness of the slab linearised about the homogeneous state x = Fbar X, for a
   translation-invariant discretisation: Fourier modes exp(i (kx X + ky Y)) in the periodic
   directions (with the symbols (exp(i k h) - 1)/h of the mesh's difference quotients) and linear
   elements in z (in-plane derivatives at both end nodes, weight 1/2 each), with the tangent
   C = dP/dF of the law at Fbar (central differences of lce_law_pk1, step 1e-6, projected on its
   positive part with a floor 1e-2 mu_eff: prestress makes the tangent indefinite in rotations).
   Each mode's 3 (nz-1) x 3 (nz-1) Hermitian block-tridiagonal matrix is factored by a band
   Cholesky (real embedding, bandwidth 11). Cost of one application: two 2D DFTs of 3 nz real fields
   (half spectrum, batched lines: lce__fst_fourier_apply), O(nx ny (nx + ny) nz), plus nx ny nz / 2
   band solves. The relaxed laws (R1, R2, USER) use the NH
   tangent with the same mu and bulk (their own tangent at F = I is soft). */
/* The FFTs run on LCE__FST_V lines at once ("batched"): element t of line v is x[t V + v], and
   every butterfly loops over v innermost, so the compiler vectorises across lines (the lines of a
   2D transform are independent). Each line gets exactly the operations of a one-line transform. */
#define LCE__FST_V 4

static int lce__fst_mode_factor(lce_fem_static_t *st, const lce_fem_t *fem, long p, long q, double *L, int nzf);
static double *lce__fst_blue_make(long n);
static long lce__fst_maxprime(long n);
static lce_result lce__fst_stencil(lce_fem_static_t *st, lce_fem_t *fem, const lce_material_t *m, long *evals);
/* two preconditioner laws alike in every field (the kept stencil's test) */
static int lce__material_same(const lce_material_t *a, const lce_material_t *b)
{
    return a->law == b->law && a->mu == b->mu && a->bulk == b->bulk && a->lambda_s == b->lambda_s &&
           a->alpha == b->alpha && a->f == b->f && a->n0[0] == b->n0[0] && a->n0[1] == b->n0[1] &&
           a->n0[2] == b->n0[2] && a->relaxed == b->relaxed && a->relaxed_ctx == b->relaxed_ctx;
}

/* keep: lce_fem_static_options_t fourier_keep; *evals gets the measurement's evaluations (0 when
   the kept stencil serves, or when it is measured again after an unpack) */
static lce_result lce__fst_fourier_setup(lce_fem_static_t *st, lce_fem_t *fem, const lce_material_t *m, int measured,
                                         int keep, long *evals)
{
    long nx = fem->nx, ny = fem->ny, i, p;
    int a, b, k;
    double C[81], w[9], floor_, h = 1e-6;
    lce_material_t mp = *m;
    if (!st->twx) {
        long mx = nx > ny ? nx : ny;
        st->twx = (double *)LCE_MALLOC(2 * nx * sizeof(double));
        st->twy = (double *)LCE_MALLOC(2 * ny * sizeof(double));
        long Mb = 1;
        while (Mb < 2 * mx - 1) Mb *= 2;
        st->nthr = 1;
#ifdef _OPENMP
        st->nthr = omp_get_max_threads();
#endif
        /* per thread: 4 batches of V lines (gathered input, transform), FFT work max(2 V r, 2 V M),
           a mode's band right-hand side */
        st->linesz = 4 * LCE__FST_V * mx + 2 * LCE__FST_V * (Mb > mx ? Mb : mx) + 128 + 12 * (long)fem->nz;
        st->line = (double *)LCE_MALLOC((size_t)st->linesz * st->nthr * sizeof(double));
        st->hre = (double *)LCE_MALLOC(2 * st->n3 * sizeof(double));
        st->him = (double *)LCE_MALLOC(2 * st->n3 * sizeof(double));
        st->band = (double *)LCE_MALLOC(6 * (size_t)fem->nz * 18 * sizeof(double));
        st->rhs = (double *)LCE_MALLOC(6 * (size_t)fem->nz * sizeof(double));
        if (!st->twx || !st->twy || !st->line || !st->hre || !st->him || !st->band || !st->rhs) return LCE_ERR_NOMEM;
    }
    for (p = 0; p < nx; p++) {
        double th = 2.0 * LCE__PI * (double)p / (double)nx;
        st->twx[2 * p] = cos(th); st->twx[2 * p + 1] = sin(th);
    }
    for (p = 0; p < ny; p++) {
        double th = 2.0 * LCE__PI * (double)p / (double)ny;
        st->twy[2 * p] = cos(th); st->twy[2 * p + 1] = sin(th);
    }
    (void)i;
    {
        int d;
        for (d = 0; d < 2; d++) {
            long n = d ? ny : nx;
            if (!st->blue[d] && lce__fst_maxprime(n) > 64) {
                st->blue[d] = lce__fst_blue_make(n);
                if (!st->blue[d]) return LCE_ERR_NOMEM;
            }
        }
    }
    if (m->law == LCE_LAW_R1 || m->law == LCE_LAW_R2 || m->law == LCE_LAW_USER) {
        mp = lce_material_default(LCE_LAW_NH);
        mp.mu = m->mu; mp.bulk = m->bulk > 0 ? m->bulk : 100 * m->mu;
    }
    for (b = 0; b < 9; b++) {
        double Fp[9], Fm[9], Pp[9], Pm[9], W;
        memcpy(Fp, fem->Fbar, sizeof Fp); memcpy(Fm, fem->Fbar, sizeof Fm);
        Fp[b] += h; Fm[b] -= h;
        if (lce_law_pk1(&mp, Fp, &W, Pp, NULL) != LCE_OK || lce_law_pk1(&mp, Fm, &W, Pm, NULL) != LCE_OK)
            return LCE_ERR_RANGE;
        for (a = 0; a < 9; a++) C[9 * a + b] = (Pp[a] - Pm[a]) / (2 * h);
    }
    for (a = 0; a < 9; a++) for (b = a + 1; b < 9; b++) C[9 * a + b] = C[9 * b + a] = 0.5 * (C[9 * a + b] + C[9 * b + a]);
    /* eigenvectors: rotate an identity alongside (Jacobi on [C | I] via the same rotations) */
    {
        double A[81], Q[81];
        int sweep, pp, q, kk;
        memcpy(A, C, sizeof A);
        for (a = 0; a < 81; a++) Q[a] = (a % 10 == 0);
        for (sweep = 0; sweep < 50; sweep++) {
            double off = 0;
            for (pp = 0; pp < 9; pp++) for (q = pp + 1; q < 9; q++) off += A[9 * pp + q] * A[9 * pp + q];
            if (off < 1e-28 * (1 + A[0] * A[0])) break;
            for (pp = 0; pp < 9; pp++) for (q = pp + 1; q < 9; q++) {
                double apq = A[9 * pp + q], th, t, c, sn;
                if (fabs(apq) < 1e-300) continue;
                th = (A[9 * q + q] - A[9 * pp + pp]) / (2 * apq);
                t = (th >= 0 ? 1.0 : -1.0) / (fabs(th) + sqrt(th * th + 1));
                c = 1 / sqrt(t * t + 1); sn = t * c;
                for (kk = 0; kk < 9; kk++) {
                    double akp = A[9 * kk + pp], akq = A[9 * kk + q];
                    A[9 * kk + pp] = c * akp - sn * akq; A[9 * kk + q] = sn * akp + c * akq;
                    akp = Q[9 * kk + pp]; akq = Q[9 * kk + q];
                    Q[9 * kk + pp] = c * akp - sn * akq; Q[9 * kk + q] = sn * akp + c * akq;
                }
                for (kk = 0; kk < 9; kk++) {
                    double apk = A[9 * pp + kk], aqk = A[9 * q + kk];
                    A[9 * pp + kk] = c * apk - sn * aqk; A[9 * q + kk] = sn * apk + c * aqk;
                }
            }
        }
        for (a = 0; a < 9; a++) w[a] = A[9 * a + a];
        floor_ = 1e-2 * lce__fem_mu_eff(&mp);
        for (a = 0; a < 9; a++) if (w[a] < floor_) w[a] = floor_;
        for (a = 0; a < 9; a++) for (b = 0; b < 9; b++) {
            double sum = 0;
            for (k = 0; k < 9; k++) sum += Q[9 * a + k] * w[k] * Q[9 * b + k];
            st->C[9 * a + b] = sum;
        }
    }
    {
        int same = measured && keep && st->stencil_had && lce__material_same(&st->stencil_mat, &mp) &&
                   memcmp(st->stencil_Fbar, fem->Fbar, sizeof st->stencil_Fbar) == 0;
        if (same && st->stencil) {
            st->fourier = 1;   /* the blocks (and their factors) of an earlier call serve */
            return LCE_OK;
        }
        st->sbw = 11;
        LCE_FREE(st->stencil); st->stencil = NULL;
        st->stencil_had = 0;
        if (measured) {
            long ev = 0;
            lce_result rs = lce__fst_stencil(st, fem, &mp, &ev);
            if (rs != LCE_OK) return rs;
            if (!same) *evals += ev;   /* same: the packed state's blocks, counted before the resume */
            st->sbw = 17;
            st->stencil_mat = mp;
            memcpy(st->stencil_Fbar, fem->Fbar, sizeof st->stencil_Fbar);
            st->stencil_had = keep;
        }
    }
    {
        /* factor every mode once (if the factors fit in 2^27 doubles, else per application) */
        int nzf = fem->nz - 1 - fem->clamp_top;
        double sz = (double)nx * ny * 6 * nzf * (st->sbw + 1);
        long qq, pp;
        LCE_FREE(st->factors); st->factors = NULL;
        if (sz < 134217728.0) st->factors = (double *)LCE_MALLOC((size_t)sz * sizeof(double));
        if (st->factors)
            for (qq = 0; qq < ny; qq++) for (pp = 0; pp <= nx / 2; pp++) {  /* the half the apply uses */
                double *L = st->factors + (size_t)(pp + nx * qq) * 6 * nzf * (st->sbw + 1);
                if (!lce__fst_mode_factor(st, fem, pp, qq, L, nzf)) L[0] = -1;
            }
    }
    st->fourier = 1;
    return LCE_OK;
}

/* Cholesky factor in place of a symmetric band matrix stored by rows, A[r][r - c] at
   L[r (bw + 1) + (r - c)] for c <= r <= c + bw; 0 (L partly overwritten) if it is not positive
   definite. O(N bw^2). */
static int lce__band_cholesky(double *L, long N, long bw)
{
    long c, r, j;
    for (c = 0; c < N; c++) {
        double sum = L[c * (bw + 1)];
        for (j = (c - bw > 0 ? c - bw : 0); j < c; j++) sum -= L[c * (bw + 1) + (c - j)] * L[c * (bw + 1) + (c - j)];
        if (!(sum > 0)) return 0;
        sum = sqrt(sum);
        L[c * (bw + 1)] = sum;
        for (r = c + 1; r < N && r <= c + bw; r++) {
            double v = L[r * (bw + 1) + (r - c)];
            for (j = (r - bw > 0 ? r - bw : 0); j < c; j++) v -= L[r * (bw + 1) + (r - j)] * L[c * (bw + 1) + (c - j)];
            L[r * (bw + 1) + (r - c)] = v / sum;
        }
    }
    return 1;
}

/* the same for a Hermitian band matrix, complex entries (re, im) interleaved: A[r][r - c] at
   L[2 (r (bw + 1) + (r - c))], A = L L^H with L's diagonal real and positive */
static int lce__band_cholesky_c(double *L, long N, long bw)
{
    long c, r, j, w = bw + 1;
    for (c = 0; c < N; c++) {
        double *Lc = L + 2 * c * w, sum = Lc[0];
        for (j = (c - bw > 0 ? c - bw : 0); j < c; j++) { const double *z = Lc + 2 * (c - j); sum -= z[0] * z[0] + z[1] * z[1]; }
        if (!(sum > 0)) return 0;
        sum = sqrt(sum);
        Lc[0] = sum; Lc[1] = 0;
        for (r = c + 1; r < N && r <= c + bw; r++) {
            double *Lr = L + 2 * r * w, vr = Lr[2 * (r - c)], vi = Lr[2 * (r - c) + 1];
            for (j = (r - bw > 0 ? r - bw : 0); j < c; j++) {   /* v -= L_rj conj(L_cj) */
                const double *a = Lr + 2 * (r - j), *b = Lc + 2 * (c - j);
                vr -= a[0] * b[0] + a[1] * b[1]; vi -= a[1] * b[0] - a[0] * b[1];
            }
            Lr[2 * (r - c)] = vr / sum; Lr[2 * (r - c) + 1] = vi / sum;
        }
    }
    return 1;
}

static int lce__fst_mode_factor_measured(const lce_fem_static_t *st, const lce_fem_t *fem, long p, long q, double *L,
                                         int nzf);
/* solve one mode (p, q): rhs (6 nzf, interleaved re/im per node) overwritten by the solution */
static int lce__fst_mode_factor(lce_fem_static_t *st, const lce_fem_t *fem, long p, long q, double *L, int nzf)
{
    const int bw = 11, N = 6 * nzf;
    double dre[2], dim[2], hz = fem->h[2], wgt = 0.5 * fem->h[0] * fem->h[1] * fem->h[2];
    int e, qq, a, b, i, kk, J, Lq;
    if (st->stencil) return lce__fst_mode_factor_measured(st, fem, p, q, L, nzf);
    if (fem->nx > 1) {  /* (e^{i theta} - 1)/h, theta = 2 pi p / nx */
        dre[0] = (st->twx[2 * p] - 1.0) / fem->h[0];
        dim[0] = st->twx[2 * p + 1] / fem->h[0];
    } else { dre[0] = 0; dim[0] = 0; }
    if (fem->ny > 1) {
        dre[1] = (st->twy[2 * q] - 1.0) / fem->h[1];
        dim[1] = st->twy[2 * q + 1] / fem->h[1];
    } else { dre[1] = 0; dim[1] = 0; }
    memset(L, 0, (size_t)N * (bw + 1) * sizeof(double));
    for (e = 0; e < fem->nz - 1; e++) {
        for (qq = 0; qq < 2; qq++) {
            int qnode = e + qq;
            /* beta[a][J] complex for local node a (0: e, 1: e+1) */
            double br[2][3], bi[2][3];
            for (a = 0; a < 2; a++) {
                int on = (e + a == qnode);
                br[a][0] = on ? dre[0] : 0; bi[a][0] = on ? dim[0] : 0;
                br[a][1] = on ? dre[1] : 0; bi[a][1] = on ? dim[1] : 0;
                br[a][2] = (a == 1 ? 1.0 : -1.0) / hz; bi[a][2] = 0;
            }
            for (a = 0; a < 2; a++) {
                int fa = e + a - 1;
                if (fa < 0 || fa >= nzf) continue;
                for (b = 0; b < 2; b++) {
                    int fb = e + b - 1;
                    if (fb < 0 || fb >= nzf) continue;
                    for (i = 0; i < 3; i++) for (kk = 0; kk < 3; kk++) {
                        double Are = 0, Aim = 0;
                        for (J = 0; J < 3; J++) for (Lq = 0; Lq < 3; Lq++) {
                            double cc = st->C[9 * (3 * i + J) + 3 * kk + Lq];
                            /* conj(beta_J(a)) beta_L(b) */
                            double pr = br[a][J] * br[b][Lq] + bi[a][J] * bi[b][Lq];
                            double pi_ = br[a][J] * bi[b][Lq] - bi[a][J] * br[b][Lq];
                            Are += cc * pr; Aim += cc * pi_;
                        }
                        Are *= wgt; Aim *= wgt;
                        /* real embedding: rows 6f + 3 reim + comp */
                        {
                            int r0 = 6 * fa + i, r1 = 6 * fa + 3 + i, c0 = 6 * fb + kk, c1 = 6 * fb + 3 + kk;
                            if (r0 >= c0) L[r0 * (bw + 1) + (r0 - c0)] += Are;
                            if (r0 >= c1) L[r0 * (bw + 1) + (r0 - c1)] -= Aim;
                            if (r1 >= c0) L[r1 * (bw + 1) + (r1 - c0)] += Aim;
                            if (r1 >= c1) L[r1 * (bw + 1) + (r1 - c1)] += Are;
                        }
                    }
                }
            }
        }
    }
    return lce__band_cholesky(L, N, bw);
}

/* FOURIER BLOCKS, MEASURED (fourier_measured = 1). The analytic blocks above model the tets by
   a prism (in-plane differences at both end nodes, weight 1/2) and the bulk term per element;
   mesh-scale fields (the noise a ramp adds at each stage) are far from that model, and on a flat
   stage they take ~400 evaluations on either split. The measured blocks take the slab's own
   stiffness instead: K = -df/du at the homogeneous flat state x = F0 X, F0 = I + gamma z (x) z
   with P(F0) z = 0 (lce_stab_base_state of the preconditioner's law; Fbar when Fbar != I or the
   base state fails), by forward differences (step 1e-7 min h) of lce_fem_forces: every element,
   the nodal bulk term and its element fraction exactly as the forces have them. A node's force
   depends on the nodes within two cells, so a unit displacement of node (px, py, k) along c,
   read at the nodes (px + dx, py + dy, k + dk), |dx|, |dy|, |dk| <= 2 (on the periodic ring),
   is one column of the stencil; layers 5 apart are perturbed together: 15 evaluations plus the
   base one. On the Kuhn split every cell is the same, the stencil is translation invariant and
   the block of mode (p, q), K^[k][k'] = sum_d R_d e^{-i theta . d}, is the exact K of that mode:
   a flat stage converges in a few iterations. The mirrored split repeats every second cell, so
   its K couples mode k to k + pi along x and y; the blocks are then the stencil averaged over the
   four node parities (61 evaluations; 31 in plane strain), the mean of K over the translations
   by one cell (positive definite where K is), a preconditioner rather than K^-1 (period-2
   blocks would be exact for even nx, ny; the paper's 151 is odd, and where two cells of one
   parity meet at its seams a flat stage's evaluations grow with the slab: 22 on the Kuhn split
   at every size, 121-134 mirrored on even counts, 370-1666 on 61 x 31 and 91 x 45). Coupling
   reaches two layers in z (the nodal J),
   so the band is 17 wide in the real embedding (11 for the model). A mode that is not positive
   definite (the flat state past its instability) gets the shift s I, s = 1e-2 max K_ii doubled
   until its Cholesky factorisation succeeds (starting at 1e-6 max K_ii, the barely definite
   unstable modes made creased stages with precond = 5 3-5x dearer: 5709-7784 evaluations against
   1415-1417, 30 x 15 x 31, Kuhn). Where it wins and where not (docs/VALIDATION.md, "measured
   Fourier blocks", 30 x 15 x 31, noise 0.03 h): a flat stage on the Kuhn split 22 evaluations
   against ~460 with the model; on the mirrored split ~135 against ~370 when prestressed
   (lambda_s >= 1.1), but 1977 against 395 at lambda_s = 1 (not understood; there the model is
   the better choice). With the tangent where a crease is (lce-fem's precond = auto) the paper's
   nh_crease protocol on 30 x 15 x 31 takes 36,345 evaluations on the mirrored split (the
   defaults: 226,886, most of them damped steps) and 17,348 on the Kuhn split. fourier_keep = 1
   keeps them for later calls while the material they were measured for (fourier_material)
   stays: blocks measured for lambda_s a few stages earlier take a flat Kuhn stage 7-12
   evaluations instead of 22 (lce-fem's fourier_every; docs/VALIDATION.md). */
static lce_result lce__fst_stencil(lce_fem_static_t *st, lce_fem_t *fem, const lce_material_t *m, long *evals)
{
    const long nn = fem->nnodes, n3 = 3 * nn, nxy = (long)fem->nx * fem->ny;
    const int nx = fem->nx, ny = fem->ny, nzf = fem->nz - 1 - fem->clamp_top;
    /* node parities of the mirrored split: 2 along each axis with more than one node */
    const int nparx = fem->split == LCE_FEM_SPLIT_KUHN || fem->nx == 1 ? 1 : 2;
    const int npary = fem->split == LCE_FEM_SPLIT_KUHN || fem->ny == 1 ? 1 : 2, npar = nparx * npary;
    double F0[9], gamma, E, eps, *u = NULL, *f0 = NULL, *f1 = NULL;
    long a, i, ns;
    int k, c, cz, dk, ix, iy, par, q, r, isI = 1;
    lce_result res = LCE_OK;
    eps = 1e-7 * fmin(fmin(fem->h[0], fem->h[1]), fem->h[2]);
    st->nsdx = st->nsdy = 0;
    for (i = 0; i < nx; i++) if ((i < nx - i ? i : nx - i) <= 2) st->sdx[st->nsdx++] = (int)i;
    for (i = 0; i < ny; i++) if ((i < ny - i ? i : ny - i) <= 2) st->sdy[st->nsdy++] = (int)i;
    memcpy(F0, fem->Fbar, sizeof F0);
    for (i = 0; i < 9; i++) if (F0[i] != (i % 4 == 0 ? 1.0 : 0.0)) isI = 0;
    if (isI && m->bulk > 0 && lce_stab_base_state(m, &gamma, NULL) == LCE_OK) F0[8] += gamma;
    ns = (long)nzf * 5 * st->nsdx * st->nsdy * 9;
    st->stencil = (double *)LCE_MALLOC((size_t)ns * sizeof(double));
    u = (double *)LCE_MALLOC((size_t)n3 * sizeof(double));
    f0 = (double *)LCE_MALLOC((size_t)n3 * sizeof(double));
    f1 = (double *)LCE_MALLOC((size_t)n3 * sizeof(double));
    if (!st->stencil || !u || !f0 || !f1) { res = LCE_ERR_NOMEM; goto done; }
    memset(st->stencil, 0, (size_t)ns * sizeof(double));
    for (a = 0; a < nn; a++) {  /* u = (F0 - Fbar) X: the homogeneous state */
        long kk = a / nxy, j = (a % nxy) / nx, ii = a % nx;
        double X[3];
        X[0] = (double)ii * fem->h[0]; X[1] = (double)j * fem->h[1]; X[2] = (double)kk * fem->h[2];
        for (c = 0; c < 3; c++) {
            double v = 0;
            for (r = 0; r < 3; r++) v += (F0[3 * c + r] - fem->Fbar[3 * c + r]) * X[r];
            u[3 * a + c] = v;
        }
    }
    res = lce_fem_forces(fem, m, u, f0, &E);
    (*evals)++;
    if (res != LCE_OK) goto done;
    for (par = 0; par < npar; par++) {
        int px = par % nparx, py = par / nparx;
        for (cz = 0; cz < 5; cz++) for (c = 0; c < 3; c++) {
            for (k = 1; k <= nzf; k++) if (k % 5 == cz) u[3 * lce_fem_node(fem, px, py, k) + c] += eps;
            res = lce_fem_forces(fem, m, u, f1, &E);
            (*evals)++;
            for (k = 1; k <= nzf; k++) if (k % 5 == cz) u[3 * lce_fem_node(fem, px, py, k) + c] -= eps;
            if (res != LCE_OK) goto done;
            for (k = 1; k <= nzf; k++) {
                if (k % 5 != cz) continue;
                for (dk = -2; dk <= 2; dk++) {
                    int kt = k + dk;
                    if (kt < 1 || kt > nzf) continue;
                    for (ix = 0; ix < st->nsdx; ix++) for (iy = 0; iy < st->nsdy; iy++) {
                        long node = lce_fem_node(fem, px + st->sdx[ix], py + st->sdy[iy], kt);
                        double *R = st->stencil + ((((size_t)(k - 1) * 5 + (size_t)(dk + 2)) * st->nsdx + ix) * st->nsdy + iy) * 9;
                        for (q = 0; q < 3; q++) R[3 * q + c] -= (f1[3 * node + q] - f0[3 * node + q]) / (eps * npar);
                    }
                }
            }
        }
    }
done:
    LCE_FREE(u); LCE_FREE(f0); LCE_FREE(f1);
    if (res != LCE_OK) { LCE_FREE(st->stencil); st->stencil = NULL; }
    return res;
}

/* the measured block of mode (p, q): K^ = sum_d R_d e^{-i theta . d} (the response at layer
   k + dk to layer k), its Hermitian part, in the real embedding of lce__fst_mode_factor (rows
   6 f + 3 reim + comp), band width 17; shifted if not positive definite (see above). 1 if
   factored. */
static int lce__fst_mode_factor_measured(const lce_fem_static_t *st, const lce_fem_t *fem, long p, long q, double *L,
                                         int nzf)
{
    const int bw = 17, N = 6 * nzf;
    int k, dk, ix, iy, a, c, tries;
    double shift = 0, dmax = 0, *Kr, *Ki;
    Kr = (double *)LCE_MALLOC((size_t)nzf * 5 * 9 * 2 * sizeof(double));
    if (!Kr) return 0;
    Ki = Kr + (size_t)nzf * 5 * 9;
    memset(Kr, 0, (size_t)nzf * 5 * 9 * 2 * sizeof(double));
    /* the phase of each offset once (it does not depend on the layers); every entry still sums
       its offsets in the same order */
    for (ix = 0; ix < st->nsdx; ix++) for (iy = 0; iy < st->nsdy; iy++) {
        double th = 2.0 * LCE__PI * ((double)p * st->sdx[ix] / fem->nx + (double)q * st->sdy[iy] / fem->ny);
        double cr = cos(th), ci = -sin(th);
        for (k = 0; k < nzf; k++) for (dk = 0; dk < 5; dk++) {
            const double *R = st->stencil + ((((size_t)k * 5 + (size_t)dk) * st->nsdx + ix) * st->nsdy + iy) * 9;
            for (a = 0; a < 9; a++) { Kr[(k * 5 + dk) * 9 + a] += R[a] * cr; Ki[(k * 5 + dk) * 9 + a] += R[a] * ci; }
        }
    }
    for (k = 0; k < nzf; k++) for (a = 0; a < 3; a++) if (Kr[(k * 5 + 2) * 9 + 4 * a] > dmax) dmax = Kr[(k * 5 + 2) * 9 + 4 * a];
    for (tries = 0; tries < 40; tries++) {
        memset(L, 0, (size_t)N * (bw + 1) * sizeof(double));
        for (k = 0; k < nzf; k++) for (dk = 2; dk < 5; dk++) {   /* row layer kr >= column layer k */
            int kr = k + dk - 2;
            if (kr >= nzf) continue;
            for (a = 0; a < 3; a++) for (c = 0; c < 3; c++) {
                /* H(row (kr, a), col (k, c)) = (K(r, s) + conj K(s, r)) / 2 */
                double are = Kr[(k * 5 + dk) * 9 + 3 * a + c], aim = Ki[(k * 5 + dk) * 9 + 3 * a + c];
                double bre = Kr[(kr * 5 + 4 - dk) * 9 + 3 * c + a], bim = Ki[(kr * 5 + 4 - dk) * 9 + 3 * c + a];
                double hr = 0.5 * (are + bre), hi = 0.5 * (aim - bim);
                int r0 = 6 * kr + a, r1 = 6 * kr + 3 + a, c0 = 6 * k + c, c1 = 6 * k + 3 + c;
                if (kr == k && a == c) hr += shift;
                if (r0 >= c0) L[r0 * (bw + 1) + (r0 - c0)] += hr;
                if (r0 >= c1) L[r0 * (bw + 1) + (r0 - c1)] -= hi;
                if (r1 >= c0) L[r1 * (bw + 1) + (r1 - c0)] += hi;
                if (r1 >= c1) L[r1 * (bw + 1) + (r1 - c1)] += hr;
            }
        }
        if (lce__band_cholesky(L, N, bw)) { LCE_FREE(Kr); return 1; }
        shift = shift > 0 ? 2 * shift : 1e-2 * dmax;
    }
    LCE_FREE(Kr);
    return 0;
}

static void lce__fst_mode_solve(const double *L, double *x, int nzf, int bw)
{
    const int N = 6 * nzf;
    int r, j;
    for (r = 0; r < N; r++) {  /* forward */
        double v = x[r];
        for (j = (r - bw > 0 ? r - bw : 0); j < r; j++) v -= L[r * (bw + 1) + (r - j)] * x[j];
        x[r] = v / L[r * (bw + 1)];
    }
    for (r = N - 1; r >= 0; r--) {  /* backward */
        double v = x[r];
        for (j = r + 1; j < N && j <= r + bw; j++) v -= L[j * (bw + 1) + (j - r)] * x[j];
        x[r] = v / L[r * (bw + 1)];
    }
}

/* mixed-radix FFT (Cooley-Tukey, decimation in time, the smallest prime factor first; a prime
   radix r costs r per point per level), length n of a transform of length N = n s with the roots
   tw of N: y[k] = sum_t x[t xs] W^(s t k), W = exp(sign 2 pi i / N), for V lines (x[(t xs) V + v],
   y[k V + v] contiguous). tmp: 2 V r doubles (r the largest prime factor). */
static void lce__fst_fftrec(long n, long s, const double *xr, const double *xi, long xs, double *yr, double *yi,
                            const double *tw, long N, int sign, double *tmp)
{
    enum { V = LCE__FST_V };
    long r = 2, mm, j, k, q;
    int v;
    if (n == 1) { for (v = 0; v < V; v++) { yr[v] = xr[v]; yi[v] = xi[v]; } return; }
    if (n == 2) {
        const double *br = xr + xs * V, *bi = xi + xs * V;
        for (v = 0; v < V; v++) {
            double ar = xr[v], ai = xi[v];
            yr[v] = ar + br[v]; yi[v] = ai + bi[v]; yr[V + v] = ar - br[v]; yi[V + v] = ai - bi[v];
        }
        return;
    }
    while (r * r <= n && n % r) r++;
    if (n % r) {
        /* prime length: direct DFT from the strided input */
        for (k = 0; k < n; k++) {
            double sr[V], si[V];
            long e = 0, step = (s * k) % N;
            for (v = 0; v < V; v++) sr[v] = si[v] = 0;
            for (j = 0; j < n; j++) {
                double c = tw[2 * e], sn = sign * tw[2 * e + 1];
                const double *ar = xr + j * xs * V, *ai = xi + j * xs * V;
                for (v = 0; v < V; v++) { sr[v] += ar[v] * c - ai[v] * sn; si[v] += ar[v] * sn + ai[v] * c; }
                e += step; if (e >= N) e -= N;
            }
            for (v = 0; v < V; v++) { yr[k * V + v] = sr[v]; yi[k * V + v] = si[v]; }
        }
        return;
    }
    mm = n / r;
    for (j = 0; j < r; j++)
        lce__fst_fftrec(mm, s * r, xr + j * xs * V, xi + j * xs * V, xs * r, yr + j * mm * V, yi + j * mm * V, tw, N, sign, tmp);
    for (k = 0; k < mm; k++) {
        double *tr = tmp, *ti = tmp + r * V;
        for (j = 0; j < r; j++) for (v = 0; v < V; v++) { tr[j * V + v] = yr[(j * mm + k) * V + v]; ti[j * V + v] = yi[(j * mm + k) * V + v]; }
        for (q = 0; q < r; q++) {
            double sr[V], si[V];
            long kk = k + q * mm, e = 0, step = (s * kk) % N;
            for (v = 0; v < V; v++) sr[v] = si[v] = 0;
            for (j = 0; j < r; j++) {
                double c = tw[2 * e], sn = sign * tw[2 * e + 1];
                for (v = 0; v < V; v++) {
                    sr[v] += tr[j * V + v] * c - ti[j * V + v] * sn;
                    si[v] += tr[j * V + v] * sn + ti[j * V + v] * c;
                }
                e += step; if (e >= N) e -= N;
            }
            for (v = 0; v < V; v++) { yr[kk * V + v] = sr[v]; yi[kk * V + v] = si[v]; }
        }
    }
}

/* In-place FFTs of length M = 2^k on V lines, sign as lce__fst_fftrec, tw the M roots. Bluestein
   needs the spectrum only to multiply it by the filter's, so no bit reversal: the forward transform
   is decimation in frequency (natural order in, bit-reversed out), the inverse decimation in time
   (bit-reversed in, natural out), and the filter's spectrum is stored bit-reversed. Two radix-2
   stages go in one pass (radix 2^2: the same operations, half the passes over memory), plus one
   radix-2 pass when k is odd: 25 % faster than one pass per stage (M = 512, four lines). */
static void lce__fst_r2_pass(double *re, double *im, long M)
{
    enum { V = LCE__FST_V };
    long i;
    int v;
    for (i = 0; i < M; i += 2) {
        double *r0 = re + i * V, *i0 = im + i * V, *r1 = r0 + V, *i1 = i0 + V;
        for (v = 0; v < V; v++) {
            double ar = r0[v], ai = i0[v];
            r0[v] = ar + r1[v]; i0[v] = ai + i1[v]; r1[v] = ar - r1[v]; i1[v] = ai - i1[v];
        }
    }
}

static void lce__fst_fft2_dif(double *re, double *im, long M, const double *tw, int sign)
{
    enum { V = LCE__FST_V };
    long L, i, j;
    int v;
    for (L = M; L >= 4; L /= 4) {
        /* the stages of length L (twiddle w2 = W_L^j, and W_L^{j + L/4} = w2 (i sign)) and L/2 (w1) */
        long h = L / 4, s2 = M / L, s1 = 2 * s2;
        for (i = 0; i < M; i += L)
            for (j = 0; j < h; j++) {
                double w2r = tw[2 * j * s2], w2i = sign * tw[2 * j * s2 + 1], w3r = -sign * w2i, w3i = sign * w2r;
                double w1r = tw[2 * j * s1], w1i = sign * tw[2 * j * s1 + 1];
                double *r0 = re + (i + j) * V, *i0 = im + (i + j) * V, *r1 = r0 + h * V, *i1 = i0 + h * V;
                double *r2 = r1 + h * V, *i2 = i1 + h * V, *r3 = r2 + h * V, *i3 = i2 + h * V;
                for (v = 0; v < V; v++) {
                    double b0r = r0[v] + r2[v], b0i = i0[v] + i2[v], dr = r0[v] - r2[v], di = i0[v] - i2[v];
                    double b1r = r1[v] + r3[v], b1i = i1[v] + i3[v], er = r1[v] - r3[v], ei = i1[v] - i3[v];
                    double b2r = dr * w2r - di * w2i, b2i = dr * w2i + di * w2r;
                    double b3r = er * w3r - ei * w3i, b3i = er * w3i + ei * w3r;
                    double fr = b0r - b1r, fi = b0i - b1i, gr = b2r - b3r, gi = b2i - b3i;
                    r0[v] = b0r + b1r; i0[v] = b0i + b1i; r1[v] = fr * w1r - fi * w1i; i1[v] = fr * w1i + fi * w1r;
                    r2[v] = b2r + b3r; i2[v] = b2i + b3i; r3[v] = gr * w1r - gi * w1i; i3[v] = gr * w1i + gi * w1r;
                }
            }
    }
    if (L == 2) lce__fst_r2_pass(re, im, M);
}

static void lce__fst_fft2_dit(double *re, double *im, long M, const double *tw, int sign)
{
    enum { V = LCE__FST_V };
    long L = 1, i, j, k = 0;
    int v;
    while ((1L << k) < M) k++;
    if (k & 1) { lce__fst_r2_pass(re, im, M); L = 2; }
    for (; L < M; L *= 4) {
        /* the stages of length 2L (twiddle w1 = W_2L^j) and 4L (w2 = W_4L^j, and w2 (i sign)) */
        long h = L, s1 = M / (2 * h), s2 = M / (4 * h);
        for (i = 0; i < M; i += 4 * h)
            for (j = 0; j < h; j++) {
                double w1r = tw[2 * j * s1], w1i = sign * tw[2 * j * s1 + 1];
                double w2r = tw[2 * j * s2], w2i = sign * tw[2 * j * s2 + 1], w3r = -sign * w2i, w3i = sign * w2r;
                double *r0 = re + (i + j) * V, *i0 = im + (i + j) * V, *r1 = r0 + h * V, *i1 = i0 + h * V;
                double *r2 = r1 + h * V, *i2 = i1 + h * V, *r3 = r2 + h * V, *i3 = i2 + h * V;
                for (v = 0; v < V; v++) {
                    double t1r = r1[v] * w1r - i1[v] * w1i, t1i = r1[v] * w1i + i1[v] * w1r;
                    double t3r = r3[v] * w1r - i3[v] * w1i, t3i = r3[v] * w1i + i3[v] * w1r;
                    double b0r = r0[v] + t1r, b0i = i0[v] + t1i, b1r = r0[v] - t1r, b1i = i0[v] - t1i;
                    double b2r = r2[v] + t3r, b2i = i2[v] + t3i, b3r = r2[v] - t3r, b3i = i2[v] - t3i;
                    double u2r = b2r * w2r - b2i * w2i, u2i = b2r * w2i + b2i * w2r;
                    double u3r = b3r * w3r - b3i * w3i, u3i = b3r * w3i + b3i * w3r;
                    r0[v] = b0r + u2r; i0[v] = b0i + u2i; r2[v] = b0r - u2r; i2[v] = b0i - u2i;
                    r1[v] = b1r + u3r; i1[v] = b1i + u3i; r3[v] = b1r - u3r; i3[v] = b1i - u3i;
                }
            }
    }
}

/* Bluestein's chirp-z: a length-n DFT as a cyclic convolution of length M = 2^k >= 2n - 1, for
   lengths with a large prime factor (the direct DFT costs n per point). Table layout (doubles):
   [0] n, [1] M, c (2n: e^{-i pi j^2 / n}), roots of M (2M), FFT of the chirp filter for sign -1
   and +1 (2M each, bit-reversed order: lce__fst_fft2_dif). */
static double *lce__fst_blue_make(long n)
{
    enum { V = LCE__FST_V };
    long M = 1, j;
    double *T, *c, *tw, *B0, *w;
    int sg;
    while (M < 2 * n - 1) M *= 2;
    T = (double *)LCE_MALLOC((size_t)(2 + 2 * n + 6 * M) * sizeof(double));
    w = (double *)LCE_MALLOC((size_t)2 * V * M * sizeof(double));
    if (!T || !w) { LCE_FREE(T); LCE_FREE(w); return NULL; }
    T[0] = (double)n; T[1] = (double)M;
    c = T + 2; tw = c + 2 * n; B0 = tw + 2 * M;
    for (j = 0; j < n; j++) {
        double th = LCE__PI * (double)((j * j) % (2 * n)) / (double)n;
        c[2 * j] = cos(th); c[2 * j + 1] = -sin(th);
    }
    for (j = 0; j < M; j++) { double th = 2 * LCE__PI * (double)j / (double)M; tw[2 * j] = cos(th); tw[2 * j + 1] = sin(th); }
    for (sg = 0; sg < 2; sg++) {
        /* b_m = e^{-sigma i pi m^2 / n} = c_m (sigma = +1) or conj(c_m) (sigma = -1), m in (-n, n);
           transformed in line 0 of a batch */
        double *br = w, *bi = w + V * M, *Bh = B0 + 2 * M * sg;
        double sgn = sg ? 1.0 : -1.0;
        for (j = 0; j < V * M; j++) br[j] = bi[j] = 0;
        for (j = 0; j < n; j++) {
            double re = c[2 * j], im = sgn > 0 ? c[2 * j + 1] : -c[2 * j + 1];
            br[j * V] = re; bi[j * V] = im;
            if (j) { br[(M - j) * V] = re; bi[(M - j) * V] = im; }
        }
        lce__fst_fft2_dif(br, bi, M, tw, -1);
        for (j = 0; j < M; j++) { Bh[2 * j] = br[j * V]; Bh[2 * j + 1] = bi[j * V]; }
    }
    LCE_FREE(w);
    return T;
}

/* y = DFT of V lines x (length n, element t of line v at x[t V + v]), sign as lce__fst_fftrec;
   w: 2 V M doubles of work */
static void lce__fst_blue(const double *T, const double *xr, const double *xi, double *yr, double *yi, int sign, double *w)
{
    enum { V = LCE__FST_V };
    long n = (long)T[0], M = (long)T[1], j;
    const double *c = T + 2, *tw = c + 2 * n, *Bh = tw + 2 * M + (sign > 0 ? 2 * M : 0);
    double *ar = w, *ai = w + V * M, sc = 1.0 / (double)M;
    int v;
    for (j = 0; j < n; j++) {
        /* a_j = x_j c_j^sigma, c^- = c, c^+ = conj(c) */
        double cr = c[2 * j], ci = sign > 0 ? -c[2 * j + 1] : c[2 * j + 1];
        for (v = 0; v < V; v++) {
            double xr_ = xr[j * V + v], xi_ = xi[j * V + v];
            ar[j * V + v] = xr_ * cr - xi_ * ci; ai[j * V + v] = xr_ * ci + xi_ * cr;
        }
    }
    for (j = n * V; j < M * V; j++) ar[j] = ai[j] = 0;
    lce__fst_fft2_dif(ar, ai, M, tw, -1);
    for (j = 0; j < M; j++) {   /* both spectra bit-reversed */
        double br = Bh[2 * j], bi = Bh[2 * j + 1];
        for (v = 0; v < V; v++) {
            double pr = ar[j * V + v] * br - ai[j * V + v] * bi, pi_ = ar[j * V + v] * bi + ai[j * V + v] * br;
            ar[j * V + v] = pr; ai[j * V + v] = pi_;
        }
    }
    lce__fst_fft2_dit(ar, ai, M, tw, 1);
    for (j = 0; j < n; j++) {
        double cr = c[2 * j], ci = sign > 0 ? -c[2 * j + 1] : c[2 * j + 1];
        for (v = 0; v < V; v++) {
            double vr = ar[j * V + v] * sc, vi = ai[j * V + v] * sc;
            yr[j * V + v] = vr * cr - vi * ci; yi[j * V + v] = vr * ci + vi * cr;
        }
    }
}

/* DFT of V contiguous lines (x[t V + v], y likewise), by Bluestein (blue != NULL) or mixed radix
   (tw: the n roots); tmp: max(2 V r, 2 V M) doubles */
static void lce__fst_fft(const double *blue, long n, const double *xr, const double *xi, double *yr, double *yi,
                         const double *tw, int sign, double *tmp)
{
    if (blue) lce__fst_blue(blue, xr, xi, yr, yi, sign, tmp);
    else lce__fst_fftrec(n, 1, xr, xi, 1, yr, yi, tw, n, sign, tmp);
}

/* largest prime factor of n */
static long lce__fst_maxprime(long n)
{
    long r = 2, mx = 1;
    while (n > 1) {
        while (r * r <= n && n % r) r++;
        if (n % r) r = n;
        if (r > mx) mx = r;
        n /= r;
        r = 2;
    }
    return mx;
}

/* start of x-line L = c + 3 (j + ny k) of a 3-component nodal field (stride 3 along x); -1 for
   L >= nl (a batch's padding) */
static long lce__fst_xline(long L, long nl, long nx, long ny)
{
    return L < nl ? 3 * nx * ((L / 3) % ny + ny * (L / (3 * ny))) + L % 3 : -1;
}

/* one batch B of V y-lines of the half spectrum (L = c + 3 (p + (nx/2 + 1) k), stride 3 nx):
   gather from (sr, si), DFT of the given sign, scatter to (dr, di) */
static void lce__fst_ybatch(const lce_fem_static_t *st, const lce_fem_t *fem, long B, int sign, const double *sr,
                            const double *si, double *dr, double *di, double *gr, double *gi, double *lr, double *li,
                            double *tmp)
{
    enum { V = LCE__FST_V };
    long nx = fem->nx, ny = fem->ny, hx = nx / 2, ly = fem->nz * (hx + 1) * 3, by[V], q;
    int v;
    for (v = 0; v < V; v++) {
        long L = B * V + v;
        by[v] = L < ly ? 3 * ((L / 3) % (hx + 1) + nx * ny * (L / (3 * (hx + 1)))) + L % 3 : -1;
        for (q = 0; q < ny; q++) {
            gr[q * V + v] = by[v] >= 0 ? sr[by[v] + 3 * nx * q] : 0.0;
            gi[q * V + v] = by[v] >= 0 ? si[by[v] + 3 * nx * q] : 0.0;
        }
    }
    lce__fst_fft(st->blue[1], ny, gr, gi, lr, li, st->twy, sign, tmp);
    for (v = 0; v < V; v++) if (by[v] >= 0)
        for (q = 0; q < ny; q++) { dr[by[v] + 3 * nx * q] = lr[q * V + v]; di[by[v] + 3 * nx * q] = li[q * V + v]; }
}

/* z = P^-1 r (z may not alias r); clamped nodes get 0. The input is real, so its spectrum is
   Hermitian, X(-p, -q) = conj X(p, q): only the half p = 0 .. nx/2 is transformed along y and solved,
   and the real lines along x go through the complex FFT in pairs (one as the real, one as the
   imaginary part, separated by that symmetry; inversely, two Hermitian lines give two real ones):
   half the FFT work and half the band solves of a full complex transform. Lines are gathered V at
   a time into contiguous batches (lce__fst_fft). The batches of each pass and the modes are
   independent: with OpenMP they are shared among threads, each computed the same way whatever the
   thread count (bitwise the same result). */
static void lce__fst_fourier_apply(lce_fem_static_t *st, const lce_fem_t *fem, const double *rin, double *z)
{
    enum { V = LCE__FST_V };
    long nx = fem->nx, ny = fem->ny, nz = fem->nz, mx = nx > ny ? nx : ny, hx = nx / 2;
    long nl = nz * ny * 3, nlx = (nl + 2 * V - 1) / (2 * V), ly = nz * (hx + 1) * 3, nly = (ly + V - 1) / V, B;
    double *Xr = st->hre, *Xi = st->him, *Yr = st->hre + st->n3, *Yi = st->him + st->n3;
    double inv = 1.0 / (double)(nx * ny);
    int nzf = (int)(nz - 1 - fem->clamp_top), nthr = st->nthr, par = fem->ntets >= 20000 && st->factors;
    (void)nthr; (void)par;
#ifdef _OPENMP
#pragma omp parallel num_threads(nthr) if (par)
#endif
    {
        double *buf, *gr, *gi, *lr, *li, *tmp, *x;
        long i, pp, q, c, f, t, b0[V], b1[V];
        int v;
#ifdef _OPENMP
        int tid = omp_get_thread_num();
#else
        int tid = 0;
#endif
        /* gr, gi: a batch's input; lr, li: its transform; tmp: FFT work; x: a mode's band rhs */
        buf = st->line + (size_t)st->linesz * tid;
        gr = buf; gi = gr + V * mx; lr = gi + V * mx; li = lr + V * mx; tmp = li + V * mx;
        x = buf + st->linesz - 12 * nz;
        /* forward along x: real lines L0 = 2 m and L1 = 2 m + 1 (L = c + 3 (j + ny k)) as one complex
           line a = r0 + i r1: R0(p) = (A(p) + conj A(-p)) / 2, R1(p) = (A(p) - conj A(-p)) / 2i */
#ifdef _OPENMP
#pragma omp for schedule(static)
#endif
        for (B = 0; B < nlx; B++) {
            for (v = 0; v < V; v++) {
                b0[v] = lce__fst_xline(2 * (B * V + v), nl, nx, ny);
                b1[v] = lce__fst_xline(2 * (B * V + v) + 1, nl, nx, ny);
                for (i = 0; i < nx; i++) {
                    gr[i * V + v] = b0[v] >= 0 ? rin[b0[v] + 3 * i] : 0.0;
                    gi[i * V + v] = b1[v] >= 0 ? rin[b1[v] + 3 * i] : 0.0;
                }
            }
            lce__fst_fft(st->blue[0], nx, gr, gi, lr, li, st->twx, -1, tmp);
            for (v = 0; v < V; v++) {
                if (b0[v] < 0) continue;
                for (pp = 0; pp <= hx; pp++) {
                    long np = (nx - pp) % nx;
                    double ar = lr[pp * V + v], ai = li[pp * V + v], cr = lr[np * V + v], ci = li[np * V + v];
                    Xr[b0[v] + 3 * pp] = 0.5 * (ar + cr); Xi[b0[v] + 3 * pp] = 0.5 * (ai - ci);
                    if (b1[v] >= 0) { Xr[b1[v] + 3 * pp] = 0.5 * (ai + ci); Xi[b1[v] + 3 * pp] = -0.5 * (ar - cr); }
                }
            }
        }
        /* along y, the half p = 0 .. nx/2: lines L = c + 3 (p + (nx/2 + 1) k) */
#ifdef _OPENMP
#pragma omp for schedule(static)
#endif
        for (B = 0; B < nly; B++) lce__fst_ybatch(st, fem, B, -1, Xr, Xi, Yr, Yi, gr, gi, lr, li, tmp);
        /* band solve per mode (p <= nx/2, all q) over the free layers k = 1 .. nzf; the clamped
           layers (k = 0, and nz - 1 when the top is clamped) are zero */
#ifdef _OPENMP
#pragma omp for schedule(dynamic, 4)
#endif
        for (t = 0; t < (hx + 1) * ny; t++) {
            long m0;
            pp = t % (hx + 1); q = t / (hx + 1); m0 = pp + nx * q;
            for (f = 0; f < nzf; f++) for (c = 0; c < 3; c++) {
                long a = 3 * (m0 + nx * ny * (f + 1)) + c;
                x[6 * f + c] = Yr[a]; x[6 * f + 3 + c] = Yi[a];
            }
            {
                /* factors stored (parallel), else factored here in st->band (serial: par = 0) */
                const double *Lf = st->factors ? st->factors + (size_t)m0 * 6 * nzf * (st->sbw + 1) : st->band;
                int ok = st->factors ? 1 : lce__fst_mode_factor(st, fem, pp, q, st->band, nzf);
                /* not positive definite cannot happen with the PSD-projected tangent; else identity */
                if (ok && Lf[0] > 0) lce__fst_mode_solve(Lf, x, nzf, st->sbw);
            }
            for (f = 0; f < nzf; f++) for (c = 0; c < 3; c++) {
                long a = 3 * (m0 + nx * ny * (f + 1)) + c;
                Yr[a] = x[6 * f + c]; Yi[a] = x[6 * f + 3 + c];
            }
            for (c = 0; c < 3; c++) {
                Yr[3 * m0 + c] = Yi[3 * m0 + c] = 0;
                if (fem->clamp_top) Yr[3 * (m0 + nx * ny * (nz - 1)) + c] = Yi[3 * (m0 + nx * ny * (nz - 1)) + c] = 0;
            }
        }
        /* inverse along y (+ sign) into X, the half p = 0 .. nx/2 */
#ifdef _OPENMP
#pragma omp for schedule(static)
#endif
        for (B = 0; B < nly; B++) lce__fst_ybatch(st, fem, B, 1, Yr, Yi, Xr, Xi, gr, gi, lr, li, tmp);
        /* inverse along x of two Hermitian lines X0, X1 at once: a = X0 + i X1 (the half p > nx/2
           from X(p) = conj X(nx - p)), inverse FFT, x0 = Re, x1 = Im; then / (nx ny) */
#ifdef _OPENMP
#pragma omp for schedule(static)
#endif
        for (B = 0; B < nlx; B++) {
            for (v = 0; v < V; v++) {
                b0[v] = lce__fst_xline(2 * (B * V + v), nl, nx, ny);
                b1[v] = lce__fst_xline(2 * (B * V + v) + 1, nl, nx, ny);
                for (pp = 0; pp < nx; pp++) {
                    long sp = pp <= hx ? pp : nx - pp;
                    double sg = pp <= hx ? 1.0 : -1.0;  /* conjugate for the upper half */
                    double r0 = 0, i0 = 0, r1 = 0, i1 = 0;
                    if (b0[v] >= 0) { r0 = Xr[b0[v] + 3 * sp]; i0 = sg * Xi[b0[v] + 3 * sp]; }
                    if (b1[v] >= 0) { r1 = Xr[b1[v] + 3 * sp]; i1 = sg * Xi[b1[v] + 3 * sp]; }
                    gr[pp * V + v] = r0 - i1; gi[pp * V + v] = i0 + r1;
                }
            }
            lce__fst_fft(st->blue[0], nx, gr, gi, lr, li, st->twx, 1, tmp);
            for (v = 0; v < V; v++)
                for (i = 0; i < nx; i++) {
                    if (b0[v] >= 0) z[b0[v] + 3 * i] = lr[i * V + v] * inv * st->dinv[b0[v] + 3 * i];
                    if (b1[v] >= 0) z[b1[v] + 3 * i] = li[i * V + v] * inv * st->dinv[b1[v] + 3 * i];
                }
        }
    }
}

/* per-node 3x3 stiffness blocks K_a = sum_t V0 (B c c^T + mu_eff |g_a|^2 I), c = cof F g_a, with F of
   the tets at u (u = NULL: F = Fbar) */
static void lce__fst_blocks(const lce_fem_t *fem, const lce_material_t *m, const double *u, double *K)
{
    long t, a;
    double V0 = fem->h[0] * fem->h[1] * fem->h[2] / 6.0, mu = lce__fem_mu_eff(m);
    double B = m->bulk > 0 ? m->bulk : 0;
    memset(K, 0, 9 * fem->nnodes * sizeof(double));
    for (t = 0; t < fem->ntets; t++) {
        long cell = t / 6;
        int p = (int)(t % 6), i = (int)(cell % fem->nx), j = (int)((cell / fem->nx) % fem->ny);
        int k = (int)(cell / ((long)fem->nx * fem->ny)), c[4], n, q, r;
        long nd[4];
        double F[9], cof[9], g[4][3], sg[3];
        lce__fem_corners(lce__fem_start(fem, i, j), p, c);
        for (n = 0; n < 4; n++)
            nd[n] = lce_fem_node(fem, i + (c[n] & 1), j + ((c[n] >> 1) & 1), k + ((c[n] >> 2) & 1));
        for (n = 0; n < 3; n++) {
            int ax = lce__fem_perm[p][n];
            sg[n] = ((c[n + 1] >> ax) & 1) ? 1.0 : -1.0;
            for (r = 0; r < 3; r++) {
                double col = fem->Fbar[3 * r + ax];
                if (u) col += sg[n] * (u[3 * nd[n + 1] + r] - u[3 * nd[n] + r]) / fem->h[ax];
                F[3 * r + ax] = col;
            }
        }
        /* cof F = [F1 x F2, F2 x F0, F0 x F1] as rows of columns: cof_{r s} = dJ/dF_{r s} */
        for (n = 0; n < 3; n++) {
            int s1 = (n + 1) % 3, s2 = (n + 2) % 3;
            double c1[3] = {F[s1], F[3 + s1], F[6 + s1]}, c2[3] = {F[s2], F[3 + s2], F[6 + s2]};
            cof[n] = c1[1] * c2[2] - c1[2] * c2[1];
            cof[3 + n] = c1[2] * c2[0] - c1[0] * c2[2];
            cof[6 + n] = c1[0] * c2[1] - c1[1] * c2[0];
        }
        for (n = 0; n < 4; n++) for (r = 0; r < 3; r++) g[n][r] = 0;
        for (n = 0; n < 3; n++) {
            int ax = lce__fem_perm[p][n];
            g[n][ax] -= sg[n] / fem->h[ax];
            g[n + 1][ax] += sg[n] / fem->h[ax];
        }
        for (n = 0; n < 4; n++) {
            double cv[3], gg = g[n][0] * g[n][0] + g[n][1] * g[n][1] + g[n][2] * g[n][2];
            double *Ka = K + 9 * nd[n];
            for (r = 0; r < 3; r++) cv[r] = cof[3 * r] * g[n][0] + cof[3 * r + 1] * g[n][1] + cof[3 * r + 2] * g[n][2];
            for (r = 0; r < 3; r++) for (q = 0; q < 3; q++) Ka[3 * r + q] += V0 * (B * cv[r] * cv[q] + (r == q) * mu * gg);
        }
    }
    for (a = 0; a < fem->nnodes; a++) if (lce_fem_node_fixed(fem, a)) {
        memset(K + 9 * a, 0, 9 * sizeof(double));
        K[9 * a] = K[9 * a + 4] = K[9 * a + 8] = 1;
    }
}

/* st->T = K_cur^-1/2 K_ref^1/2 per node (with Fourier), or K_cur^-1 (without) */
static lce_result lce__fst_blocks_setup(lce_fem_static_t *st, const lce_fem_t *fem, const lce_material_t *m)
{
    long a, nn = fem->nnodes;
    double *Kr;
    if (!st->T) { st->T = (double *)LCE_MALLOC(9 * nn * sizeof(double)); if (!st->T) return LCE_ERR_NOMEM; }
    Kr = (double *)LCE_MALLOC(9 * nn * sizeof(double));
    if (!Kr) return LCE_ERR_NOMEM;
    lce__fst_blocks(fem, m, fem->u, st->T);
    lce__fst_blocks(fem, m, NULL, Kr);
    for (a = 0; a < nn; a++) {
        double w[3], V[9], wr[3], Vr[9], A[9], Bm[9];
        int r, q, k;
        lce_eig3_sym(st->T + 9 * a, w, V);
        lce_eig3_sym(Kr + 9 * a, wr, Vr);
        for (k = 0; k < 3; k++) { if (!(w[k] > 0)) w[k] = 1e-300; if (!(wr[k] > 0)) wr[k] = 1e-300; }
        for (r = 0; r < 3; r++) for (q = 0; q < 3; q++) {
            double x = 0, y = 0;
            for (k = 0; k < 3; k++) {
                x += V[3 * r + k] * V[3 * q + k] / (st->fourier ? sqrt(w[k]) : w[k]);
                y += Vr[3 * r + k] * Vr[3 * q + k] * sqrt(wr[k]);
            }
            A[3 * r + q] = x; Bm[3 * r + q] = y;
        }
        if (st->fourier) lce_m3_mul(st->T + 9 * a, A, Bm);
        else memcpy(st->T + 9 * a, A, sizeof A);
    }
    LCE_FREE(Kr);
    st->blocks = 1;
    return LCE_OK;
}

/* ---- Tangent preconditioner (precond = 5) -------------------------------------------------
   WHY. On a creased state the Fourier preconditioner (the homogeneous slab's stiffness) misses
     the fold, and no local patch repairs it: the exact tangent K of a region around the fold
     (nodes of tets with |F - Fbar| > 0.25 to 1.5, 10-70 % of the dofs) added to the Fourier
     inverse, or put in its place there, took 600-1600 evaluations on the crease stage 2.40 ->
     2.45 (30 x 1 x 31) against 2773 for the Fourier one alone; the exact tangent of the whole
     slab took 43 (plus 76 to build it). The fold couples to the whole slab.
   WHAT. Plane strain (ny = 1): H0 = K^-1, K = -df/du (the law's exact tangent with the nodal bulk
     term, clamped nodes removed). 3D, tangent_modes = 1 (default): the tangent on the fields that
     do not vary along y, the Galerkin coarse space S (S copies an (x, z) field to every y):
     H0 = S (S^T K S)^-1 S^T + Q P^-1 Q, P the Fourier preconditioner, Q = I - S S^T / ny the
     removal of the mean over y. A crease along y (n0 = x: make run, the paper's slab) lives in the
     coarse space, the rest of the slab in the Fourier part. tangent_modes = M > 1 (0: all ny/2 + 1):
     the y-Fourier modes q < M of the tangent of a state uniform along y, K^_q = sum_d K_d
     e^{-i 2 pi q d / ny} (K_d the coupling of a plane to the plane d away, d = -2 .. 2), each an
     (x, z) Hermitian band matrix, solved exactly, and P on the other modes (none left with all of
     them): H0 block-circulant in y, the exact K^-1 for a state uniform along y on the Kuhn split
     (the same tets in every cell). The default mirrored split repeats only every second plane
     (its cells alternate between mirror images): there the blocks are the mean over the two
     kinds of plane (0, 5, 10, .. alternate), a preconditioner, not K^-1 (period-2 blocks, twice
     the size and band, would be exact for even ny at ~4x the cost to factor and ~2x to apply:
     not built). Either
     way the two parts act on complementary subspaces, so H0 is symmetric positive definite. Each
     block is symmetrised (its Hermitian part) and shifted by s I if it is not positive definite
     (a noisy start state: s = 1e-3 to 1e-2 max K_ii measured; s from half the last build's, or
     1e-4 max K_ii, doubled until mode 0's Cholesky factorisation succeeds, then the others').
   WHEN. Built at the start of each call, rebuilt when a node has moved more than min(h) from
     where it was built (checked every 25 iterations: a crease nucleating within the stage).
   HOW. Columns by forward differences (step 1e-7 min h) of lce_fem_forces, coloured: a node's
     force depends on the nodes within two cells (its tets, and the nodal J of their nodes), so
     the (x, z) nodes of one colour are 5 apart along x and z (the last nx mod 5 columns get
     colours of their own, so the periodic wrap keeps them apart), and one evaluation gives all
     their columns: (5 + nx mod 5) x 5 x 3 evaluations plus one, counted in the evaluations (and
     in fem->steps), whatever the modes. One mode: perturbed at every y together, the forces
     summed over y. More: perturbed on the planes 0, 5, 10, .. (5 apart, so that no node feels
     two of them), the forces read on the planes -2 .. 2 from each and averaged over them. Rows
     layer by layer, each layer's ring folded, band width 3 (2 nx + 5); band Cholesky O(N b^2),
     N = 3 nx (nz - 1), a complex mode (of the q, ny - q pair) 4 N b^2: for nx = 30 0.04 s a
     mode, ~6 s for the paper's 151; modes kept while their cost sum N b^2 (1 + 4 per complex
     mode) stays under 2e10 (the paper's 151 x 151 x 31: mode 0 alone), none when one real mode
     exceeds it (then Fourier alone). Not with
     self-contact (its coupling is not within two cells).
   RESUME. The packed state holds the state the tangent was built at and its shift's start, so a
     resumed call rebuilds the same K (not counted again) and equals the unbroken run bitwise.
   COST. One application: two band solves (4 N b flops) per real mode, 16 N b per complex mode
     (1.3 ms for nx = 30: the add chain of the row sums bounds them, not memory), the Fourier
     preconditioner on the rest, the y sums. Measured on make run's scene (30 x 15 x 31): 11,006
     evaluations against 40,578 with the Fourier one and damped dynamics on the creased stages,
     49-51 s against 84.0 s (two threads, quiet machine); every stage's E/V equal to 12 digits.
     All 8 modes on its crease stage (make bench, (b3)): 337 evaluations against 1354 with one
     and 3652 damped, but an application costs about five force evaluations, so the wall time is
     about that of damped dynamics (docs/VALIDATION.md); on make run as a whole 5383 evaluations
     and 2.2x the wall time of one mode (its flat stages' ~400 evaluations stay: the mirrored
     split's mesh-scale modes). Oversubscribed threads (two beside another job) make
     every parallel region wait for a descheduled thread: run one. */
/* the x colour of column i: i mod 5, the last nx mod 5 columns one colour each (see HOW) */
static int lce__fst_xcolour(int i, int nx)
{
    return i < nx - nx % 5 ? i % 5 : 5 + i - (nx - nx % 5);
}

/* the y-Fourier modes of the tangent: q = 0 .. ntanq-1; q real (rows as the dofs) when 2 q is a
   multiple of ny, else complex (re, im interleaved; it stands for the pair q, ny - q) */
static int lce__fst_tan_real(int q, int ny) { return q == 0 || 2 * q == ny; }

/* where mode q starts in an array of modes of n (real) or 2 n (complex) doubles each: mode 0
   first, then the complex ones, the real q = ny/2 last (so the formula holds for it too) */
static long lce__fst_tan_off(int q, long n) { return q == 0 ? 0 : n + 2 * n * (q - 1); }

static lce_result lce__fst_tangent_setup(lce_fem_static_t *st, lce_fem_t *fem, const lce_material_t *m, long *evals)
{
    /* a resumed call rebuilds the tangent exactly where the interrupted one had built it */
    const int resume = st->tan_resume;
    const double *u = resume ? st->tanu : fem->u;
    long nn = fem->nnodes, n3 = 3 * nn, a, N = 0, bw = 0, i, r, c, tot = 0, nh;
    int nx = fem->nx, nz = fem->nz, ny = fem->ny, cx = 5 + nx % 5, ci, ck, q, tries, jj, nq, mq;
    int np, noff, offs[5], d, full, pstep;
    double *f0 = NULL, *f1 = NULL, *up = NULL, *R = NULL, *H = NULL, *ph = NULL, E, eps, dmax = 0, shift = 0;
    double hmin = fmin(fmin(fem->h[0], fem->h[1]), fem->h[2]);
    lce_result res = LCE_OK;
    long n2 = (long)nx * nz;   /* the (x, z) lattice: the nodes of the j = 0 plane */
    st->ntan = 0; st->tan_resume = 0;
    if (fem->contact > 0) return LCE_OK;
    if (!st->tanpos) { st->tanpos = (long *)LCE_MALLOC(3 * n2 * sizeof(long)); if (!st->tanpos) return LCE_ERR_NOMEM; }
    /* rows layer by layer, each layer's ring folded (0, nx-1, 1, nx-2, ...) so that periodic
       neighbours are near: band width 3 (2 nx + 5) instead of up to 3 (3 nx). tanpos is indexed
       by the (x, z) node i + nx k (the plane j = 0; with ny = 1 the node itself) */
    for (a = 0; a < nz; a++) for (i = 0; i < nx; i++) {
        long ii = i % 2 ? nx - 1 - i / 2 : i / 2, a2 = ii + nx * a;
        int fixed = lce_fem_node_fixed(fem, lce_fem_node(fem, (int)ii, 0, (int)a));
        for (q = 0; q < 3; q++) st->tanpos[3 * a2 + q] = fixed ? -1 : N++;
    }
    if (N == 0) return LCE_OK;
    /* band width over the coupled pairs (a, b within two cells, wrapped in x) */
    for (a = 0; a < n2; a++) {
        int ii = (int)(a % nx), kk = (int)(a / nx), di, dk;
        if (st->tanpos[3 * a] < 0) continue;
        for (dk = -2; dk <= 2; dk++) for (di = -2; di <= 2; di++) {
            long b, dd;
            if (kk + dk < 0 || kk + dk >= nz) continue;
            b = ((ii + di) % nx + nx) % nx + (long)nx * (kk + dk);
            if (st->tanpos[3 * b] < 0) continue;
            dd = labs(st->tanpos[3 * b] - st->tanpos[3 * a]) + 2;
            if (dd > bw) bw = dd;
        }
    }
    /* the modes: as many as the factorisations' cost allows (a real mode N bw^2 flops, a complex
       one 4 N bw^2), at most all ny / 2 + 1 of them */
    nq = st->tanq_max > 0 && st->tanq_max < ny / 2 + 1 ? st->tanq_max : ny / 2 + 1;
    for (mq = 0, nh = 0; mq < nq; mq++) {
        double cost = (double)N * bw * bw * (lce__fst_tan_real(mq, ny) ? 1 : 4);
        if (nh + cost > 2e10) break;
        nh += (long)cost;
    }
    nq = mq;
    if (nq == 0) return LCE_OK;
    full = nq == ny / 2 + 1;
    tot = lce__fst_tan_off(nq - 1, N * (bw + 1)) + (lce__fst_tan_real(nq - 1, ny) ? 1 : 2) * N * (bw + 1);
    /* the planes perturbed together and the plane offsets their forces are read at. One mode
       (ny > 1): every plane, the forces summed over all (the Galerkin block S^T K S / ny, exact
       also where the state varies along y). More: ny >= 5, planes 0, 5, ... (5 apart across the
       wrap too) and offsets -2 .. 2; ny < 5, the plane 0 and every plane j (offset j: couplings
       that wrap onto one plane add, as they do in the modes); the blocks K_d are then the mean
       over the perturbed planes, exact for a state uniform along y */
    if (nq == 1) { pstep = 1; np = ny; noff = 1; offs[0] = 0; }
    else if (ny >= 5) { pstep = 5; np = ny / 5; noff = 5; for (d = 0; d < 5; d++) offs[d] = d - 2; }
    else { pstep = 5; np = 1; noff = ny; for (d = 0; d < ny; d++) offs[d] = d; }
    LCE_FREE(st->tanL); LCE_FREE(st->tanx); LCE_FREE(st->tanw); LCE_FREE(st->tantw);
    st->tanL = (double *)LCE_MALLOC((size_t)tot * sizeof(double));
    st->tanx = (double *)LCE_MALLOC((size_t)(2 * N + 4) * nq * sizeof(double));   /* solves, two columns' coefficients */
    st->tantw = (double *)LCE_MALLOC((size_t)2 * ny * sizeof(double));
    st->tanw = !full ? (double *)LCE_MALLOC(n3 * sizeof(double)) : NULL;
    if (!st->tanL || !st->tanx || !st->tantw || (!full && !st->tanw)) { res = LCE_ERR_NOMEM; goto out; }
    if (!full && !st->fourier) goto out;  /* the rest needs the Fourier preconditioner */
    for (jj = 0; jj < ny; jj++) { st->tantw[2 * jj] = cos(2 * LCE__PI * jj / ny); st->tantw[2 * jj + 1] = sin(2 * LCE__PI * jj / ny); }
    nh = N * (bw + 1);   /* one mode's Hermitian band: H[r][r - c], re and im */
    H = (double *)LCE_MALLOC((size_t)2 * nh * nq * sizeof(double));
    f0 = (double *)LCE_MALLOC(n3 * sizeof(double)); f1 = (double *)LCE_MALLOC(n3 * sizeof(double));
    up = (double *)LCE_MALLOC(n3 * sizeof(double)); R = (double *)LCE_MALLOC((size_t)3 * n2 * noff * sizeof(double));
    ph = (double *)LCE_MALLOC((size_t)2 * noff * nq * sizeof(double));
    if (!H || !f0 || !f1 || !up || !R || !ph) { res = LCE_ERR_NOMEM; goto out; }
    memset(H, 0, (size_t)2 * nh * nq * sizeof(double));
    for (d = 0; d < noff; d++) for (mq = 0; mq < nq; mq++) {   /* e^{i theta_q offs[d]}: cos, sin */
        int t = (int)(((long)mq * offs[d] % ny + ny) % ny);
        ph[2 * (nq * d + mq)] = st->tantw[2 * t]; ph[2 * (nq * d + mq) + 1] = st->tantw[2 * t + 1];
    }
    res = lce_fem_forces(fem, m, u, f0, &E);
    (*evals)++;
    if (res != LCE_OK) goto out;
    eps = 1e-7 * hmin;
    for (ck = 0; ck < 5; ck++) for (ci = 0; ci < cx; ci++) for (q = 0; q < 3; q++) {
        int any = 0, p;
        memcpy(up, u, n3 * sizeof(double));
        for (a = 0; a < n2; a++) {
            int ii = (int)(a % nx), kk = (int)(a / nx);
            if (st->tanpos[3 * a] < 0 || lce__fst_xcolour(ii, nx) != ci || kk % 5 != ck) continue;
            for (p = 0; p < np; p++) up[3 * lce_fem_node(fem, ii, pstep * p, kk) + q] += eps;
            any = 1;
        }
        if (!any) continue;
        res = lce_fem_forces(fem, m, up, f1, &E);
        (*evals)++;
        if (res != LCE_OK) goto out;
        /* R[d]: the force change at plane offset offs[d] from the perturbed planes, their mean */
        for (a = 0; a < n2; a++) {
            int ii = (int)(a % nx), kk = (int)(a / nx), qq;
            for (d = 0; d < noff; d++) for (qq = 0; qq < 3; qq++) {
                double s = 0;
                for (p = 0; p < np; p++) {
                    long nd = lce_fem_node(fem, ii, pstep * p + offs[d], kk);
                    s += f1[3 * nd + qq] - f0[3 * nd + qq];
                }
                R[(size_t)3 * n2 * d + 3 * a + qq] = np == 1 ? s : s / np;
            }
        }
        for (a = 0; a < n2; a++) {
            int ii = (int)(a % nx), kk = (int)(a / nx), di, dk, qq;
            if (st->tanpos[3 * a] < 0) continue;
            for (dk = -2; dk <= 2; dk++) for (di = -2; di <= 2; di++) {
                int i2 = ((ii + di) % nx + nx) % nx, k2 = kk + dk;
                long b;
                if (k2 < 0 || k2 >= nz || k2 % 5 != ck || lce__fst_xcolour(i2, nx) != ci) continue;
                b = i2 + (long)nx * k2;
                if ((c = st->tanpos[3 * b + q]) < 0) continue;
                /* K entry (row r at plane p + offs[d], column c at plane p) = -R / eps; mode q's
                   Hermitian part: H_rc += v e^{-i theta offs[d]} / 2 below the diagonal and its
                   conjugate above, the diagonal's real part once */
                for (qq = 0; qq < 3; qq++) for (d = 0; d < noff; d++) {
                    double v = -0.5 * R[(size_t)3 * n2 * d + 3 * a + qq] / eps;  /* half of K_rc */
                    r = st->tanpos[3 * a + qq];
                    if (r == c) v *= 2;  /* the diagonal is measured once */
                    for (mq = 0; mq < nq; mq++) {
                        double cs = ph[2 * (nq * d + mq)], sn = ph[2 * (nq * d + mq) + 1], *Hm = H + 2 * nh * mq;
                        if (r > c) { Hm[r * (bw + 1) + (r - c)] += v * cs; Hm[nh + r * (bw + 1) + (r - c)] -= v * sn; }
                        else if (r < c) { Hm[c * (bw + 1) + (c - r)] += v * cs; Hm[nh + c * (bw + 1) + (c - r)] += v * sn; }
                        else Hm[r * (bw + 1)] += v * cs;
                    }
                }
                break;  /* one node of this colour within two cells */
            }
        }
    }
    for (i = 0; i < N; i++) if (H[i * (bw + 1)] > dmax) dmax = H[i * (bw + 1)];
    /* start from half the shift the last call needed (stages of a ramp need similar ones) */
    shift = resume ? st->tanshift0 : st->tanshift > 0 ? 0.5 * st->tanshift : 0;
    st->tanshift0 = shift;
    for (tries = 0; tries < 60; tries++) {
        /* every mode's band Cholesky with the same shift s I (the 3D tangent's K + s I), in double
           (factors kept in float took (b3) from 328 evaluations to thousands: bulk 100 mu) */
        int ok = 1, m0;
        /* the shift is searched on mode 0 (the y-invariant fields: where a crease's softness is),
           the other modes then factored with it, all again with a doubled shift if one fails */
        for (m0 = 0; m0 < 2 && ok; m0++) {
#ifdef _OPENMP
#pragma omp parallel for schedule(dynamic, 1) reduction(&&:ok) if (nq > 2)
#endif
            for (mq = m0; mq < (m0 ? nq : 1); mq++) {
                const double *Hr = H + 2 * nh * mq, *Hi = Hr + nh;
                long k;
                double *W = st->tanL + lce__fst_tan_off(mq, nh);
                if (lce__fst_tan_real(mq, ny)) {
                    memcpy(W, Hr, (size_t)nh * sizeof(double));
                    if (shift > 0) for (k = 0; k < N; k++) W[k * (bw + 1)] += shift;
                    if (!lce__band_cholesky(W, N, bw)) ok = 0;
                } else {
                    for (k = 0; k < nh; k++) { W[2 * k] = Hr[k]; W[2 * k + 1] = Hi[k]; }
                    if (shift > 0) for (k = 0; k < N; k++) W[2 * k * (bw + 1)] += shift;
                    if (!lce__band_cholesky_c(W, N, bw)) ok = 0;
                }
            }
        }
        if (ok) break;
        shift = shift == 0 ? 1e-4 * dmax : 2 * shift;
    }
    if (tries == 60) goto out;  /* not positive definite even shifted: Fourier instead */
    if (!st->tanu && !(st->tanu = (double *)LCE_MALLOC(n3 * sizeof(double)))) { res = LCE_ERR_NOMEM; goto out; }
    if (u != st->tanu) memcpy(st->tanu, u, n3 * sizeof(double));
    st->ntan = N; st->tanbw = bw; st->tanshift = shift; st->ntanq = nq;
out:
    if (resume) *evals = 0;   /* counted by the interrupted call already */
    LCE_FREE(f0); LCE_FREE(f1); LCE_FREE(up); LCE_FREE(R); LCE_FREE(H); LCE_FREE(ph);
    return res;
}

/* the tangent is stale once a node moved more than h from where it was built (a crease
   nucleating in the stage: 4353 -> 1826 evaluations on make run's 2.35 stage; with h/4 or h/2
   the creased stage of bench_static (b) rebuilt needlessly, 185 evaluations instead of 119) */
static int lce__fst_tangent_stale(const lce_fem_static_t *st, const lce_fem_t *fem, double hmin)
{
    long i;
    for (i = 0; i < st->n3; i++) if (fabs(fem->u[i] - st->tanu[i]) > hmin) return 1;
    return 0;
}

/* one column of the field (a dof of the (x, z) lattice at every y: v[sj j], j < ny) and its
   modes' coefficients c (mode 0, then re, im of each complex mode, then the real q = ny/2):
   analysis c_q = sum_j v(j) e^{-i theta_q j}, and synthesis v(j) += s sum over q and its
   conjugate ny - q of c_q e^{i theta_q j} */
static void lce__fst_tan_col_analyse(const lce_fem_static_t *st, int ny, const double *v, long sj, double *c)
{
    int mq, jj, t, k = 1;
    double sum = 0;
    for (jj = 0; jj < ny; jj++) sum += v[sj * jj];
    c[0] = sum;
    for (mq = 1; mq < st->ntanq; mq++) {
        double re = 0, im = 0;
        for (jj = 0, t = 0; jj < ny; jj++) {
            re += v[sj * jj] * st->tantw[2 * t]; im -= v[sj * jj] * st->tantw[2 * t + 1];
            t += mq; if (t >= ny) t -= ny;
        }
        c[k++] = re;
        if (!lce__fst_tan_real(mq, ny)) c[k++] = im;
    }
}

static void lce__fst_tan_col_synth(const lce_fem_static_t *st, int ny, double *v, long sj, const double *c, double s)
{
    int mq, jj, t, k;
    for (jj = 0; jj < ny; jj++) v[sj * jj] += s * c[0];
    for (mq = 1, k = 1; mq < st->ntanq; mq++) {
        int real = lce__fst_tan_real(mq, ny);
        double cr = real ? c[k] : 2 * c[k], ci = real ? 0 : 2 * c[k + 1];
        for (jj = 0, t = 0; jj < ny; jj++) {
            v[sj * jj] += s * (cr * st->tantw[2 * t] - ci * st->tantw[2 * t + 1]);
            t += mq; if (t >= ny) t -= ny;
        }
        k += real ? 1 : 2;
    }
}

/* the column's coefficients from / to the solves' layout (mode 0 at p, mode q >= 1 at
   N + 2 N (q - 1) + p (real) or + 2 p, 2 p + 1 (complex)) */
static void lce__fst_tan_col_io(const lce_fem_static_t *st, int ny, double *x, long p, double *c, int to_x)
{
    long N = st->ntan;
    int mq, k = 1;
    if (to_x) x[p] = c[0]; else c[0] = x[p];
    for (mq = 1; mq < st->ntanq; mq++) {
        double *xm = x + lce__fst_tan_off(mq, N);
        if (lce__fst_tan_real(mq, ny)) { if (to_x) xm[p] = c[k]; else c[k] = xm[p]; k++; }
        else {
            if (to_x) { xm[2 * p] = c[k]; xm[2 * p + 1] = c[k + 1]; } else { c[k] = xm[2 * p]; c[k + 1] = xm[2 * p + 1]; }
            k += 2;
        }
    }
}

/* x = M^-1 x for the band Cholesky factor L of M (N rows, band width bw) */
static void lce__band_solve(const double *L, long N, long bw, double *x)
{
    long r, j;
    for (r = 0; r < N; r++) {
        const double *Lr = L + r * (bw + 1);
        double v = x[r];
        for (j = (r - bw > 0 ? r - bw : 0); j < r; j++) v -= Lr[r - j] * x[j];
        x[r] = v / Lr[0];
    }
    for (r = N - 1; r >= 0; r--) {   /* L^T x = y by columns of L^T: the rows of L, contiguous */
        const double *Lr = L + r * (bw + 1);
        double xr = x[r] / Lr[0];
        long j0 = r - bw > 0 ? r - bw : 0;
        x[r] = xr;
        for (j = j0; j < r; j++) x[j] -= Lr[r - j] * xr;
    }
}

/* the same for the complex factor of lce__band_cholesky_c: L y = x, then L^H x = y */
static void lce__band_solve_c(const double *L, long N, long bw, double *x)
{
    long r, j, w = bw + 1;
    for (r = 0; r < N; r++) {
        const double *Lr = L + 2 * r * w;
        double vr = x[2 * r], vi = x[2 * r + 1];
        for (j = (r - bw > 0 ? r - bw : 0); j < r; j++) {
            const double *a = Lr + 2 * (r - j);
            vr -= a[0] * x[2 * j] - a[1] * x[2 * j + 1]; vi -= a[0] * x[2 * j + 1] + a[1] * x[2 * j];
        }
        x[2 * r] = vr / Lr[0]; x[2 * r + 1] = vi / Lr[0];
    }
    for (r = N - 1; r >= 0; r--) {   /* x_j -= conj(L_rj) x_r */
        const double *Lr = L + 2 * r * w;
        double xr = x[2 * r] / Lr[0], xi = x[2 * r + 1] / Lr[0];
        long j0 = r - bw > 0 ? r - bw : 0;
        x[2 * r] = xr; x[2 * r + 1] = xi;
        for (j = j0; j < r; j++) {
            const double *a = Lr + 2 * (r - j);
            x[2 * j] -= a[0] * xr + a[1] * xi; x[2 * j + 1] -= a[0] * xi - a[1] * xr;
        }
    }
}

static void lce__fst_fourier_apply(lce_fem_static_t *st, const lce_fem_t *fem, const double *rin, double *z);
/* the y-Fourier modes q < ntanq of in solved with the tangent's blocks, K^_q^-1 in^_q; when
   these are all the modes (ny = 1: out = K^-1 in), that is all; else the Fourier inverse on the
   other modes, Q P^-1 Q in with Q the projection that removes the tangent's modes: the two act
   on complementary subspaces, so their sum is symmetric positive definite */
static void lce__fst_tangent_apply(lce_fem_static_t *st, const lce_fem_t *fem, const double *in, double *out)
{
    long N = st->ntan, bw = st->tanbw, n3 = st->n3, nx = fem->nx, sj = 3 * nx, a2, n2 = nx * fem->nz;
    int mq, q, jj, ny = fem->ny, full = st->ntanq == ny / 2 + 1, nc = 1;
    double *x = st->tanx, *c = st->tanx + 2 * N * st->ntanq, *c2 = c + 2 * st->ntanq;
    const double s = 1.0 / ny;
    for (mq = 1; mq < st->ntanq; mq++) nc += lce__fst_tan_real(mq, ny) ? 1 : 2;   /* a column's coefficients */
    /* the modes of in (and, with the Fourier part, w = Q in = in minus them), column by column */
    for (a2 = 0; a2 < n2; a2++) for (q = 0; q < 3; q++) {
        long p = st->tanpos[3 * a2 + q], o = 3 * (a2 % nx + nx * ny * (a2 / nx)) + q;
        double *w = full ? NULL : st->tanw + o;
        if (p < 0) { if (w) for (jj = 0; jj < ny; jj++) w[sj * jj] = 0.0; continue; }
        lce__fst_tan_col_analyse(st, ny, in + o, sj, c);
        lce__fst_tan_col_io(st, ny, x, p, c, 1);
        if (w) { for (jj = 0; jj < ny; jj++) w[sj * jj] = in[o + sj * jj]; lce__fst_tan_col_synth(st, ny, w, sj, c, -s); }
    }
#ifdef _OPENMP
#pragma omp parallel for schedule(dynamic, 1) if (st->ntanq > 1)
#endif
    for (mq = 0; mq < st->ntanq; mq++) {   /* mode 0 real, 1 .. complex, the last real if 2 q = ny */
        const double *L = st->tanL + lce__fst_tan_off(mq, N * (bw + 1));
        if (lce__fst_tan_real(mq, ny)) lce__band_solve(L, N, bw, x + lce__fst_tan_off(mq, N));
        else lce__band_solve_c(L, N, bw, x + lce__fst_tan_off(mq, N));
    }
    /* full: out = the solved modes; else out = P^-1 w, then Q out + the solved modes */
    if (full) memset(out, 0, n3 * sizeof(double));
    else lce__fst_fourier_apply(st, fem, st->tanw, out);
    for (a2 = 0; a2 < n2; a2++) for (q = 0; q < 3; q++) {
        long p = st->tanpos[3 * a2 + q], o = 3 * (a2 % nx + nx * ny * (a2 / nx)) + q, k;
        if (p < 0) { for (jj = 0; jj < ny; jj++) out[o + sj * jj] = 0.0; continue; }
        lce__fst_tan_col_io(st, ny, x, p, c, 0);
        if (!full) {
            lce__fst_tan_col_analyse(st, ny, out + o, sj, c2);
            for (k = 0; k < nc; k++) c[k] -= c2[k];
        }
        lce__fst_tan_col_synth(st, ny, out + o, sj, c, s);
    }
}

/* out = P^-1 in (out may alias in only for the diagonal preconditioners) */
static void lce__fst_prec(lce_fem_static_t *st, const lce_fem_t *fem, const double *in, double *out)
{
    long i, a;
    if (st->blocks && st->fourier) {
        /* T P_F^-1 T^T */
        double *w = st->gt == out ? st->xt : st->gt;
        for (a = 0; a < fem->nnodes; a++) {
            const double *T = st->T + 9 * a, *v = in + 3 * a;
            w[3 * a] = T[0] * v[0] + T[3] * v[1] + T[6] * v[2];
            w[3 * a + 1] = T[1] * v[0] + T[4] * v[1] + T[7] * v[2];
            w[3 * a + 2] = T[2] * v[0] + T[5] * v[1] + T[8] * v[2];
        }
        lce__fst_fourier_apply(st, fem, w, out);
        for (a = 0; a < fem->nnodes; a++) {
            const double *T = st->T + 9 * a;
            double v[3];
            v[0] = out[3 * a]; v[1] = out[3 * a + 1]; v[2] = out[3 * a + 2];
            out[3 * a] = T[0] * v[0] + T[1] * v[1] + T[2] * v[2];
            out[3 * a + 1] = T[3] * v[0] + T[4] * v[1] + T[5] * v[2];
            out[3 * a + 2] = T[6] * v[0] + T[7] * v[1] + T[8] * v[2];
        }
    } else if (st->blocks) {
        for (a = 0; a < fem->nnodes; a++) {
            const double *T = st->T + 9 * a, *v = in + 3 * a;
            double o0 = T[0] * v[0] + T[1] * v[1] + T[2] * v[2], o1 = T[3] * v[0] + T[4] * v[1] + T[5] * v[2];
            double o2 = T[6] * v[0] + T[7] * v[1] + T[8] * v[2];
            out[3 * a] = o0 * st->dinv[3 * a]; out[3 * a + 1] = o1 * st->dinv[3 * a]; out[3 * a + 2] = o2 * st->dinv[3 * a];
        }
    } else if (st->ntan > 0) lce__fst_tangent_apply(st, fem, in, out);
    else if (st->fourier) lce__fst_fourier_apply(st, fem, in, out);
    else for (i = 0; i < st->n3; i++) out[i] = st->dinv[i] * in[i];
}

static double lce__fst_dot(const double *a, const double *b, long n)
{
    /* four partial sums in a fixed order: deterministic, and not limited by one add chain */
    double s0 = 0, s1 = 0, s2 = 0, s3 = 0;
    long i = 0;
    for (; i + 4 <= n; i += 4) { s0 += a[i] * b[i]; s1 += a[i + 1] * b[i + 1]; s2 += a[i + 2] * b[i + 2]; s3 += a[i + 3] * b[i + 3]; }
    for (; i < n; i++) s0 += a[i] * b[i];
    return (s0 + s1) + (s2 + s3);
}

static double lce__fst_dot3(const double *a, const double *w, const double *b, long n)
{
    double s0 = 0, s1 = 0, s2 = 0;
    long i;
    for (i = 0; i + 3 <= n; i += 3) { s0 += a[i] * w[i] * b[i]; s1 += a[i + 1] * w[i + 1] * b[i + 1]; s2 += a[i + 2] * w[i + 2] * b[i + 2]; }
    return s0 + s1 + s2;
}

/* largest nodal |v| (Euclidean per node) */
static double lce__fst_maxnode(const double *v, long n3)
{
    double mx = 0;
    long a;
    for (a = 0; a < n3; a += 3) {
        double q = v[a] * v[a] + v[a + 1] * v[a + 1] + v[a + 2] * v[a + 2];
        if (q > mx) mx = q;
    }
    return sqrt(mx);
}

/* entries in chunk c of a vector of n (the last chunk may be short) */
static long lce__fst_chunk_len(long c, long n)
{
    return n - c * LCE__FST_CHUNK < LCE__FST_CHUNK ? n - c * LCE__FST_CHUNK : LCE__FST_CHUNK;
}

/* L-BFGS two-loop: d = -H g. On the paper's slab (2.1M dofs, memory 20) its 80 passes over
   vectors were an eighth of an iteration's time on one thread while the forces and the
   preconditioner ran on all. Now they are shared among threads in fixed chunks of LCE__FST_CHUNK
   entries. Each update q -= a y is fused with the next pair's dot on the same chunk while it is
   in cache. The chunks' partial dots are summed in chunk order, by every thread alike, so the
   direction is bitwise the same for any thread count. The partials alternate between two
   buffers: a thread may fill the next pair's while another still sums this pair's. */
static void lce__fst_direction(lce_fem_static_t *st, const lce_fem_t *fem, const double *g, double *d)
{
    const long n3 = st->n3, k = st->npairs, M = st->memory, nch = (n3 + LCE__FST_CHUNK - 1) / LCE__FST_CHUNK;
    double *al = st->work;  /* max(n3, memory) doubles: alpha_i */
    double *q = d, *part = st->part;
    int par = n3 >= LCE__FST_PAR_N;
    (void)par;
#define LCE__FST_SLOT(j) (((st->head - 1 - (j)) % M + M) % M)
#ifdef _OPENMP
#pragma omp parallel if (par)
#endif
    {
        long j, c, i;
        /* first loop, newest pair first: q = g, then a_j = rho_j s_j.q, q -= a_j y_j */
#ifdef _OPENMP
#pragma omp for schedule(static)
#endif
        for (c = 0; c < nch; c++) {
            long i0 = c * LCE__FST_CHUNK, m = lce__fst_chunk_len(c, n3);
            memcpy(q + i0, g + i0, m * sizeof(double));
            part[c] = k > 0 ? lce__fst_dot(st->S + LCE__FST_SLOT(0) * n3 + i0, q + i0, m) : 0;
        }
        for (j = 0; j < k; j++) {
            const double *pj = part + (j % 2) * nch, *y = st->Y + LCE__FST_SLOT(j) * n3;
            double *pn = part + ((j + 1) % 2) * nch, a = 0;
            for (c = 0; c < nch; c++) a += pj[c];
            a *= st->rho[LCE__FST_SLOT(j)];
#ifdef _OPENMP
#pragma omp single nowait
#endif
            al[j] = a;
#ifdef _OPENMP
#pragma omp for schedule(static)
#endif
            for (c = 0; c < nch; c++) {
                long i0 = c * LCE__FST_CHUNK, m = lce__fst_chunk_len(c, n3);
                for (i = i0; i < i0 + m; i++) q[i] -= a * y[i];
                pn[c] = j + 1 < k ? lce__fst_dot(st->S + LCE__FST_SLOT(j + 1) * n3 + i0, q + i0, m) : 0;
            }
        }
    }
    lce__fst_prec(st, fem, q, st->xt);
#ifdef _OPENMP
#pragma omp parallel if (par)
#endif
    {
        long j, c, i;
        /* second loop, oldest pair first: q = gamma P^-1 q, then b = rho_j y_j.q, q += (a_j - b) s_j;
           the partials of pair j in buffer (k - 1 - j) % 2 */
#ifdef _OPENMP
#pragma omp for schedule(static)
#endif
        for (c = 0; c < nch; c++) {
            long i0 = c * LCE__FST_CHUNK, m = lce__fst_chunk_len(c, n3);
            for (i = i0; i < i0 + m; i++) q[i] = st->gamma * st->xt[i];
            part[c] = k > 0 ? lce__fst_dot(st->Y + LCE__FST_SLOT(k - 1) * n3 + i0, q + i0, m) : 0;
        }
        for (j = k - 1; j >= 0; j--) {
            const double *pj = part + ((k - 1 - j) % 2) * nch, *sv = st->S + LCE__FST_SLOT(j) * n3;
            double *pn = part + ((k - j) % 2) * nch, b = 0, w;
            for (c = 0; c < nch; c++) b += pj[c];
            b *= st->rho[LCE__FST_SLOT(j)];
            w = al[j] - b;
#ifdef _OPENMP
#pragma omp for schedule(static)
#endif
            for (c = 0; c < nch; c++) {
                long i0 = c * LCE__FST_CHUNK, m = lce__fst_chunk_len(c, n3);
                for (i = i0; i < i0 + m; i++) q[i] += w * sv[i];
                if (j == 0) for (i = i0; i < i0 + m; i++) q[i] = -q[i];
                else pn[c] = lce__fst_dot(st->Y + LCE__FST_SLOT(j - 1) * n3 + i0, q + i0, m);
            }
        }
        if (k == 0) {
#ifdef _OPENMP
#pragma omp for schedule(static)
#endif
            for (i = 0; i < n3; i++) q[i] = -q[i];
        }
    }
#undef LCE__FST_SLOT
}

static void lce__fst_eta(lce_fem_static_t *st, double fres, double ftol)
{
    int i, h;
    double l;
    if (!(fres > 0)) return;
    if (st->best_fres < 0 || fres < st->best_fres) st->best_fres = fres;
    l = log10(st->best_fres);
    if (st->iter % st->samp_stride == 0) {
        if (st->nsamp == 64) {
            for (i = 0; i < 32; i++) { st->samp_e[i] = st->samp_e[2 * i]; st->samp_l[i] = st->samp_l[2 * i]; }
            st->nsamp = 32; st->samp_stride *= 2;
        }
        st->samp_e[st->nsamp] = (double)st->evals; st->samp_l[st->nsamp] = l; st->nsamp++;
    }
    /* the sample nearest to half the evaluations so far */
    h = 0;
    for (i = 0; i < st->nsamp; i++) if (st->samp_e[i] <= 0.5 * st->evals) h = i;
    st->eta_evals = -1;
    if (st->nsamp >= 2 && st->evals > st->samp_e[h]) {
        double rate = (st->samp_l[h] - l) / (st->evals - st->samp_e[h]);
        /* no decrease over that half (a crease nucleating): unknown, not "none left" */
        if (rate > 0) st->eta_evals = fmax(0.0, (l - log10(ftol)) / rate);
    }
}

static double lce__fst_fres(const double *g, long n3, double scale)
{
    return lce__fst_maxnode(g, n3) / scale;
}

/* one FIRE 2.0 step (v is st->d, f = -g; one evaluation, two when the trial is rejected);
   on success *dt_out is the step's dt */
static lce_result lce__fst_fire_step(lce_fem_static_t *st, lce_fem_t *fem, const lce_material_t *m,
                                     const lce_fem_solve_options_t *o, const lce_fem_static_options_t *so,
                                     double *dt_out)
{
    long n3 = st->n3, i;
    double *u = fem->u, *g = st->g, *v = st->d, *xt = st->xt, *gt = st->gt;
    double dt0 = lce_fem_dt_stable(fem, m, o->rho, 1.0), dt, P = 0, vn, fn, mix;
    lce_result rf;
    P = -lce__fst_dot(g, v, n3);
    if (P > 0) {
        st->fire_npos++;
        if (st->fire_npos > 20) {
            st->fire_dt *= 1.1; if (st->fire_dt > so->fire_dtmax) st->fire_dt = so->fire_dtmax;
            st->fire_alpha *= 0.99;
        }
    } else if (st->iter > 0) {
        st->fire_npos = 0;
        st->fire_dt *= 0.5; if (st->fire_dt < 0.02) st->fire_dt = 0.02;
        st->fire_alpha = 0.25;
        for (i = 0; i < n3; i++) u[i] -= 0.5 * st->gamma * v[i];  /* gamma: last dt */
        memset(v, 0, n3 * sizeof(double));
    }
    dt = st->fire_dt * dt0;
    for (i = 0; i < n3; i++) v[i] -= dt * g[i] / (o->rho * fem->mass[i / 3]) * (st->dinv[i] > 0);
    vn = sqrt(lce__fst_dot(v, v, n3)); fn = sqrt(lce__fst_dot(g, g, n3));
    mix = fn > 0 ? st->fire_alpha * vn / fn : 0;
    for (i = 0; i < n3; i++) { v[i] = (1.0 - st->fire_alpha) * v[i] - mix * g[i]; xt[i] = u[i] + dt * v[i]; }
    rf = lce_fem_forces(fem, m, xt, gt, &st->E);
    st->evals++; fem->steps++;
    if (rf != LCE_OK) {
        /* rejected: stop and shrink */
        st->rejected++;
        memset(v, 0, n3 * sizeof(double));
        st->fire_dt *= 0.5; if (st->fire_dt < 0.02) st->fire_dt = 0.02;
        st->fire_npos = 0; st->fire_alpha = 0.25;
        rf = lce_fem_forces(fem, m, u, gt, &st->E);
        st->evals++; fem->steps++;
        if (rf != LCE_OK) return rf;
    } else memcpy(u, xt, n3 * sizeof(double));
    for (i = 0; i < n3; i++) g[i] = -gt[i];
    st->gamma = dt;
    *dt_out = dt;
    st->iter++;
    return LCE_OK;
}

/* truncated Newton: PCG on H d = -g to the relative residual eta (Eisenstat-Walker
   style: eta = min(0.1, sqrt(fres))), H p = (g(u + e p) - g(u)) / e with the
   largest nodal |e p| = 3e-8 min(h); stops at negative curvature (then the last
   iterate, or p itself on the first) */
static void lce__fst_newton_dir(lce_fem_static_t *st, lce_fem_t *fem, const lce_material_t *m,
                                double scale, double hmin)
{
    long n3 = st->n3, i;
    double *u = fem->u, *g = st->g, *d = st->d, *xt = st->xt, *gt = st->gt;
    double *rr = st->S, *z = st->S + n3, *pv = st->S + 2 * n3, *Hp = st->Y, rz, r0, rn, Et = 0;
    double eta = sqrt(lce__fst_fres(g, n3, scale));
    lce_result rf;
    int it;
    if (eta > 0.1) eta = 0.1;
    for (i = 0; i < n3; i++) { d[i] = 0; rr[i] = -g[i]; }
    lce__fst_prec(st, fem, rr, z);
    memcpy(pv, z, n3 * sizeof(double));
    rz = lce__fst_dot(rr, z, n3);
    r0 = sqrt(lce__fst_dot(rr, rr, n3));
    for (it = 0; it < 500; it++) {
        double ep = 3e-8 * hmin / lce__fst_maxnode(pv, n3), pHp, al, rzn, be;
        for (i = 0; i < n3; i++) xt[i] = u[i] + ep * pv[i];
        rf = lce_fem_forces(fem, m, xt, gt, &Et);
        st->evals++; fem->steps++;
        if (rf != LCE_OK) { if (it == 0) memcpy(d, pv, n3 * sizeof(double)); break; }
        for (i = 0; i < n3; i++) Hp[i] = (-gt[i] - g[i]) / ep;
        pHp = lce__fst_dot(pv, Hp, n3);
        if (!(pHp > 0)) { if (it == 0) memcpy(d, pv, n3 * sizeof(double)); break; }
        al = rz / pHp;
        for (i = 0; i < n3; i++) { d[i] += al * pv[i]; rr[i] -= al * Hp[i]; }
        rn = sqrt(lce__fst_dot(rr, rr, n3));
        if (rn <= eta * r0) break;
        lce__fst_prec(st, fem, rr, z);
        rzn = lce__fst_dot(rr, z, n3);
        be = rzn / rz; rz = rzn;
        for (i = 0; i < n3; i++) pv[i] = z[i] + be * pv[i];
    }
}

/* the search direction d of the L-BFGS, Newton or CG method, *dphi0 = g.d < 0; a direction
   that is not downhill restarts on the preconditioned steepest descent (LCE_ERR_NOCONV if
   even that is not) */
static lce_result lce__fst_search_dir(lce_fem_static_t *st, lce_fem_t *fem, const lce_material_t *m,
                                      double scale, double hmin, double *dphi0_out)
{
    long n3 = st->n3, i;
    double *g = st->g, *d = st->d, dphi0;
    if (st->method == LCE_FEM_STATIC_LBFGS) {
        if (st->npairs == 0) st->gamma = 1.0;
        lce__fst_direction(st, fem, g, d);
    } else if (st->method == LCE_FEM_STATIC_NEWTON) {
        lce__fst_newton_dir(st, fem, m, scale, hmin);
    } else {
        /* PR+ with z = D^-1 g: beta = z+.(g+ - g) / z.g, kept in work via gt */
        double *z = st->xt;
        lce__fst_prec(st, fem, g, z);
        if (st->iter == 0 || st->npairs == 0) {
            for (i = 0; i < n3; i++) d[i] = -z[i];
        } else {
            double num = 0, den = st->rho[0], beta;
            for (i = 0; i < n3; i++) num += z[i] * (g[i] - st->Y[i]);
            beta = den > 0 ? num / den : 0;
            if (!(beta > 0)) beta = 0;
            for (i = 0; i < n3; i++) d[i] = -z[i] + beta * d[i];
        }
        st->rho[1 % st->memory] = lce__fst_dot(z, g, n3);
    }
    dphi0 = lce__fst_dot(g, d, n3);
    if (!(dphi0 < 0)) {
        st->restarts++; st->npairs = 0; st->gamma = 1.0;
        lce__fst_prec(st, fem, g, st->xt);
        for (i = 0; i < n3; i++) d[i] = -st->xt[i];
        dphi0 = lce__fst_dot(g, d, n3);
        if (!(dphi0 < 0)) return LCE_ERR_NOCONV;
    }
    *dphi0_out = dphi0;
    return LCE_OK;
}

/* line search along d from u (energy st->E, slope dphi0 < 0): (approximate) strong Wolfe by
   bracketing with secant/bisection steps, the step capped at so->max_step * hmin per node.
   On return xt = u + a d, gt its forces and *E_out its energy when *accepted; not accepted:
   no usable step (restart). An error: the fallback evaluation failed */
static lce_result lce__fst_line_search(lce_fem_static_t *st, lce_fem_t *fem, const lce_material_t *m,
                                       const lce_fem_static_options_t *so, double hmin, double dphi0,
                                       double *a_out, double *E_out, int *accepted_out)
{
    long n3 = st->n3, i;
    double *u = fem->u, *d = st->d, *xt = st->xt, *gt = st->gt;
    double phi0 = st->E, a, lo = 0, hi = -1, dlo, dhi = 0, amax, Et = 0, dphit = 0;
    int trial, accepted = 0, contra = 0;
    lce_result rf;
    amax = so->max_step * hmin / lce__fst_maxnode(d, n3);
    a = 1.0;  /* the L-BFGS step; D^-1 g is a Jacobi step, 1 too */
    if ((st->method == LCE_FEM_STATIC_CG || (st->npairs == 0 && st->method == LCE_FEM_STATIC_LBFGS)) &&
        st->last_a > 0) a = st->last_a;
    if (a > amax) a = amax;
    dlo = dphi0;
    for (trial = 0; trial < so->max_trials; trial++) {
        int wolfe, approx, bad;
        for (i = 0; i < n3; i++) xt[i] = u[i] + a * d[i];
        rf = lce_fem_forces(fem, m, xt, gt, &Et);
        st->evals++; fem->steps++;
        bad = rf != LCE_OK || !(Et - Et == 0);
        if (bad) {
            st->rejected++;
            hi = a; dhi = 1e300;
            a = 0.5 * (lo + hi);
            continue;
        }
        dphit = -lce__fst_dot(gt, d, n3);  /* gt holds the forces */
        wolfe = !st->force_mode && Et <= phi0 + 1e-4 * a * dphi0 && dphit >= 0.9 * dphi0;
        approx = (st->force_mode || Et <= phi0 + so->energy_slack * fabs(phi0)) &&
                 dphit >= 0.9 * dphi0 && dphit <= -0.8 * dphi0;
        if (st->method == LCE_FEM_STATIC_CG) {
            /* CG wants a closer line minimum */
            wolfe = wolfe && fabs(dphit) <= 0.4 * fabs(dphi0);
            approx = approx && fabs(dphit) <= 0.4 * fabs(dphi0);
        }
        if (wolfe || approx) { accepted = 1; break; }
        if (!st->force_mode && Et > phi0 + so->energy_slack * fabs(phi0) && dphit < 0) {
            /* the energy rose while the forces still point downhill */
            if (trial > 0 && so->energy < 0 && ++contra >= 2) st->force_mode = 1;
            hi = a; dhi = dphit;
            a = 0.5 * (lo + hi);
            continue;
        }
        if (dphit > 0 || (!st->force_mode && Et > phi0 + 1e-4 * a * dphi0)) {
            hi = a; dhi = dphit;
        } else {
            lo = a; dlo = dphit;
        }
        if (hi < 0) {
            /* still descending steeply, no upper bound: extrapolate (secant), at most 4x,
               never beyond the step cap (accepted there: a trust-region step) */
            double an = dlo < 0 && dlo > dphi0 ? a * dphi0 / (dphi0 - dlo) : 4 * a;
            if (a >= amax) { accepted = 1; break; }
            if (an > 4 * a) an = 4 * a;
            if (an < 1.5 * a) an = 1.5 * a;
            if (an > amax) an = amax;
            a = an;
        } else {
            double an, w = hi - lo;
            if (dhi < 1e299 && dhi > dlo) an = lo - dlo * w / (dhi - dlo);
            else an = 0.5 * (lo + hi);
            if (an < lo + 0.1 * w) an = lo + 0.1 * w;
            if (an > hi - 0.1 * w) an = hi - 0.1 * w;
            a = an;
        }
    }
    if (!accepted && lo > 0) {
        /* a step that decreased (the energy, or f.d still < 0): take the best bracket end */
        a = lo;
        for (i = 0; i < n3; i++) xt[i] = u[i] + a * d[i];
        rf = lce_fem_forces(fem, m, xt, gt, &Et);
        st->evals++; fem->steps++;
        if (rf != LCE_OK) return rf;
        accepted = 1;
    }
    *a_out = a; *E_out = Et; *accepted_out = accepted;
    return LCE_OK;
}

/* take the step u = xt, g = -gt; L-BFGS keeps the pair s = a d, y = g+ - g (if sy > 0) and
   the initial scaling gamma = sy / yDy, CG the old gradient and z.g for beta */
static void lce__fst_accept(lce_fem_static_t *st, const lce_fem_t *fem, double a)
{
    long n3 = st->n3, i;
    double *u = fem->u, *g = st->g, *d = st->d, *xt = st->xt, *gt = st->gt;
    double sy, yy, ss, *sv, *yv;
    long slot = st->head % st->memory;
    sv = st->S + slot * n3; yv = st->Y + slot * n3;
    if (st->method == LCE_FEM_STATIC_NEWTON) {
        for (i = 0; i < n3; i++) { u[i] = xt[i]; g[i] = -gt[i]; }
    } else if (st->method == LCE_FEM_STATIC_CG) {
        /* keep the old gradient (Y) and z.g (rho[0]) for beta */
        memcpy(st->Y, g, n3 * sizeof(double));
        st->rho[0] = st->rho[1 % st->memory];
        for (i = 0; i < n3; i++) { u[i] = xt[i]; g[i] = -gt[i]; }
        st->npairs = 1;
    } else {
        for (i = 0; i < n3; i++) {
            double gn = -gt[i];
            sv[i] = a * d[i]; yv[i] = gn - g[i];
            u[i] = xt[i]; g[i] = gn;
        }
        sy = lce__fst_dot(sv, yv, n3);
        if (st->fourier && st->npairs >= 2 && st->iter % 10 != 0) yy = sy / st->gamma;  /* keep gamma */
        else if (st->fourier) { lce__fst_prec(st, fem, yv, xt); yy = lce__fst_dot(yv, xt, n3); }
        else yy = lce__fst_dot3(yv, st->dinv, yv, n3);
        ss = lce__fst_dot(sv, sv, n3);
        if (sy > 1e-12 * sqrt(ss * lce__fst_dot(yv, yv, n3)) && yy > 0) {
            st->rho[slot] = 1.0 / sy;
            st->gamma = sy / yy;
            st->head = (st->head + 1) % st->memory;
            if (st->npairs < st->memory) st->npairs++;
        }
    }
}

LCEDEF lce_result lce_fem_minimize(lce_fem_t *fem, const lce_material_t *m, const lce_fem_solve_options_t *opts,
                                   const lce_fem_static_options_t *sopts, lce_fem_static_t *st_in,
                                   lce_fem_stats_t *stats, long *evals_out)
{
    lce_fem_solve_options_t o = opts ? *opts : lce_fem_solve_options_default();
    lce_fem_static_options_t so = sopts ? *sopts : lce_fem_static_options_default();
    lce_fem_static_t tmp, *st = st_in;
    lce_fem_stats_t s;
    double hbar2, scale, hmin, *u, *g, *gt;
    long n3, i, ev0 = st_in ? st_in->evals : 0, step0 = fem ? fem->steps : 0, fev = 0;
    lce_result r = LCE_OK, rf;
    if (!fem || !m || !fem->u) return LCE_ERR_ARGS;
    if (o.max_steps < 0 || !(so.max_step > 0) || so.max_trials < 1) return LCE_ERR_ARGS;
    if (o.monitor_every <= 0) o.monitor_every = 100;
    if (!st) {
        r = lce_fem_static_create(&tmp, fem, &so);
        if (r != LCE_OK) return r;
        st = &tmp;
    } else if (st->n3 != 3 * fem->nnodes) return LCE_ERR_ARGS;
    n3 = st->n3; u = fem->u; g = st->g; gt = st->gt;
    hbar2 = pow(fem->h[0] * fem->h[1] * fem->h[2], 2.0 / 3.0);
    scale = m->mu * hbar2;
    hmin = fem->h[0] < fem->h[1] ? fem->h[0] : fem->h[1];
    if (fem->h[2] < hmin) hmin = fem->h[2];
    lce__fst_precond(fem, m, so.precond == 1, st->dinv);
    st->fourier = 0; st->blocks = 0;
    if (so.energy == 0) st->force_mode = 1;
    memset(&s, 0, sizeof s);
    memset(fem->v, 0, n3 * sizeof(double));
    fem->fail.why = LCE_OK; fem->fail.tet = -1;
    ev0 = st->evals; step0 = fem->steps;
    st->ntan = 0; st->tanq_max = so.tangent_modes;
    if (!st->have_g) {
        rf = lce_fem_forces(fem, m, u, gt, &st->E);
        st->evals++; fem->steps++;
        if (rf != LCE_OK) { r = rf; goto done; }   /* the start itself is invalid */
        for (i = 0; i < n3; i++) g[i] = -gt[i];
        st->have_g = 1;
    }
    /* a start that is converged already (a stage solved on a thinner slab first, an unloading
       stage that does not move) needs no preconditioner: the measured blocks cost 16 or 61
       evaluations, the tangent 76-107 on the meshes here, the test one */
    if (!(lce__fst_fres(g, n3, scale) < o.ftol)) {
        if ((so.precond == 2 || so.precond == 3 || so.precond == 5) && st->method != LCE_FEM_STATIC_FIRE2) {
            r = lce__fst_fourier_setup(st, fem, so.fourier_material ? so.fourier_material : m, so.fourier_measured,
                                       so.fourier_keep, &fev);
            if (st->fourier_resume && !so.fourier_keep) fev = 0;   /* counted by the interrupted call */
            st->fourier_resume = 0;
            if (r != LCE_OK) goto done;
        }
        if ((so.precond == 3 || so.precond == 4) && st->method != LCE_FEM_STATIC_FIRE2) {
            r = lce__fst_blocks_setup(st, fem, m);
            if (r != LCE_OK) goto done;
        }
        st->evals += fev; fem->steps += fev;   /* the measured Fourier blocks' evaluations */
        if (so.precond == 5 && st->method != LCE_FEM_STATIC_FIRE2) {
            long ev = 0;
            r = lce__fst_tangent_setup(st, fem, m, &ev);
            st->evals += ev; fem->steps += ev;
            if (r != LCE_OK) goto done;
        }
    }
    for (;;) {
        double fres = lce__fst_fres(g, n3, scale), dphi0, a, Et;
        int accepted;
        s.energy = st->E; s.fres = fres; s.steps = fem->steps;
        lce__fst_eta(st, fres, o.ftol);
        s.converged = fres < o.ftol;
        if (s.converged) { r = LCE_OK; break; }
        if (o.etol > 0) {   /* the energy test over a window of evaluations (see opts->etol) */
            if (st->ev_mark < 0) { st->ev_mark = st->evals; st->e_mark = st->E; }
            else if (st->evals - st->ev_mark >= (o.ewindow > 0 ? o.ewindow : 500)) {
                if (st->e_mark - st->E < o.etol * fabs(st->E)) { s.converged = 2; r = LCE_OK; break; }
                st->ev_mark = st->evals; st->e_mark = st->E;
            }
        }
        if (fem->steps - step0 >= o.max_steps) { r = LCE_ERR_NOCONV; break; }
        if (o.stop && *o.stop) { r = LCE_ERR_INTERRUPTED; break; }
        if (o.monitor && (st->iter % o.monitor_every) == 0 &&
            o.monitor(o.monitor_ctx, fem, &s)) { r = LCE_ERR_INTERRUPTED; break; }
        if (st->method == LCE_FEM_STATIC_FIRE2) {
            rf = lce__fst_fire_step(st, fem, m, &o, &so, &s.dt);
            if (rf != LCE_OK) { r = rf; break; }
            continue;
        }
        if (st->ntan > 0 && st->iter % 25 == 0 && lce__fst_tangent_stale(st, fem, hmin)) {
            long ev = 0;   /* the state moved away from the tangent's: rebuild it here */
            rf = lce__fst_tangent_setup(st, fem, m, &ev);
            st->evals += ev; fem->steps += ev;
            if (rf != LCE_OK) { r = rf; break; }
        }
        rf = lce__fst_search_dir(st, fem, m, scale, hmin, &dphi0);
        if (rf != LCE_OK) { r = rf; break; }
        rf = lce__fst_line_search(st, fem, m, &so, hmin, dphi0, &a, &Et, &accepted);
        if (rf != LCE_OK) { r = rf; break; }
        if (!accepted) {
            st->restarts++; st->npairs = 0; st->gamma = 1.0;
            st->last_a = 0;
            st->iter++;
            if (st->restarts > 50 && st->iter < 2 * st->restarts) { r = LCE_ERR_NOCONV; break; }
            continue;
        }
        lce__fst_accept(st, fem, a);
        st->E = Et;
        s.dt = st->last_a = a;
        st->iter++;
    }
done:
    for (i = 0; i < n3; i++) fem->f[i] = -g[i];
    s.steps = fem->steps;
    s.energy = st->E;
    s.kinetic = 0; s.keres = 0;
    if (stats) *stats = s;
    if (evals_out) *evals_out = st->evals - ev0;
    if (st == &tmp) lce_fem_static_free(&tmp);
    return r;
}

/* ---- STABILITY: the lowest eigenpair of K x = lambda M x --------------------------------
   K is the Hessian of the energy over the free dofs, M the lumped volumes (fem->mass), so lambda
   is the lowest omega^2 rho of the slab about the state (units mu / length^2; reported in
   mu / Lz^2). LOBPCG with block size one (Knyazev 2001): x the mode, w = P^-1 r the
   preconditioned residual r = K x - lambda M x, p the last step; the next x minimises the
   Rayleigh quotient over span{x, w, p}, a 3 x 3 generalised eigenproblem. w and p are made
   M-orthogonal to x and M-normalised, so its Gram matrix is I up to w.Mp; when w and p are
   nearly dependent (Gram pivot below 1e-10) p is dropped for that step. P is the static
   solver's SPD model of K (the Fourier solve of the linearised slab), so the iteration count
   depends on how far K is from it (soft relaxed modes), hardly on the mesh. K v = (g(u + e v) -
   g(u - e v)) / 2e, g = -f, e = 1e-5 min(h) / max|v|: truncation O(e^2), round-off ~1e-11 of
   the element stiffness. K x, K w, K p are carried along by the same linear combinations, and
   K x is recomputed every 20 iterations against drift. The Rayleigh quotient of any x bounds
   the lowest eigenvalue from above, so a negative lambda proves a saddle whatever the
   convergence. A positive one is evidence, not proof, of a minimum: some eigenvalue lies within
   the residual bound |r|_M^-1 of lambda (and within bound^2 / gap of it), in practice the lowest
   from a random start, but the iteration may meet tol near a higher one while the lowest mode's
   component is still small.
   COST (measured, docs/VALIDATION.md). Against the dense Hessian of a 36-node slab: equal to
   3e-10 relative with each preconditioner. The flat NH-spont slab 24 x 1 x 25: 165-650
   evaluations at tol 1e-2. A relaxed-law cell near its onset (23 x 47 x 16, f = 0.970, 0.972):
   ~4100 iterations, 8300 evaluations, about a stage's solve: the NH-tangent model P is far from
   the soft relaxed K, and the soft modes cluster; P built from the law's own tangent at the
   state's mean F took 8403 evaluations against 7043 (not kept). */
static lce_result lce__fst_hess_vec(lce_fem_t *fem, const lce_material_t *m, const double *v, double *Kv,
                                    double *xt, double *gt, double hmin, long *evals)
{
    long n3 = 3 * fem->nnodes, i;
    double vmax = lce__fst_maxnode(v, n3), e, E;
    lce_result r;
    if (!(vmax > 0)) { memset(Kv, 0, n3 * sizeof(double)); return LCE_OK; }
    e = 1e-5 * hmin / vmax;
    for (i = 0; i < n3; i++) xt[i] = fem->u[i] + e * v[i];
    r = lce_fem_forces(fem, m, xt, Kv, &E); (*evals)++;
    if (r != LCE_OK) return r;
    for (i = 0; i < n3; i++) xt[i] = fem->u[i] - e * v[i];
    r = lce_fem_forces(fem, m, xt, gt, &E); (*evals)++;
    if (r != LCE_OK) return r;
    for (i = 0; i < n3; i++) Kv[i] = (gt[i] - Kv[i]) / (2 * e);   /* f = -g */
    return LCE_OK;
}

/* M-weighted dot product (serial, fixed order: deterministic) */
static double lce__fst_mdot(const double *a, const double *b, const double *mass, long nn)
{
    double s = 0;
    long n;
    for (n = 0; n < nn; n++) s += mass[n] * (a[3 * n] * b[3 * n] + a[3 * n + 1] * b[3 * n + 1] + a[3 * n + 2] * b[3 * n + 2]);
    return s;
}

/* lowest eigenpair of the symmetric pencil (A, B), n = 2 or 3, B SPD with unit diagonal: y (n)
   with y.B y = 1; returns 0 when B's Cholesky pivot falls below 1e-10 (nearly dependent) */
static int lce__fst_pencil_lowest(int n, const double A[9], const double B[9], double y[3], double *lam)
{
    double L[9] = {0}, C[9], Li[9] = {0}, w[3], V[9], T[9];
    int i, j, k;
    for (j = 0; j < n; j++) {   /* Cholesky B = L L^T */
        double d = B[3 * j + j];
        for (k = 0; k < j; k++) d -= L[3 * j + k] * L[3 * j + k];
        if (!(d > 1e-10)) return 0;
        L[3 * j + j] = sqrt(d);
        for (i = j + 1; i < n; i++) {
            double s = B[3 * i + j];
            for (k = 0; k < j; k++) s -= L[3 * i + k] * L[3 * j + k];
            L[3 * i + j] = s / L[3 * j + j];
        }
    }
    for (j = 0; j < n; j++) {   /* Li = L^-1 (lower triangular) */
        Li[3 * j + j] = 1.0 / L[3 * j + j];
        for (i = j + 1; i < n; i++) {
            double s = 0;
            for (k = j; k < i; k++) s -= L[3 * i + k] * Li[3 * k + j];
            Li[3 * i + j] = s / L[3 * i + i];
        }
    }
    for (i = 0; i < n; i++) for (j = 0; j < n; j++) {   /* T = Li A */
        double s = 0;
        for (k = 0; k < n; k++) s += Li[3 * i + k] * A[3 * k + j];
        T[3 * i + j] = s;
    }
    for (i = 0; i < n; i++) for (j = 0; j < n; j++) {   /* C = T Li^T */
        double s = 0;
        for (k = 0; k < n; k++) s += T[3 * i + k] * Li[3 * j + k];
        C[3 * i + j] = s;
    }
    if (n == 3) {
        if (lce_eig3_sym(C, w, V) != LCE_OK) return 0;
        *lam = w[0];
        for (i = 0; i < 3; i++) { double s = 0; for (k = 0; k < 3; k++) s += Li[3 * k + i] * V[3 * k]; y[i] = s; }
    } else {   /* 2 x 2: lowest root and its vector, the better-conditioned of the two forms */
        double a = C[0], b = 0.5 * (C[1] + C[3]), d = C[4], l = 0.5 * (a + d) - sqrt(0.25 * (a - d) * (a - d) + b * b);
        double z0 = b, z1 = l - a, nz = sqrt(z0 * z0 + z1 * z1);
        if (fabs(l - d) > fabs(z1)) { z0 = l - d; z1 = b; nz = sqrt(z0 * z0 + z1 * z1); }
        if (!(nz > 0)) { z0 = 1; z1 = 0; nz = 1; }
        z0 /= nz; z1 /= nz;
        *lam = l;
        y[0] = Li[0] * z0 + Li[3] * z1; y[1] = Li[4] * z1; y[2] = 0;
    }
    return 1;
}

LCEDEF lce_result lce_fem_lowest_mode(lce_fem_t *fem, const lce_material_t *m, const lce_fem_static_options_t *sopts,
                                      double tol, int max_iter, double *mode, lce_fem_stability_t *out)
{
    lce_fem_static_options_t so = sopts ? *sopts : lce_fem_static_options_default();
    lce_fem_static_t st;
    lce_fem_stability_t res;
    long n3, nn, i, a, evals = 0;
    double *buf = NULL, *x, *Kx, *w, *Kw, *p, *Kp, *t, *xt, *gt, *mass;
    double hmin, unit, lam = 0, bound = 0, s, E;
    int it = 0, have_p = 0, start = 0;
    lce_result rc;
    if (!fem || !m || !fem->u || !fem->mass || !out) return LCE_ERR_ARGS;
    memset(&res, 0, sizeof res);
    if (!(tol > 0)) tol = 1e-2;
    if (max_iter <= 0) max_iter = 300;
    if (so.precond != 0 && so.precond != 1) so.precond = 2;
    so.method = LCE_FEM_STATIC_LBFGS; so.memory = 1;
    rc = lce_fem_static_create(&st, fem, &so);
    if (rc != LCE_OK) return rc;
    n3 = st.n3; nn = fem->nnodes; mass = fem->mass;
    hmin = fem->h[0] < fem->h[1] ? fem->h[0] : fem->h[1];
    if (fem->h[2] < hmin) hmin = fem->h[2];
    unit = m->mu / (fem->L[2] * fem->L[2]);
    lce__fst_precond(fem, m, so.precond == 1, st.dinv);
    if (so.precond == 2) {
        long ev = 0;
        rc = lce__fst_fourier_setup(&st, fem, m, so.fourier_measured, 0, &ev);
        evals += ev;
        if (rc != LCE_OK) goto done;
    }
    buf = (double *)LCE_MALLOC((size_t)n3 * 9 * sizeof(double));
    if (!buf) { rc = LCE_ERR_NOMEM; goto done; }
    x = buf; Kx = x + n3; w = Kx + n3; Kw = w + n3; p = Kw + n3; Kp = p + n3; t = Kp + n3;
    xt = t + n3; gt = xt + n3;
    if (mode) for (a = 0; a < nn; a++) if (!lce_fem_node_fixed(fem, a))
        for (i = 3 * a; i < 3 * a + 3; i++) if (mode[i] != 0) start = 1;
    {
        lce_rng_t rng;
        lce_rng_seed(&rng, 20011);
        for (a = 0; a < nn; a++) {
            int fx = lce_fem_node_fixed(fem, a);
            for (i = 3 * a; i < 3 * a + 3; i++) {
                double rv = lce_rng_uniform(&rng) - 0.5;
                x[i] = fx ? 0.0 : start ? mode[i] : rv;
            }
        }
    }
    rc = lce__fst_hess_vec(fem, m, x, Kx, xt, gt, hmin, &evals);
    if (rc != LCE_OK) goto done;
    s = 1.0 / sqrt(lce__fst_mdot(x, x, mass, nn));
    for (i = 0; i < n3; i++) { x[i] *= s; Kx[i] *= s; }
    for (it = 0;; it++) {
        double A[9], B[9], y[3], lnew, c, nw;
        int nb;
        lam = lce__fst_dot(x, Kx, n3);
        bound = 0;   /* x, w, p and the forces vanish on clamped nodes, so r does too */
        for (a = 0; a < nn; a++) {
            double q = 1.0 / mass[a];
            for (i = 3 * a; i < 3 * a + 3; i++) {
                t[i] = Kx[i] - lam * mass[a] * x[i];
                bound += q * t[i] * t[i];
            }
        }
        bound = sqrt(bound);
        if (bound <= tol * fmax(fabs(lam), 1e-3 * unit)) { res.converged = 1; break; }
        if (it >= max_iter) break;
        lce__fst_prec(&st, fem, t, w);
        c = lce__fst_mdot(x, w, mass, nn);
        for (i = 0; i < n3; i++) w[i] -= c * x[i];
        nw = sqrt(lce__fst_mdot(w, w, mass, nn));
        if (!(nw > 0)) { res.converged = 1; break; }
        for (i = 0; i < n3; i++) w[i] /= nw;
        rc = lce__fst_hess_vec(fem, m, w, Kw, xt, gt, hmin, &evals);
        if (rc != LCE_OK) goto done;
        /* Rayleigh-Ritz on span{x, w, p}: A = S^T K S (symmetrised), B = S^T M S */
        A[0] = lam;
        A[1] = A[3] = 0.5 * (lce__fst_dot(x, Kw, n3) + lce__fst_dot(w, Kx, n3));
        A[4] = lce__fst_dot(w, Kw, n3);
        B[0] = B[4] = 1; B[1] = B[3] = 0;
        nb = 2;
        if (have_p) {
            A[2] = A[6] = 0.5 * (lce__fst_dot(x, Kp, n3) + lce__fst_dot(p, Kx, n3));
            A[5] = A[7] = 0.5 * (lce__fst_dot(w, Kp, n3) + lce__fst_dot(p, Kw, n3));
            A[8] = lce__fst_dot(p, Kp, n3);
            B[2] = B[6] = 0; B[5] = B[7] = lce__fst_mdot(w, p, mass, nn); B[8] = 1;
            nb = 3;
            if (!lce__fst_pencil_lowest(3, A, B, y, &lnew)) nb = 2;
        }
        /* without p (or with p nearly dependent on w): the leading 2 x 2 of the same A, B */
        if (nb == 2 && !lce__fst_pencil_lowest(2, A, B, y, &lnew)) { res.converged = 1; break; }
        /* p <- y1 w + y2 p, x <- y0 x + p (with their K images), then M-orthonormalise */
        for (i = 0; i < n3; i++) {
            double pn = y[1] * w[i] + (nb == 3 ? y[2] * p[i] : 0.0);
            double Kpn = y[1] * Kw[i] + (nb == 3 ? y[2] * Kp[i] : 0.0);
            p[i] = pn; Kp[i] = Kpn;
            x[i] = y[0] * x[i] + pn; Kx[i] = y[0] * Kx[i] + Kpn;
        }
        s = 1.0 / sqrt(lce__fst_mdot(x, x, mass, nn));
        for (i = 0; i < n3; i++) { x[i] *= s; Kx[i] *= s; }
        c = lce__fst_mdot(x, p, mass, nn);
        for (i = 0; i < n3; i++) { p[i] -= c * x[i]; Kp[i] -= c * Kx[i]; }
        nw = sqrt(lce__fst_mdot(p, p, mass, nn));
        have_p = nw > 0;
        if (have_p) for (i = 0; i < n3; i++) { p[i] /= nw; Kp[i] /= nw; }
        if ((it + 1) % 20 == 0) {   /* recompute K x against the drift of the recurrences */
            rc = lce__fst_hess_vec(fem, m, x, Kx, xt, gt, hmin, &evals);
            if (rc != LCE_OK) goto done;
        }
    }
    if (mode) {
        s = lce__fst_maxnode(x, n3);
        for (i = 0; i < n3; i++) mode[i] = s > 0 ? x[i] / s : 0.0;
    }
    rc = lce_fem_forces(fem, m, fem->u, gt, &E);   /* leave fem's last-evaluation fields at u */
    evals++;
done:
    res.lambda = lam / unit; res.bound = bound / unit;
    res.evals = evals; res.iters = it;
    *out = res;
    LCE_FREE(buf);
    lce_fem_static_free(&st);
    return rc;
}

#define LCE__FST_NHEAD 24   /* 22 before the etol window (still read) */
/* the packed state without the tangent's part (the size written before 0.5.0) */
static long lce__fst_pack_base(const lce_fem_static_t *st, int memory)
{
    return LCE__FST_NHEAD + 128 + 2 * st->n3 + (memory ? 2 * (long)st->memory * st->n3 + st->memory : 0);
}

/* the measured blocks' identity at the end (0.12.0): had, the law's 9 scalars, Fbar */
#define LCE__FST_NTAIL 19

LCEDEF long lce_fem_static_pack_size(const lce_fem_static_t *st, int memory)
{
    /* the tangent: flag, its shift's start, its state */
    return lce__fst_pack_base(st, memory) + 2 + (st->ntan > 0 ? st->n3 : 0) + LCE__FST_NTAIL;
}

LCEDEF void lce_fem_static_pack(const lce_fem_static_t *st, int memory, double *b)
{
    long k = 0, n3 = st->n3, i;
    b[k++] = (double)n3; b[k++] = st->memory; b[k++] = st->method; b[k++] = memory ? 1 : 0;
    b[k++] = memory ? (double)st->npairs : 0; b[k++] = (double)st->head; b[k++] = (double)st->iter;
    b[k++] = st->have_g; b[k++] = st->force_mode; b[k++] = st->E; b[k++] = memory ? st->gamma : 1.0;
    b[k++] = st->fire_dt; b[k++] = st->fire_alpha; b[k++] = (double)st->fire_npos;
    b[k++] = (double)st->evals; b[k++] = (double)st->rejected; b[k++] = (double)st->restarts;
    b[k++] = st->eta_evals; b[k++] = st->nsamp; b[k++] = (double)st->samp_stride; b[k++] = st->best_fres;
    b[k++] = st->last_a;
    b[k++] = st->e_mark; b[k++] = (double)st->ev_mark;
    for (i = 0; i < 64; i++) { b[k++] = st->samp_e[i]; b[k++] = st->samp_l[i]; }
    memcpy(b + k, st->g, n3 * sizeof(double)); k += n3;
    memcpy(b + k, st->d, n3 * sizeof(double)); k += n3;
    if (memory) {
        memcpy(b + k, st->S, (size_t)st->memory * n3 * sizeof(double)); k += st->memory * n3;
        memcpy(b + k, st->Y, (size_t)st->memory * n3 * sizeof(double)); k += st->memory * n3;
        memcpy(b + k, st->rho, st->memory * sizeof(double)); k += st->memory;
    }
    b[k++] = st->ntan > 0; b[k++] = st->tanshift0;
    if (st->ntan > 0) { memcpy(b + k, st->tanu, n3 * sizeof(double)); k += n3; }
    {
        const lce_material_t *sm = &st->stencil_mat;
        b[k++] = st->stencil_had; b[k++] = (double)sm->law; b[k++] = sm->mu; b[k++] = sm->bulk;
        b[k++] = sm->lambda_s; b[k++] = sm->alpha; b[k++] = sm->f;
        for (i = 0; i < 3; i++) b[k++] = sm->n0[i];
        for (i = 0; i < 9; i++) b[k++] = st->stencil_Fbar[i];
    }
}

LCEDEF lce_result lce_fem_static_unpack(lce_fem_static_t *st, const double *b, long n)
{
    long k = 0, n3 = st->n3, i;
    int memory, old, tan, tail = 0;
    if (n < LCE__FST_NHEAD - 2 + 128 + 2 * n3 || b[0] != (double)n3 || b[1] != st->memory || b[2] != st->method)
        return LCE_ERR_FORMAT;
    memory = b[3] != 0;
    {
        /* sizes: base - 2 (written before the etol window), base (before the tangent), base + 2
           (no tangent), base + 2 + n3 (with the tangent's state), either + LCE__FST_NTAIL (the
           measured blocks' identity; n3 is a multiple of 3, so no two sizes coincide) */
        long base = lce__fst_pack_base(st, memory);
        if (n == base + 2 + LCE__FST_NTAIL || n == base + 2 + n3 + LCE__FST_NTAIL) { tail = 1; n -= LCE__FST_NTAIL; }
        old = n == base - 2;
        tan = n == base + 2 + n3 ? 2 : n == base + 2 ? 1 : 0;
        if (!old && n != base && !tan) return LCE_ERR_FORMAT;
    }
    k = 4;
    st->npairs = (long)b[k++]; st->head = (long)b[k++]; st->iter = (long)b[k++];
    st->have_g = (int)b[k++]; st->force_mode = (int)b[k++]; st->E = b[k++]; st->gamma = b[k++];
    st->fire_dt = b[k++]; st->fire_alpha = b[k++]; st->fire_npos = (long)b[k++];
    st->evals = (long)b[k++]; st->rejected = (long)b[k++]; st->restarts = (long)b[k++];
    st->eta_evals = b[k++]; st->nsamp = (int)b[k++]; st->samp_stride = (long)b[k++]; st->best_fres = b[k++];
    st->last_a = b[k++];
    if (old) { st->e_mark = 0; st->ev_mark = -1; }
    else { st->e_mark = b[k++]; st->ev_mark = (long)b[k++]; }
    for (i = 0; i < 64; i++) { st->samp_e[i] = b[k++]; st->samp_l[i] = b[k++]; }
    memcpy(st->g, b + k, n3 * sizeof(double)); k += n3;
    memcpy(st->d, b + k, n3 * sizeof(double)); k += n3;
    if (memory) {
        memcpy(st->S, b + k, (size_t)st->memory * n3 * sizeof(double)); k += st->memory * n3;
        memcpy(st->Y, b + k, (size_t)st->memory * n3 * sizeof(double)); k += st->memory * n3;
        memcpy(st->rho, b + k, st->memory * sizeof(double)); k += st->memory;
    } else {
        st->npairs = 0; st->head = 0; st->gamma = 1.0;
    }
    st->tan_resume = 0;
    st->fourier_resume = 1;
    if (tan == 2 && b[k] == 1) {   /* the next call rebuilds the tangent where it was built */
        if (!st->tanu && !(st->tanu = (double *)LCE_MALLOC(n3 * sizeof(double)))) return LCE_ERR_NOMEM;
        st->tanshift0 = b[k + 1];
        memcpy(st->tanu, b + k + 2, n3 * sizeof(double));
        st->tan_resume = 1;
    }
    LCE_FREE(st->stencil); st->stencil = NULL;
    st->stencil_had = 0;
    if (tail) {   /* the blocks it had: measured again, uncounted, if the next call wants them */
        const double *t = b + n;
        lce_material_t *sm = &st->stencil_mat;
        memset(sm, 0, sizeof *sm);
        st->stencil_had = t[0] != 0;
        sm->law = (lce_law_kind)(int)t[1]; sm->mu = t[2]; sm->bulk = t[3];
        sm->lambda_s = t[4]; sm->alpha = t[5]; sm->f = t[6];
        for (i = 0; i < 3; i++) sm->n0[i] = t[7 + i];
        for (i = 0; i < 9; i++) st->stencil_Fbar[i] = t[10 + i];
    }
    return LCE_OK;
}


/* ---- 8.4 surface analysis ----------------------------------------------------------------- */
/* position of top node (i + di, j + dj) relative to top node (i, j), periodic in i, j */
static void lce__fem_top_rel(const lce_fem_t *fem, int i, int j, int di, int dj, double r[3])
{
    const long top = (long)fem->nx * fem->ny * (fem->nz - 1);
    const int ib = ((i + di) % fem->nx + fem->nx) % fem->nx, jb = ((j + dj) % fem->ny + fem->ny) % fem->ny;
    const long a = top + i + (long)fem->nx * j, b = top + ib + (long)fem->nx * jb;
    const double X = di * fem->h[0], Y = dj * fem->h[1];
    int q;
    for (q = 0; q < 3; q++) r[q] = fem->Fbar[3 * q] * X + fem->Fbar[3 * q + 1] * Y + fem->u[3 * b + q] - fem->u[3 * a + q];
}

/* largest |principal curvature| of a parametrised surface from r_X, r_Y, r_XX, r_XY, r_YY:
   K = (L N - M^2)/(E G - F^2), H = (E N - 2 F M + G L)/(2 (E G - F^2)), |kappa|max = |H| +
   sqrt(H^2 - K); -1 where the tangents are parallel (no normal) */
static double lce__surf_kappa(const double rX[3], const double rY[3], const double rXX[3], const double rXY[3], const double rYY[3])
{
    double n[3], nn, E, F, G, L, M, N, D, H, K;
    int q;
    lce_v3_cross(n, rX, rY);
    nn = lce_v3_norm(n);
    if (!(nn > 0)) return -1;
    for (q = 0; q < 3; q++) n[q] /= nn;
    E = lce_v3_dot(rX, rX); F = lce_v3_dot(rX, rY); G = lce_v3_dot(rY, rY);
    L = lce_v3_dot(rXX, n); M = lce_v3_dot(rXY, n); N = lce_v3_dot(rYY, n);
    D = E * G - F * F;
    H = (E * N - 2 * F * M + G * L) / (2 * D);
    K = (L * N - M * M) / D;
    return fabs(H) + sqrt(H * H - K > 0 ? H * H - K : 0);
}

/* the surface r(X, Y) of the top nodes; its derivatives by central differences */
LCEDEF double lce_fem_surface_curvature(const lce_fem_t *fem, int ij[2])
{
    int i, j, q;
    double best = 0;
    if (ij) ij[0] = ij[1] = 0;
    for (j = 0; j < fem->ny; j++)
        for (i = 0; i < fem->nx; i++) {
            double xp[3], xm[3], yp[3], ym[3], pp[3], pm[3], mp[3], mm[3], rX[3], rY[3], rXX[3], rYY[3], rXY[3], k;
            const double hx = fem->h[0], hy = fem->h[1];
            lce__fem_top_rel(fem, i, j, 1, 0, xp); lce__fem_top_rel(fem, i, j, -1, 0, xm);
            for (q = 0; q < 3; q++) { rX[q] = (xp[q] - xm[q]) / (2 * hx); rXX[q] = (xp[q] + xm[q]) / (hx * hx); }
            if (fem->ny > 2) {
                lce__fem_top_rel(fem, i, j, 0, 1, yp); lce__fem_top_rel(fem, i, j, 0, -1, ym);
                lce__fem_top_rel(fem, i, j, 1, 1, pp); lce__fem_top_rel(fem, i, j, 1, -1, pm);
                lce__fem_top_rel(fem, i, j, -1, 1, mp); lce__fem_top_rel(fem, i, j, -1, -1, mm);
                for (q = 0; q < 3; q++) {
                    rY[q] = (yp[q] - ym[q]) / (2 * hy); rYY[q] = (yp[q] + ym[q]) / (hy * hy);
                    rXY[q] = (pp[q] - pm[q] - mp[q] + mm[q]) / (4 * hx * hy);
                }
            } else {   /* plane strain: a straight generator along y */
                for (q = 0; q < 3; q++) { rY[q] = fem->Fbar[3 * q + 1]; rYY[q] = rXY[q] = 0; }
            }
            k = lce__surf_kappa(rX, rY, rXX, rXY, rYY);
            if (k > best) { best = k; if (ij) { ij[0] = i; ij[1] = j; } }
        }
    return best;
}

/* The top surface r(X, Y) = Fbar X + u(X, Y), u written as its windowed Fourier series
   u = sum_m w_m c_m exp(i (kx X + ky Y)) over the kept modes (both signs of each: the series is
   real); derivatives of the series are exact, so the curvature is that of the smooth surface
   the windowed modes describe. Cost: the DFT of the kept modes (separable) and M modes at
   4 nx ny points. */
LCEDEF double lce_fem_surface_curvature_smooth(const lce_fem_t *fem, double lmin, double at[2])
{
    const int nx = fem->nx, ny = fem->ny, plane = ny <= 2;
    const long top = (long)nx * ny * (fem->nz - 1);
    const double Lx = fem->L[0], Ly = fem->L[1], kc2 = 1.0 / (lmin * lmin);
    int P, Q, np, nq, p, q, i, j, c, gx, gy;
    double *rowre = NULL, *rowim = NULL, *cre = NULL, *cim = NULL, *ex = NULL, *ey = NULL, best = 0;
    if (!(lmin > 0)) return -1;
    if (at) at[0] = at[1] = 0;
    P = (int)floor(Lx / lmin); if (P > nx / 2) P = nx / 2;
    Q = plane ? 0 : (int)floor(Ly / lmin); if (Q > ny / 2) Q = ny / 2;
    np = 2 * P + 1; nq = 2 * Q + 1;
    rowre = (double *)LCE_MALLOC(sizeof(double) * 3 * (size_t)np * ny);
    rowim = (double *)LCE_MALLOC(sizeof(double) * 3 * (size_t)np * ny);
    cre = (double *)LCE_MALLOC(sizeof(double) * 3 * (size_t)np * nq);
    cim = (double *)LCE_MALLOC(sizeof(double) * 3 * (size_t)np * nq);
    ex = (double *)LCE_MALLOC(sizeof(double) * 2 * (size_t)np * 2 * nx);
    ey = (double *)LCE_MALLOC(sizeof(double) * 2 * (size_t)nq * 2 * ny);
    if (!rowre || !rowim || !cre || !cim || !ex || !ey) { best = -1; goto done; }
    /* exp(i kx X) and exp(i ky Y) on the doubled grid; the nodes are its even points, so the
       DFT below reads its factors (conjugated) from the same tables */
    for (p = -P; p <= P; p++)
        for (gx = 0; gx < 2 * nx; gx++) {
            double a = 2 * LCE__PI * (double)p * gx / (2.0 * nx);
            ex[2 * ((long)(p + P) * 2 * nx + gx)] = cos(a); ex[2 * ((long)(p + P) * 2 * nx + gx) + 1] = sin(a);
        }
    for (q = -Q; q <= Q; q++)
        for (gy = 0; gy < 2 * ny; gy++) {
            double a = 2 * LCE__PI * (double)q * gy / (2.0 * ny);
            ey[2 * ((long)(q + Q) * 2 * ny + gy)] = cos(a); ey[2 * ((long)(q + Q) * 2 * ny + gy) + 1] = sin(a);
        }
    /* along x for every row: rowre/im[(c np + p + P) ny + j] */
    for (c = 0; c < 3; c++)
        for (p = -P; p <= P; p++)
            for (j = 0; j < ny; j++) {
                const double *e = ex + 2 * (long)(p + P) * 2 * nx;
                double sr = 0, si = 0;
                for (i = 0; i < nx; i++) {
                    double v = fem->u[3 * (top + i + (long)nx * j) + c];
                    sr += v * e[4 * i]; si -= v * e[4 * i + 1];
                }
                rowre[((long)c * np + p + P) * ny + j] = sr; rowim[((long)c * np + p + P) * ny + j] = si;
            }
    /* along y; modes with |k| >= kc are dropped, the others weighted by the window; a Nyquist
       mode (p = nx/2, q = ny/2) appears at both signs, so it is halved */
    for (c = 0; c < 3; c++)
        for (p = -P; p <= P; p++)
            for (q = -Q; q <= Q; q++) {
                const double *e = ey + 2 * (long)(q + Q) * 2 * ny;
                double sr = 0, si = 0, w = 1.0 / ((double)nx * ny), kr, hann;
                long k = ((long)c * np + p + P) * nq + q + Q;
                kr = (double)p * p / (Lx * Lx) + (plane ? 0 : (double)q * q / (Ly * Ly));
                if (kr >= kc2) { cre[k] = cim[k] = 0; continue; }
                /* Hann window cos^2(pi/2 |k|/kc): a sharp cut-off rings (Gibbs) where the
                   displacement is steep, and the rings' curvature can exceed the surface's */
                hann = cos(0.5 * LCE__PI * sqrt(kr / kc2));
                w *= hann * hann;
                for (j = 0; j < ny; j++) {
                    double ca = e[4 * j], sa = -e[4 * j + 1], rr = rowre[((long)c * np + p + P) * ny + j], ri = rowim[((long)c * np + p + P) * ny + j];
                    sr += rr * ca - ri * sa; si += rr * sa + ri * ca;
                }
                if (p != 0 && 2 * abs(p) == nx) w *= 0.5;
                if (q != 0 && 2 * abs(q) == ny) w *= 0.5;
                cre[k] = sr * w; cim[k] = si * w;
            }
    for (gy = 0; gy < (plane ? 1 : 2 * ny); gy++)
        for (gx = 0; gx < 2 * nx; gx++) {
            double rX[3], rY[3], rXX[3], rXY[3], rYY[3], kap;
            for (c = 0; c < 3; c++) {
                double dX = 0, dY = 0, dXX = 0, dXY = 0, dYY = 0;
                for (p = -P; p <= P; p++) {
                    const double kx = 2 * LCE__PI * p / Lx, *e1 = ex + 2 * ((long)(p + P) * 2 * nx + gx);
                    for (q = -Q; q <= Q; q++) {
                        const long k = ((long)c * np + p + P) * nq + q + Q;
                        const double ky = plane ? 0 : 2 * LCE__PI * q / Ly, *e2 = ey + 2 * ((long)(q + Q) * 2 * ny + gy);
                        double er, ei, vr, vi;
                        if (cre[k] == 0 && cim[k] == 0) continue;
                        er = e1[0] * e2[0] - e1[1] * e2[1]; ei = e1[0] * e2[1] + e1[1] * e2[0];
                        vr = cre[k] * er - cim[k] * ei; vi = cre[k] * ei + cim[k] * er;  /* c_m e^{i k.X} */
                        dX -= kx * vi; dY -= ky * vi;                                     /* Re(i k c e) */
                        dXX -= kx * kx * vr; dXY -= kx * ky * vr; dYY -= ky * ky * vr;
                    }
                }
                rX[c] = fem->Fbar[3 * c] + dX; rY[c] = plane ? fem->Fbar[3 * c + 1] : fem->Fbar[3 * c + 1] + dY;
                rXX[c] = dXX; rXY[c] = plane ? 0 : dXY; rYY[c] = plane ? 0 : dYY;
            }
            kap = lce__surf_kappa(rX, rY, rXX, rXY, rYY);
            if (kap > best) { best = kap; if (at) { at[0] = gx * fem->h[0] / 2; at[1] = gy * fem->h[1] / 2; } }
        }
done:
    LCE_FREE(rowre); LCE_FREE(rowim); LCE_FREE(cre); LCE_FREE(cim); LCE_FREE(ex); LCE_FREE(ey);
    return best;
}

LCEDEF void lce_fem_height(const lce_fem_t *fem, double *hgt)
{
    int i, j;
    long top = (long)fem->nx * fem->ny * (fem->nz - 1);
    for (j = 0; j < fem->ny; j++)
        for (i = 0; i < fem->nx; i++) {
            long a = top + i + (long)fem->nx * j;
            hgt[i + (long)fem->nx * j] = fem->Fbar[6] * i * fem->h[0] + fem->Fbar[7] * j * fem->h[1] +
                                         fem->u[3 * a + 2];
        }
}

LCEDEF lce_result lce_fem_pattern(lce_fem_pattern_t *out, const double *hgt, int nx, int ny,
                                  double Lx, double Ly, const double n0[3])
{
    double *re, *im, mean = 0, mn = hgt[0], mx = hgt[0], var = 0, nxy2;
    double *cx, *sx, *cy, *sy, nn;
    int i, j, p, q, m;
    long N = (long)nx * ny, a;
    if (!out || !hgt || nx < 1 || ny < 1) return LCE_ERR_ARGS;
    memset(out, 0, sizeof *out);
    for (a = 0; a < N; a++) {
        mean += hgt[a];
        if (hgt[a] < mn) mn = hgt[a];
        if (hgt[a] > mx) mx = hgt[a];
    }
    mean /= N;
    for (a = 0; a < N; a++) var += (hgt[a] - mean) * (hgt[a] - mean);
    out->amplitude = mx - mn;
    out->rms = sqrt(var / N);
    re = (double *)LCE_MALLOC(2 * N * sizeof(double));
    cx = (double *)LCE_MALLOC(2 * (nx + ny) * sizeof(double));
    if (!re || !cx) { LCE_FREE(re); LCE_FREE(cx); return LCE_ERR_NOMEM; }
    im = re + N; sx = cx + nx; cy = sx + nx; sy = cy + ny;
    for (i = 0; i < nx; i++) { cx[i] = cos(2 * LCE__PI * i / nx); sx[i] = sin(2 * LCE__PI * i / nx); }
    for (j = 0; j < ny; j++) { cy[j] = cos(2 * LCE__PI * j / ny); sy[j] = sin(2 * LCE__PI * j / ny); }
    /* along x: R(p, j) = sum_i h e^{-2 pi i p i/nx} */
    for (j = 0; j < ny; j++)
        for (p = 0; p < nx; p++) {
            double sr = 0, si = 0;
            for (i = 0; i < nx; i++) {
                int t = (int)(((long)p * i) % nx);
                double hv = hgt[i + (long)nx * j] - mean;
                sr += hv * cx[t]; si -= hv * sx[t];
            }
            re[p + (long)nx * j] = sr; im[p + (long)nx * j] = si;
        }
    nn = sqrt(n0[0] * n0[0] + n0[1] * n0[1]);
    nxy2 = (double)N * (double)N;
    for (m = 0; m < 2; m++) out->mode[m].power = -1;
    for (p = 0; p < nx; p++) {
        for (q = 0; q < ny; q++) {
            double sr = 0, si = 0, pw, kx, ky, kk;
            int mxv = p <= nx / 2 ? p : p - nx, myv = q <= ny / 2 ? q : q - ny;
            /* count k and -k once: keep my > 0, or my == 0 and mx > 0 */
            if (!(myv > 0 || (myv == 0 && mxv > 0))) continue;
            if (2 * myv == ny || (myv == 0 && 2 * mxv == nx)) { /* Nyquist: its own mirror */ }
            for (j = 0; j < ny; j++) {
                int t = (int)(((long)q * j) % ny);
                double ar = re[p + (long)nx * j], ai = im[p + (long)nx * j];
                sr += ar * cy[t] + ai * sy[t];
                si += ai * cy[t] - ar * sy[t];
            }
            pw = (sr * sr + si * si) / nxy2;
            kx = 2 * LCE__PI * mxv / Lx; ky = 2 * LCE__PI * myv / Ly; kk = sqrt(kx * kx + ky * ky);
            for (m = 0; m < 2; m++)
                if (pw > out->mode[m].power) {
                    lce_fem_mode_t md;
                    double c = nn > 0 ? fabs(kx * n0[0] + ky * n0[1]) / (kk * nn) : 1.0;
                    if (c > 1) c = 1;
                    md.mx = mxv; md.my = myv; md.power = pw; md.wavelength = 2 * LCE__PI / kk;
                    md.angle = acos(c) * 180.0 / LCE__PI;
                    if (m == 0) out->mode[1] = out->mode[0];
                    out->mode[m] = md;
                    break;
                }
        }
    }
    for (m = 0; m < 2; m++) if (out->mode[m].power < 0) out->mode[m].power = 0;
    LCE_FREE(re); LCE_FREE(cx);
    return LCE_OK;
}


/* ---- 8.5 output and checkpoints ----------------------------------------------------------- */
static void lce__fem_be32(unsigned char *b, uint32_t x)
{
    b[0] = (unsigned char)(x >> 24); b[1] = (unsigned char)(x >> 16);
    b[2] = (unsigned char)(x >> 8); b[3] = (unsigned char)x;
}
static int lce__fem_wf(FILE *fp, const float *v, long n)
{
    unsigned char buf[4096];
    long a = 0;
    while (a < n) {
        long m = 0;
        while (m < 1024 && a < n) {
            uint32_t x;
            memcpy(&x, &v[a], 4);
            lce__fem_be32(buf + 4 * m, x);
            m++; a++;
        }
        if (fwrite(buf, 4, (size_t)m, fp) != (size_t)m) return 0;
    }
    return 1;
}
static int lce__fem_wi(FILE *fp, const int32_t *v, long n)
{
    return lce__fem_wf(fp, (const float *)(const void *)v, n);
}

LCEDEF lce_result lce_fem_write_vtk(const char *path, lce_fem_t *fem, const lce_material_t *m)
{
    int PX = fem->nx + 1, PY = fem->ny + 1, i, j, k, hasdir = lce_law_has_director(m), ok = 1, q;
    long np = (long)PX * PY * fem->nz, a, t;
    float *pt = NULL, *cf = NULL;
    int32_t *cells = NULL;
    double *J = NULL, *W = NULL, *dir = NULL;
    FILE *fp;
    lce__file_t out;
    lce_result r = LCE_OK;
    pt = (float *)LCE_MALLOC(3 * np * sizeof(float));
    cells = (int32_t *)LCE_MALLOC(5 * fem->ntets * sizeof(int32_t));
    cf = (float *)LCE_MALLOC(3 * (fem->ntets > np ? fem->ntets : np) * sizeof(float));
    J = (double *)LCE_MALLOC(fem->ntets * sizeof(double));
    W = (double *)LCE_MALLOC(fem->ntets * sizeof(double));
    if (hasdir) dir = (double *)LCE_MALLOC(3 * fem->ntets * sizeof(double));
    if (!pt || !cells || !cf || !J || !W || (hasdir && !dir)) { r = LCE_ERR_NOMEM; goto done; }
    memset(cf, 0, 3 * (size_t)(fem->ntets > np ? fem->ntets : np) * sizeof(float)); /* (quiets a false
                                                        maybe-uninitialized warning of gcc with sanitizers) */
    (void)lce_fem_element_fields(fem, m, J, W, dir); /* a failed element keeps its NaN fields: the
                                                        mesh of a failed state is still written */
    if ((r = lce__file_begin(&out, path, "wb")) != LCE_OK) goto done;
    fp = out.fp;
    for (k = 0; k < fem->nz; k++)
        for (j = 0; j < PY; j++)
            for (i = 0; i < PX; i++) {
                long p = i + (long)PX * (j + (long)PY * k), nd = lce_fem_node(fem, i, j, k);
                double X[3], x[3];
                X[0] = i * fem->h[0]; X[1] = j * fem->h[1]; X[2] = -fem->L[2] + k * fem->h[2];
                lce_m3_mv(x, fem->Fbar, X);
                for (q = 0; q < 3; q++) pt[3 * p + q] = (float)(x[q] + fem->u[3 * nd + q]);
            }
    for (t = 0; t < fem->ntets; t++) {
        long cell = t / 6;
        int p = (int)(t % 6), ci = (int)(cell % fem->nx), cj = (int)((cell / fem->nx) % fem->ny);
        int ck = (int)(cell / ((long)fem->nx * fem->ny)), cc[4];
        lce__fem_corners(lce__fem_start(fem, ci, cj), p, cc);
        cells[5 * t] = 4;
        for (q = 0; q < 4; q++)
            cells[5 * t + 1 + q] = (int32_t)((ci + (cc[q] & 1)) + (long)PX * ((cj + ((cc[q] >> 1) & 1)) +
                                             (long)PY * (ck + ((cc[q] >> 2) & 1))));
    }
    fprintf(fp, "# vtk DataFile Version 3.0\nlce.h FEM slab %dx%dx%d law %s\nBINARY\n"
                "DATASET UNSTRUCTURED_GRID\nPOINTS %ld float\n",
            fem->nx, fem->ny, fem->nz, lce_law_name(m->law), np);
    ok &= lce__fem_wf(fp, pt, 3 * np);
    fprintf(fp, "\nCELLS %ld %ld\n", fem->ntets, 5 * fem->ntets);
    ok &= lce__fem_wi(fp, cells, 5 * fem->ntets);
    fprintf(fp, "\nCELL_TYPES %ld\n", fem->ntets);
    for (t = 0; t < fem->ntets; t++) cells[t] = 10; /* VTK_TETRA */
    ok &= lce__fem_wi(fp, cells, fem->ntets);
    fprintf(fp, "\nCELL_DATA %ld\nSCALARS J float 1\nLOOKUP_TABLE default\n", fem->ntets);
    for (t = 0; t < fem->ntets; t++) cf[t] = (float)J[t];
    ok &= lce__fem_wf(fp, cf, fem->ntets);
    fprintf(fp, "\nSCALARS energy_density float 1\nLOOKUP_TABLE default\n");
    for (t = 0; t < fem->ntets; t++) cf[t] = (float)W[t];
    ok &= lce__fem_wf(fp, cf, fem->ntets);
    if (hasdir) {
        fprintf(fp, "\nVECTORS director float\n");
        for (t = 0; t < 3 * fem->ntets; t++) cf[t] = (float)dir[t];
        ok &= lce__fem_wf(fp, cf, 3 * fem->ntets);
    }
    fprintf(fp, "\nPOINT_DATA %ld\nVECTORS displacement float\n", np);
    for (k = 0; k < fem->nz; k++)
        for (j = 0; j < PY; j++)
            for (i = 0; i < PX; i++) {
                long p = i + (long)PX * (j + (long)PY * k), nd = lce_fem_node(fem, i, j, k);
                for (q = 0; q < 3; q++) cf[3 * p + q] = (float)fem->u[3 * nd + q];
            }
    ok &= lce__fem_wf(fp, cf, 3 * np);
    ok = fprintf(fp, "\n") > 0 && ok;
    if (ok) r = lce__file_commit(&out);
    else { lce__file_abort(&out); r = LCE_ERR_IO; }
    (void)a;
done:
    LCE_FREE(pt); LCE_FREE(cells); LCE_FREE(cf); LCE_FREE(J); LCE_FREE(W); LCE_FREE(dir);
    return r;
}

#define LCE__FEM_MAGIC "LCEFEMC2" /* C2: the static solver's state follows u and v */

LCEDEF lce_result lce_fem_save(const lce_fem_t *fem, const char *path, const double *extra, int nextra)
{
    lce__file_t out;
    FILE *fp;
    lce_result r;
    uint64_t h = LCE_FNV1A_INIT;
    int32_t hdr[6];
    double sd[6];
    int ok = 1;
    size_t n3 = 3 * (size_t)fem->nnodes;
    if (!fem || nextra < 0 || (nextra && !extra)) return LCE_ERR_ARGS;
    if ((r = lce__file_begin(&out, path, "wb")) != LCE_OK) return r;
    fp = out.fp;
    hdr[0] = fem->nx; hdr[1] = fem->ny; hdr[2] = fem->nz; hdr[3] = fem->clamp_top;
    hdr[4] = fem->split | (fem->volumetric << 4); hdr[5] = nextra;
    sd[0] = (double)fem->steps; sd[1] = fem->fire_dt; sd[2] = fem->fire_alpha;
    sd[3] = (double)fem->fire_npos; sd[4] = fem->last_dt; sd[5] = fem->vol_element;
    ok = ok && fwrite(LCE__FEM_MAGIC, 1, 8, fp) == 8;
    ok = ok && lce__le_write(fp, hdr, 4, 6, &h);
    ok = ok && lce__le_write(fp, fem->L, 8, 3, &h);
    ok = ok && lce__le_write(fp, fem->Fbar, 8, 9, &h);
    ok = ok && lce__le_write(fp, sd, 8, 6, &h);
    if (nextra) ok = ok && lce__le_write(fp, extra, 8, (size_t)nextra, &h);
    ok = ok && lce__le_write(fp, fem->u, 8, n3, &h);
    ok = ok && lce__le_write(fp, fem->v, 8, n3, &h);
    {   /* the static solver's iteration state with its memory: a resumed stage is bitwise the
           uninterrupted one */
        double ns = fem->static_state ? (double)lce_fem_static_pack_size(fem->static_state, 1) : 0, *buf = NULL;
        if (ns > 0 && !(buf = (double *)LCE_MALLOC((size_t)ns * sizeof(double)))) ok = 0;
        if (buf) lce_fem_static_pack(fem->static_state, 1, buf);
        ok = ok && lce__le_write(fp, &ns, 8, 1, &h);
        if (buf) { ok = ok && lce__le_write(fp, buf, 8, (size_t)ns, &h); LCE_FREE(buf); }
    }
    ok = ok && lce__le_write(fp, &h, 8, 1, NULL);
    if (!ok) { lce__file_abort(&out); return LCE_ERR_IO; }
    return lce__file_commit(&out);
}

/* the fixed head of a checkpoint (magic, sizes, L, Fbar, solver scalars), hashed into *h: 1 if
   read, 0 if short or not a checkpoint (shared by lce_fem_load and lce_fem_checkpoint_mesh) */
static int lce__fem_ckpt_head(FILE *fp, int32_t hdr[6], double L[3], double Fb[9], double sd[6], uint64_t *h)
{
    char mg[8];
    return fread(mg, 1, 8, fp) == 8 && memcmp(mg, LCE__FEM_MAGIC, 8) == 0 && lce__le_read(fp, hdr, 4, 6, h) &&
           lce__le_read(fp, L, 8, 3, h) && lce__le_read(fp, Fb, 8, 9, h) && lce__le_read(fp, sd, 8, 6, h);
}

LCEDEF lce_result lce_fem_load(lce_fem_t *fem, const char *path, double *extra, int maxextra, int *nextra)
{
    FILE *fp;
    uint64_t h = LCE_FNV1A_INIT, hf;
    int32_t hdr[6];
    double L[3], Fb[9], sd[6], *ex = NULL, *u = NULL, *v = NULL, *sbuf = NULL, ns = 0;
    size_t n3 = 3 * (size_t)fem->nnodes;
    lce_result r = LCE_ERR_FORMAT;
    int a;
    fp = fopen(path, "rb");
    if (!fp) return LCE_ERR_IO;
    if (!lce__fem_ckpt_head(fp, hdr, L, Fb, sd, &h)) goto done;
    if (hdr[0] != fem->nx || hdr[1] != fem->ny || hdr[2] != fem->nz || hdr[3] != fem->clamp_top ||
        hdr[4] != (fem->split | (fem->volumetric << 4)) || hdr[5] < 0 || hdr[5] > 100000000) goto done;
    for (a = 0; a < 3; a++) if (fabs(L[a] - fem->L[a]) > 1e-12 * fem->L[a]) goto done;
    if (sd[5] != fem->vol_element) goto done; /* another volumetric discretisation */
    ex = (double *)LCE_MALLOC((hdr[5] + 1) * sizeof(double));
    u = (double *)LCE_MALLOC(n3 * sizeof(double));
    v = (double *)LCE_MALLOC(n3 * sizeof(double));
    if (!ex || !u || !v) { r = LCE_ERR_NOMEM; goto done; }
    if (hdr[5] && !lce__le_read(fp, ex, 8, (size_t)hdr[5], &h)) goto done;
    if (!lce__le_read(fp, u, 8, n3, &h) || !lce__le_read(fp, v, 8, n3, &h)) goto done;
    if (!lce__le_read(fp, &ns, 8, 1, &h) || !(ns >= 0 && ns <= 1e10) || ns != floor(ns)) goto done;
    if (ns > 0) {
        if (!(sbuf = (double *)LCE_MALLOC((size_t)ns * sizeof(double)))) { r = LCE_ERR_NOMEM; goto done; }
        if (!lce__le_read(fp, sbuf, 8, (size_t)ns, &h)) goto done;
    }
    if (!lce__le_read(fp, &hf, 8, 1, NULL) || hf != h) goto done;
    if (ns > 0) {
        if ((r = lce__fem_static_state(fem)) != LCE_OK) goto done;
        r = LCE_ERR_FORMAT;
        if (lce_fem_static_unpack(fem->static_state, sbuf, (long)ns) != LCE_OK) goto done;
    } else if (fem->static_state) lce_fem_static_reset(fem->static_state);
    memcpy(fem->u, u, n3 * sizeof(double));
    memcpy(fem->v, v, n3 * sizeof(double));
    memcpy(fem->Fbar, Fb, sizeof Fb);
    fem->steps = (long)sd[0]; fem->fire_dt = sd[1]; fem->fire_alpha = sd[2];
    fem->fire_npos = (long)sd[3]; fem->last_dt = sd[4];
    if (extra && maxextra > 0) memcpy(extra, ex, (size_t)(hdr[5] < maxextra ? hdr[5] : maxextra) * sizeof(double));
    if (nextra) *nextra = hdr[5];
    r = LCE_OK;
done:
    fclose(fp);
    LCE_FREE(ex); LCE_FREE(u); LCE_FREE(v); LCE_FREE(sbuf);
    return r;
}


LCEDEF lce_result lce_fem_checkpoint_mesh(const char *path, lce_fem_mesh_options_t *o)
{
    FILE *fp = fopen(path, "rb");
    uint64_t h = LCE_FNV1A_INIT;
    int32_t hdr[6];
    double L[3], Fb[9], sd[6];
    int ok, a;
    if (!fp) return LCE_ERR_IO;
    ok = lce__fem_ckpt_head(fp, hdr, L, Fb, sd, &h);
    fclose(fp);
    if (!ok || hdr[0] < 1 || hdr[1] < 1 || hdr[2] < 2 || (hdr[3] != 0 && hdr[3] != 1) || hdr[4] < 0 || (hdr[4] & 15) > 1 ||
        (hdr[4] >> 4) > 1 || !(sd[5] >= 0 && sd[5] <= 1))
        return LCE_ERR_FORMAT;
    for (a = 0; a < 3; a++) if (!(L[a] > 0 && L[a] < 1e300)) return LCE_ERR_FORMAT;
    *o = lce_fem_mesh_options_default();
    for (a = 0; a < 3; a++) { o->n[a] = hdr[a]; o->L[a] = L[a]; }
    o->clamp_top = hdr[3];
    o->split = hdr[4] & 15;
    o->volumetric = hdr[4] >> 4;
    o->vol_element = sd[5];
    o->contact = 0;
    return LCE_OK;
}


/* ======================================================================================
   9. LINEAR STABILITY OF THE HALF-SPACE (SI "Linear stability analysis")
   ====================================================================================== */
/* METHOD
   Phases, as in the paper (main text around Fig. 5(a)):
     (a) base state  F0 = I + gamma z (x) z  with the free-top condition P(F0) z = 0;
     (b) incremental moduli  A_ijkl = d2W / dF_ij dF_kl  at F0, by central differences of PK1;
     (c) half-space modes  u = v exp(k q z) exp(i k x'),  x' = cos(theta) x + sin(theta) y,
         z < 0 the body, k > 0 the wavenumber;
     (d) the energy of the decaying solutions as a Hermitian form: negative = unstable.

   Index convention (the library's, SECTION "CONVENTIONS OF THE API"): F_ij = delta_ij + du_i/dX_j,
   moduli stored A[27 i + 9 j + 3 k + l] = d2W/dF_ij dF_kl (i, j, k, l = 0, 1, 2 for x, y, z).
   Incremental equilibrium  d/dX_j (A_ijkl du_k/dX_l) = 0,  free top  A_i3kl du_k/dX_l = 0  (z = 0).

   Derivation (tensor form). With the gradient direction g = i e' + q e_z, e' = (cos t, sin t, 0),
   du_i/dX_j = k g_j u_i, so equilibrium is  M(q) v = (q^2 A2 + q A1 + A0) v = 0  with
       A2_ik = A_i3k3 (=: T),   A1 = i (R + R^T),  R_ik = A_ijk3 e'_j,   A0 = -Q,  Q_ik = A_ijkl e'_j e'_l.
   The scaled traction on z = const, t = (1/k) A_i3kl du_k/dX_l = (i R^T + q T) v, obeys t' = Q U - i R U'
   (' = d/d(kz)), so the state xi = (U, t) solves the 6x6 first-order pencil
       C xi = q B xi,   B = [[T, 0], [i R, I]],   C = [[-i R^T, I], [Q, 0]],
   regular even when T is singular (vanishing moduli): B singular just gives infinite roots q.
   Decaying modes have Re q > 0. Energy (Clapeyron: the volume integral of the quadratic energy of
   an equilibrium field equals half the surface work): per unit area, for u = Re(U e^{i k x'}),
       E/area = (k/4) Re(U0^H t0),
   so on the decaying solutions t0 = Z U0 with the surface impedance Z (Hermitian), and
       E/area = (k/4) U0^H Z U0.
   Z contains no k (every k scales out of M(q), and out of t), so the sign of the energy, and
   stability, is independent of k; the energy itself is proportional to k (lce_stab_energy_k
   checks it by the volume integral at any k). Any basis of mode amplitudes c (U0 = X c) gives the
   form c^H X^H Y c, congruent to Z: by Sylvester's law of inertia its signs, hence stability, do
   not depend on how modes are normalised; the sizes of the eigenvalues do.

   Robust numerics: no eigenvectors are used for the impedance. The pencil is shifted and inverted,
   K = (C - s B)^-1 B (eigenvalues w = 1 / (q - s); infinite q <-> w = 0), reduced to complex Schur
   form by shifted QR, reordered with the decaying eigenvalues first (Givens swaps), and the first m
   Schur vectors [X; Y] are an orthonormal basis of the decaying invariant subspace, however
   repeated or defective the roots (the isotropic half-space has q = 1 three times, with a Jordan
   block). Z is then the Hermitian form X^H Y expressed in an orthonormal basis of range(X).

   Two normalisations of the smallest eigenvalue (the driver prints which one):
     LCE_STAB_NORM_IMPEDANCE  eigenvalues of Z [units of A, i.e. of mu]: energy per unit area per
                              unit k for unit surface displacement, (k/4) |U0|^2 lambda. Invariant.
     LCE_STAB_NORM_PAPER      the Supplement's: each decaying mode v_n e^{q_n k z} with its
                              z-component normalised to 1 (real part sin(k x'), in-plane parts
                              c_h x' + c_g y' times cos(k x')), energy per wavelength at k = 1,
                              E = 1/2 int_0^2pi int_-inf^0 A du du dz dx', and the eigenvalues of its
                              Hessian d2E/dc_n dc_m (complex amplitudes allowed: a Hermitian form).
                              Needs individual eigenvectors: ill-posed at repeated roots (flagged).
   Vanishing moduli and degenerate cases (tolerances relative to max|A|):
     - eigenvalues of T = A_i3k3 and of Q below 1e-10 are exact zeros (so FD noise of a zero
       modulus cannot fake a loss of ellipticity);
     - roots with |q| > 1e5 are infinite (removed); |Re q| <= 1e-6 max(1,|q|) are marginal (not
       decaying; |q| > 1e-5 among them: a real bulk wave, info.elliptic = 0);
     - a direction n with T n = (R+R^T) n = Q n = 0 (all of u.n's moduli vanish, e.g. u_y at
       theta = 0 in the relaxed LCE) is split off before the pencil is built;
     - the form also spans the limit directions that the finite roots miss: boundary layers
       (q -> infinity, n in ker T, traction -i R n), slow modes (q -> 0+, n in ker Q, traction
       i R^T n) and the split-off directions (traction i R^T n). Their self-energy is zero, so they
       are marginal, never unstable, and Z is the limit of the regular impedance as the vanishing
       moduli -> 0+ (measured: |dZ| = O(sqrt(modulus)));
     - a singular pencil (det M(q) = 0 for all q: a continuum of zero-energy fields, which the
       exactly re-minimised relaxed LCE has: A_2121 = A_3131 = A_2323 = A_3232 = A_2332 = 0) is
       regularised as the limit f -> 1- of a neo-Hookean mixture (lce_stab_eval).
   Index reading of the Supplement's equations: EL(1)-(3) contract W^{13,13} with the x-derivative in
   the z-equation, i.e. they read Lambda_rc = delta_rc + du_c/dX_r, while the listed moduli satisfy
   the free-top condition only as d2W/dF_ij dF_kl. lce_stab_moduli_paper(.., transpose = 1) and the
   driver's --transpose 1 reproduce the Supplement's numbers; transpose = 0 is the consistent one
   (validated by the antiplane impedance mu lambda_s of NH-spont at theta = pi/2, tests).
*/
#define LCE__A(A, i, j, k, l) ((A)[27 * (i) + 9 * (j) + 3 * (k) + (l)])

/* The coefficient matrices at angle theta from (major-symmetrised) moduli scaled by 1/s. */
static void lce__stab_coeffs(const double A[81], double theta, double s, double T[9], double R[9], double Q[9])
{
    double e[3];
    int i, j, k, l;
    e[0] = cos(theta); e[1] = sin(theta); e[2] = 0;
    if (theta == 0.5 * LCE__PI) e[0] = 0; /* exactly, so theta = pi/2 has no x-part */
    for (i = 0; i < 3; i++)
        for (k = 0; k < 3; k++) {
            double t = 0, r = 0, q = 0;
            t = 0.5 * (LCE__A(A, i, 2, k, 2) + LCE__A(A, k, 2, i, 2));
            for (j = 0; j < 2; j++) {
                r += 0.5 * (LCE__A(A, i, j, k, 2) + LCE__A(A, k, 2, i, j)) * e[j];
                for (l = 0; l < 2; l++) q += 0.5 * (LCE__A(A, i, j, k, l) + LCE__A(A, k, l, i, j)) * e[j] * e[l];
            }
            T[3 * i + k] = t / s; R[3 * i + k] = r / s; Q[3 * i + k] = q / s;
        }
}

/* The decaying invariant subspace at theta. All matrices column-major by mode: X[3*c + r] is row r of
   column c. X: surface displacements, Y: scaled tractions (units of s = max|A|), V: eigenvectors
   (paper form only), q: roots. Extra directions (XB, YB): limits of zero-energy fields that the
   pencil cannot represent as finite decaying roots (see lce__stab_subspace). */
typedef struct lce__stab_sub {
    int m, nmarg, ninf, iters, d, nbulk;
    lce__cx X[9], Y[9], V[9], q[3];
    double s;
    double Tr[9], Rr[9], Qr[9], P[9]; /* reduced coefficients (d x d, row-major) and basis P (3 x d) */
    int nbl;
    lce__cx XB[9], YB[9];
    double rcond;        /* pivot ratio of C - s0 B: ~0 for a singular pencil */
} lce__stab_sub;

/* null vector of the d x d complex M(q) = q^2 T + i q (R + R^T) - Q (reduced coefficients): adjugate
   column (d = 3), row rotation (d = 2), 1 (d = 1). Returns a size of the adjugate relative to |M|^(d-1)
   (small: q is a (nearly) repeated root and the vector is ill-determined). */
static double lce__stab_nullvec(const double *T, const double *R, const double *Q, int d, lce__cx q, lce__cx *v)
{
    lce__cx Mq[9], adj[9], q2 = lce__cmul(q, q), iq = lce__c(-q.im, q.re);
    int i, k, best = 0;
    double mn = 0, bn = -1;
    for (i = 0; i < d; i++)
        for (k = 0; k < d; k++) {
            lce__cx t = lce__cscl(q2, T[d * i + k]);
            t = lce__cadd(t, lce__cscl(iq, R[d * i + k] + R[d * k + i]));
            t.re -= Q[d * i + k];
            Mq[d * i + k] = t;
            mn = fmax(mn, lce__cabs(t));
        }
    if (d == 1) { v[0] = lce__c(1, 0); return 1; }
    if (d == 2) {
        int r0 = lce__cabs(Mq[0]) + lce__cabs(Mq[1]) >= lce__cabs(Mq[2]) + lce__cabs(Mq[3]) ? 0 : 1;
        lce__cx a = Mq[2 * r0], b = Mq[2 * r0 + 1];
        double n = hypot(lce__cabs(a), lce__cabs(b));
        if (n == 0) { v[0] = lce__c(1, 0); v[1] = lce__c(0, 0); return 0; }
        v[0] = lce__cscl(b, 1.0 / n); v[1] = lce__cscl(a, -1.0 / n);
        return mn > 0 ? n / mn : 0;
    }
    for (i = 0; i < 3; i++) /* adj_ki = cofactor_ik */
        for (k = 0; k < 3; k++) {
            int i1 = (i + 1) % 3, i2 = (i + 2) % 3, k1 = (k + 1) % 3, k2 = (k + 2) % 3;
            adj[3 * k + i] = lce__csub(lce__cmul(Mq[3 * i1 + k1], Mq[3 * i2 + k2]), lce__cmul(Mq[3 * i1 + k2], Mq[3 * i2 + k1]));
        }
    for (i = 0; i < 3; i++) {
        double n = 0;
        for (k = 0; k < 3; k++) n += lce__cabs(adj[3 * k + i]) * lce__cabs(adj[3 * k + i]);
        if (n > bn) { bn = n; best = i; }
    }
    bn = sqrt(bn);
    for (k = 0; k < 3; k++) v[k] = bn > 0 ? lce__cscl(adj[3 * k + best], 1.0 / bn) : lce__c(k == 2, 0);
    return mn > 0 ? bn / (mn * mn) : 0;
}

/* Tolerances on moduli relative to max|A| (documented in lce_stab_eval): */
#define LCE__STAB_TZERO 1e-10  /* eigenvalues of T = A_i3k3 below this are exact zeros */
#define LCE__STAB_KZERO 1e-14  /* common null space of T, R+R^T, Q: eigenvalues of T^2+S^2+Q^2 */

/* Working set of one subspace computation: the scaled coefficients, their spectra, the common
   null space (cn) and the reduced coefficients on its complement P (3 x d). */
typedef struct lce__stab_work {
    double T[9], R[9], Q[9], S[9], tw[3], TV[9], qw[3], QV[9], K[9], kw[3], KV[9];
    double Pm[9], Tr[9], Rr[9], Qr[9];
    int cn[3], d, nzero;
} lce__stab_work;

#define LCE__STAB_UNPACK(W) \
    double *T = (W)->T, *R = (W)->R, *Q = (W)->Q, *S = (W)->S, *tw = (W)->tw, *TV = (W)->TV; \
    double *qw = (W)->qw, *QV = (W)->QV, *KV = (W)->KV, *Pm = (W)->Pm, *Tr = (W)->Tr, *Rr = (W)->Rr, *Qr = (W)->Qr; \
    int *cn = (W)->cn

/* Steps (1)-(2): vanishing moduli made exact zeros, the common null space split off, the
   reduced coefficients Tr, Rr, Qr. */
static lce_result lce__stab_reduce(lce__stab_work *Wk, lce__stab_sub *sub)
{
    LCE__STAB_UNPACK(Wk);
    double *K = Wk->K, *kw = Wk->kw;
    int i, j, c, d = 0, ncn = 0;
    /* (1) Vanishing moduli: eigenvalues of T below TZERO (either sign: rounding or the FD noise of a
       zero modulus) become exact zeros, giving infinite roots rather than a spurious loss of
       ellipticity. */
    if (lce_eig3_sym(T, tw, TV) != LCE_OK) return LCE_ERR_NAN;
    {
        int z = 0;
        for (c = 0; c < 3; c++) if (fabs(tw[c]) <= LCE__STAB_TZERO) { tw[c] = 0; z = 1; }
        if (z)
            for (i = 0; i < 3; i++)
                for (j = 0; j < 3; j++) T[3 * i + j] = TV[3 * i] * tw[0] * TV[3 * j] + TV[3 * i + 1] * tw[1] * TV[3 * j + 1] +
                                                       TV[3 * i + 2] * tw[2] * TV[3 * j + 2];
    }
    /* the same for Q = A_ijkl e'_j e'_l (zero eigenvalues give roots q = 0, see (5)) */
    if (lce_eig3_sym(Q, qw, QV) != LCE_OK) return LCE_ERR_NAN;
    {
        int z = 0;
        for (c = 0; c < 3; c++) if (fabs(qw[c]) <= LCE__STAB_TZERO) { qw[c] = 0; z = 1; }
        if (z)
            for (i = 0; i < 3; i++)
                for (j = 0; j < 3; j++) Q[3 * i + j] = QV[3 * i] * qw[0] * QV[3 * j] + QV[3 * i + 1] * qw[1] * QV[3 * j + 1] +
                                                       QV[3 * i + 2] * qw[2] * QV[3 * j + 2];
    }
    for (i = 0; i < 9; i++) S[i] = R[i] + R[3 * (i % 3) + i / 3];
    /* (2) Directions n with T n = S n = Q n = 0 make M(q) n = 0 for every q: a singular pencil (e.g. the
       relaxed LCE at theta = 0, where u_y costs nothing). Such displacements have zero energy for any
       depth profile; they are split off (M(q) is complex symmetric, so the n-rows vanish too) and the
       pencil is built on the orthogonal complement P (3 x d). */
    for (i = 0; i < 3; i++)
        for (j = 0; j < 3; j++) {
            double t = 0; int k;
            for (k = 0; k < 3; k++) t += T[3 * i + k] * T[3 * k + j] + S[3 * i + k] * S[3 * k + j] + Q[3 * i + k] * Q[3 * k + j];
            K[3 * i + j] = t;
        }
    if (lce_eig3_sym(K, kw, KV) != LCE_OK) return LCE_ERR_NAN;
    for (c = 0; c < 3; c++) {
        if (kw[c] <= LCE__STAB_KZERO * fmax(1.0, kw[2])) { cn[c] = 1; ncn++; continue; }
        for (i = 0; i < 3; i++) Pm[3 * i + d] = KV[3 * i + c]; /* P column-major-by-row: P[3*i + col] */
        d++;
    }
    sub->d = d;
    for (i = 0; i < 9; i++) sub->P[i] = 0;
    for (i = 0; i < 3; i++)
        for (c = 0; c < d; c++) sub->P[3 * i + c] = Pm[3 * i + c];
    /* reduced coefficients Tr = P^T T P etc. (d x d, row-major) */
    for (i = 0; i < d; i++)
        for (j = 0; j < d; j++) {
            double t = 0, rr = 0, q = 0; int k, l;
            for (k = 0; k < 3; k++)
                for (l = 0; l < 3; l++) {
                    double w = Pm[3 * k + i] * Pm[3 * l + j];
                    t += w * T[3 * k + l]; rr += w * R[3 * k + l]; q += w * Q[3 * k + l];
                }
            Tr[d * i + j] = t; Rr[d * i + j] = rr; Qr[d * i + j] = q;
        }
    memcpy(sub->Tr, Tr, sizeof sub->Tr); memcpy(sub->Rr, Rr, sizeof sub->Rr); memcpy(sub->Qr, Qr, sizeof sub->Qr);
    Wk->d = d;
    (void)ncn; (void)qw; (void)QV; (void)cn;
    return LCE_OK;
}

/* Step (3): the limit directions of the energy form (common-null and boundary-layer ones). */
static void lce__stab_limit_dirs(lce__stab_work *Wk, lce__stab_sub *sub)
{
    LCE__STAB_UNPACK(Wk);
    int i, j, c;
    /* (3) Extra directions of the energy form. Common-null n: zero self-energy, traction i R^T n.
       Null directions n of T (not common-null) with n.S n = 0: limits of boundary layers
       q ~ |T_nn|^-1/2 -> infinity as the modulus -> 0+: surface displacement n, energy -> 0,
       limiting traction -i R n (from T v1 = -i S n). Keeping them makes Z continuous as a modulus
       -> 0+ (it is then the limit of the regular 3x3 impedance). */
    for (c = 0; c < 3; c++) {
        double nv[3], t3[3];
        if (!cn[c]) continue;
        for (i = 0; i < 3; i++) nv[i] = KV[3 * i + c];
        for (i = 0; i < 3; i++) { t3[i] = 0; for (j = 0; j < 3; j++) t3[i] += R[3 * j + i] * nv[j]; }
        for (i = 0; i < 3; i++) { sub->XB[3 * sub->nbl + i] = lce__c(nv[i], 0); sub->YB[3 * sub->nbl + i] = lce__c(0, t3[i]); }
        sub->nbl++;
    }
    for (c = 0; c < 3; c++) {
        double nv[3], nn = 0, sn = 0, t3[3]; int k;
        if (tw[c] != 0) continue;
        for (i = 0; i < 3; i++) nv[i] = TV[3 * i + c];
        for (k = 0; k < 3; k++) { /* orthogonal to the common null space */
            double dp = 0;
            if (!cn[k]) continue;
            for (i = 0; i < 3; i++) dp += nv[i] * KV[3 * i + k];
            for (i = 0; i < 3; i++) nv[i] -= dp * KV[3 * i + k];
        }
        for (i = 0; i < 3; i++) nn += nv[i] * nv[i];
        if (nn < 0.25) continue;
        nn = sqrt(nn);
        for (i = 0; i < 3; i++) nv[i] /= nn;
        for (i = 0; i < 3; i++) for (j = 0; j < 3; j++) sn += nv[i] * S[3 * i + j] * nv[j];
        if (fabs(sn) > 1e-10) continue;
        for (i = 0; i < 3; i++) { t3[i] = 0; for (j = 0; j < 3; j++) t3[i] -= R[3 * i + j] * nv[j]; }
        if (sub->nbl < 3) {
            for (i = 0; i < 3; i++) { sub->XB[3 * sub->nbl + i] = lce__c(nv[i], 0); sub->YB[3 * sub->nbl + i] = lce__c(0, t3[i]); }
            sub->nbl++;
        }
    }
    (void)T; (void)Q; (void)qw; (void)QV; (void)Pm; (void)Tr; (void)Rr; (void)Qr;
}

/* Step (4): the 2d x 2d pencil, shifted and inverted, in complex Schur form with the decaying
   roots first; then the decaying modes back in 3D. */
static lce_result lce__stab_modes(lce__stab_work *Wk, lce__stab_sub *sub)
{
    LCE__STAB_UNPACK(Wk);
    static const double shifts[4][2] = {{0.62, 0.79}, {1.37, 1.71}, {0.23, 0.41}, {2.9, 3.7}};
    lce__cx Bm[36], Cm[36], Kx[36], Kbest[36], M[36], Zs[36], s0best = lce__c(0, 0);
    double best = -1;
    int piv[6], pivbest[6], i, j, c, sel[6], nsel = 0, cand, n2, nzero = 0;
    const int d = Wk->d;
    lce_result r;
    /* (4) the 2d x 2d pencil C xi = q B xi on the reduced space */
    n2 = 2 * d;
    for (i = 0; i < n2 * n2; i++) { Bm[i] = lce__c(0, 0); Cm[i] = lce__c(0, 0); }
    for (i = 0; i < d; i++)
        for (j = 0; j < d; j++) {
            Bm[i * n2 + j] = lce__c(Tr[d * i + j], 0);           /* [T 0]      */
            Bm[(i + d) * n2 + j] = lce__c(0, Rr[d * i + j]);     /* [iR I]     */
            Cm[i * n2 + j] = lce__c(0, -Rr[d * j + i]);          /* [-iR^T I]  */
            Cm[(i + d) * n2 + j] = lce__c(Qr[d * i + j], 0);     /* [Q 0]      */
        }
    for (i = 0; i < d; i++) { Bm[(i + d) * n2 + i + d] = lce__c(1, 0); Cm[i * n2 + i + d] = lce__c(1, 0); }
    /* shift s0 among fixed candidates (off both axes: the roots are symmetric about them), the one
       with the best-conditioned C - s0 B; K = (C - s0 B)^-1 B has eigenvalues w = 1/(q - s0) */
    for (cand = 0; cand < 4; cand++) {
        lce__cx s0 = lce__c(shifts[cand][0], shifts[cand][1]);
        double rc;
        for (i = 0; i < n2 * n2; i++) Kx[i] = lce__csub(Cm[i], lce__cmul(s0, Bm[i]));
        rc = lce__clu(Kx, n2, piv);
        if (rc > best) { best = rc; memcpy(Kbest, Kx, sizeof Kx); memcpy(pivbest, piv, sizeof piv); s0best = s0; }
        if (rc > 1e-3) break;
    }
    sub->rcond = best;
    if (!(best > 1e-14)) return LCE_ERR_NOCONV; /* singular pencil left after step (2) */
    for (j = 0; j < n2; j++) {
        lce__cx col[6];
        for (i = 0; i < n2; i++) col[i] = Bm[i * n2 + j];
        lce__clu_solve(Kbest, n2, pivbest, col);
        for (i = 0; i < n2; i++) M[i * n2 + j] = col[i];
    }
    r = lce__cschur(M, Zs, n2, &sub->iters);
    if (r != LCE_OK) return r;
    /* classify: infinite if |q| > 1e5; decaying if Re q > 1e-6 max(1, |q|); marginal if |Re q| below */
    for (i = 0; i < n2; i++) {
        lce__cx w = M[i * n2 + i], q;
        sel[i] = 0;
        if (lce__cabs(w) * (1e5 + lce__cabs(s0best)) < 1.0) { sub->ninf++; continue; }
        q = lce__cadd(s0best, lce__cdiv(lce__c(1, 0), w));
        if (lce__cabs(q) > 1e5) { sub->ninf++; continue; }
        if (q.re > 1e-6 * fmax(1.0, lce__cabs(q))) sel[i] = 1;
        else if (fabs(q.re) <= 1e-6 * fmax(1.0, lce__cabs(q))) { sub->nmarg++; if (lce__cabs(q) <= 1e-5) nzero++; else sub->nbulk++; }
    }
    for (i = 0; i < n2; i++) { /* reorder: selected to the top, keeping their order */
        if (!sel[i]) continue;
        for (j = i; j > nsel; j--) {
            lce__cschur_swap(M, Zs, n2, j - 1);
            sel[j] = sel[j - 1]; sel[j - 1] = 1;
        }
        nsel++;
    }
    if (nsel > d) nsel = d; /* cannot happen with major symmetry (roots pair as q, -conj q) */
    if (nsel + sub->nbl > 3) sub->nbl = 3 - nsel;
    sub->m = nsel;
    for (c = 0; c < nsel; c++) {
        lce__cx xr[3], yr[3], vr[3], nRt;
        sub->q[c] = lce__cadd(s0best, lce__cdiv(lce__c(1, 0), M[c * n2 + c]));
        for (i = 0; i < d; i++) { xr[i] = Zs[i * n2 + c]; yr[i] = Zs[(i + d) * n2 + c]; }
        lce__stab_nullvec(Tr, Rr, Qr, d, sub->q[c], vr);
        for (i = 0; i < 3; i++) { /* back to 3D: X = P x, Y = P y (+ common-null components) */
            lce__cx xs = lce__c(0, 0), ys = lce__c(0, 0), vs = lce__c(0, 0);
            for (j = 0; j < d; j++) {
                xs = lce__cadd(xs, lce__cscl(xr[j], Pm[3 * i + j]));
                ys = lce__cadd(ys, lce__cscl(yr[j], Pm[3 * i + j]));
                vs = lce__cadd(vs, lce__cscl(vr[j], Pm[3 * i + j]));
            }
            sub->X[3 * c + i] = xs; sub->Y[3 * c + i] = ys; sub->V[3 * c + i] = vs;
        }
        /* traction component along a common-null n: n.t = i n.R^T U = i (R n).U */
        for (j = 0; j < 3; j++) {
            double Rn[3];
            if (!cn[j]) continue;
            for (i = 0; i < 3; i++) { int k; Rn[i] = 0; for (k = 0; k < 3; k++) Rn[i] += R[3 * i + k] * KV[3 * k + j]; }
            nRt = lce__c(0, 0);
            for (i = 0; i < 3; i++) nRt = lce__cadd(nRt, lce__cscl(sub->X[3 * c + i], Rn[i]));
            nRt = lce__c(-nRt.im, nRt.re);
            for (i = 0; i < 3; i++) sub->Y[3 * c + i] = lce__cadd(sub->Y[3 * c + i], lce__cscl(nRt, KV[3 * i + j]));
        }
    }
    Wk->nzero = nzero;
    (void)T; (void)S; (void)tw; (void)TV; (void)qw; (void)QV; (void)Q;
    return LCE_OK;
}

/* Step (5): roots q = 0 as limits of slowly decaying modes. */
static void lce__stab_zero_roots(lce__stab_work *Wk, lce__stab_sub *sub)
{
    LCE__STAB_UNPACK(Wk);
    const int nzero = Wk->nzero;
    int i, j, c;
    /* (5) Roots q = 0 (Q singular, e.g. A_3232 = 0 at theta = pi/2): no decay, so not a mode, but
       the limit of modes q -> 0+ of the nearby materials: surface displacement n in ker Q (n.S n = 0),
       energy of the self part -> 0 per unit area, limiting traction i R^T n. Kept like (3). */
    if (nzero > 0)
        for (c = 0; c < 3 && sub->m + sub->nbl < 3; c++) {
            double nv[3], sn = 0, tn = 0, t3[3]; int k, dup = 0;
            if (qw[c] != 0) continue;
            for (i = 0; i < 3; i++) nv[i] = QV[3 * i + c];
            for (i = 0; i < 3; i++) for (j = 0; j < 3; j++) { sn += nv[i] * S[3 * i + j] * nv[j]; tn += nv[i] * T[3 * i + j] * nv[j]; }
            if (fabs(sn) > 1e-10 || tn <= 0) continue;
            for (k = 0; k < sub->nbl; k++) { /* already a direction (common null) */
                double dp = 0;
                for (i = 0; i < 3; i++) dp += nv[i] * sub->XB[3 * k + i].re;
                if (fabs(dp) > 0.9) dup = 1;
            }
            if (dup) continue;
            for (i = 0; i < 3; i++) { t3[i] = 0; for (j = 0; j < 3; j++) t3[i] += R[3 * j + i] * nv[j]; }
            for (i = 0; i < 3; i++) { sub->XB[3 * sub->nbl + i] = lce__c(nv[i], 0); sub->YB[3 * sub->nbl + i] = lce__c(0, t3[i]); }
            sub->nbl++;
        }
    (void)TV; (void)KV; (void)Pm; (void)Tr; (void)Rr; (void)Qr; (void)cn; (void)tw; (void)Q;
}

/* Orthonormal basis [X; Y] of the decaying invariant subspace of the pencil at angle theta, plus
   the limit directions (XB, YB); see the section's method notes, steps (1)-(5). */
static lce_result lce__stab_subspace(const double A[81], double theta, lce__stab_sub *sub)
{
    lce__stab_work Wk;
    double s = 0;
    int i;
    lce_result r;
    memset(sub, 0, sizeof *sub);
    memset(&Wk, 0, sizeof Wk);
    for (i = 0; i < 81; i++) {
        if (!lce__finite(A[i])) return LCE_ERR_NAN;
        s = fmax(s, fabs(A[i]));
    }
    if (s == 0.0) return LCE_ERR_ARGS;
    sub->s = s;
    lce__stab_coeffs(A, theta, s, Wk.T, Wk.R, Wk.Q);
    if ((r = lce__stab_reduce(&Wk, sub)) != LCE_OK) return r;
    lce__stab_limit_dirs(&Wk, sub);
    if (Wk.d == 0) return LCE_OK;
    if ((r = lce__stab_modes(&Wk, sub)) != LCE_OK) return r;
    lce__stab_zero_roots(&Wk, sub);
    return LCE_OK;
}

/* Hermitian form H = X^H Y (m x m, units of s); returns its relative anti-Hermitian part */
static double lce__stab_form(const lce__stab_sub *sb, lce__cx *H)
{
    int a, b, i, m = sb->m;
    double nrm = 0, asym = 0;
    for (a = 0; a < m; a++)
        for (b = 0; b < m; b++) {
            lce__cx t = lce__c(0, 0);
            for (i = 0; i < 3; i++) t = lce__cadd(t, lce__cmulc(sb->X[3 * a + i], sb->Y[3 * b + i]));
            H[a * m + b] = t;
        }
    for (a = 0; a < m; a++)
        for (b = 0; b < m; b++) {
            nrm = fmax(nrm, lce__cabs(H[a * m + b]));
            asym = fmax(asym, lce__cabs(lce__csub(H[a * m + b], lce__cconj(H[b * m + a]))));
        }
    for (a = 0; a < m; a++)
        for (b = a; b < m; b++) {
            lce__cx h = lce__cscl(lce__cadd(H[a * m + b], lce__cconj(H[b * m + a])), 0.5);
            H[a * m + b] = h; H[b * m + a] = lce__cconj(h);
        }
    return nrm > 0 ? asym / nrm : 0;
}

/* The Supplement's Hessian over z-normalised modes: H_nm = pi conj(G_n):A:G_m / (conj q_n + q_m),
   G_n = v_n (x) (i e' + q_n e_z), Hermitian part. */
static void lce__stab_paper_form(const double A[81], double theta, const lce__stab_sub *sb, lce__cx *H,
                                 lce_stab_info_t *info)
{
    double e[3];
    lce__cx v[3][3], G[3][9];
    int n, m = sb->m, i, j, k, l, a, b, degen = 0;
    e[0] = cos(theta); e[1] = sin(theta); e[2] = 0;
    if (theta == 0.5 * LCE__PI) e[0] = 0;
    for (n = 0; n < m; n++) {
        double vn, vz, ov;
        lce__cx f;
        for (i = 0; i < 3; i++) v[n][i] = sb->V[3 * n + i];
        vz = lce__cabs(v[n][2]);
        vn = sqrt(lce__cabs(v[n][0]) * lce__cabs(v[n][0]) + lce__cabs(v[n][1]) * lce__cabs(v[n][1]) + vz * vz);
        for (a = 0; a < n; a++) { /* nearly parallel to an earlier mode: repeated root */
            lce__cx dp = lce__c(0, 0);
            double na = 0;
            for (i = 0; i < 3; i++) { dp = lce__cadd(dp, lce__cmulc(v[a][i], v[n][i])); na += lce__cabs(v[a][i]) * lce__cabs(v[a][i]); }
            ov = lce__cabs(dp) / (sqrt(na) * vn);
            if (ov > 1 - 1e-6) degen = 1;
        }
        if (vz > 1e-8 * vn) f = lce__cdiv(lce__c(0, -1), v[n][2]); /* z-component -> -i: Re = sin(k x') */
        else { f = lce__c(1.0 / vn, 0); degen = 1; }
        for (i = 0; i < 3; i++) v[n][i] = lce__cmul(v[n][i], f);
        if (info) {
            info->mode_ch[n] = e[0] * v[n][0].re + e[1] * v[n][1].re;
            info->mode_cg[n] = -e[1] * v[n][0].re + e[0] * v[n][1].re;
        }
        for (i = 0; i < 3; i++)
            for (j = 0; j < 3; j++) {
                lce__cx g = j < 2 ? lce__c(0, e[j]) : sb->q[n];
                G[n][3 * i + j] = lce__cmul(v[n][i], g);
            }
    }
    for (a = 0; a < m; a++)
        for (b = 0; b < m; b++) {
            lce__cx acc = lce__c(0, 0), den;
            for (i = 0; i < 3; i++)
                for (j = 0; j < 3; j++) {
                    lce__cx ga = lce__cconj(G[a][3 * i + j]), sm = lce__c(0, 0);
                    if (ga.re == 0 && ga.im == 0) continue;
                    for (k = 0; k < 3; k++)
                        for (l = 0; l < 3; l++) {
                            double c = 0.5 * (LCE__A(A, i, j, k, l) + LCE__A(A, k, l, i, j));
                            if (c != 0) sm = lce__cadd(sm, lce__cscl(G[b][3 * k + l], c));
                        }
                    acc = lce__cadd(acc, lce__cmul(ga, sm));
                }
            den = lce__cadd(lce__cconj(sb->q[a]), sb->q[b]);
            H[a * m + b] = lce__cscl(lce__cdiv(acc, den), LCE__PI);
        }
    for (a = 0; a < m; a++)
        for (b = a; b < m; b++) {
            lce__cx h = lce__cscl(lce__cadd(H[a * m + b], lce__cconj(H[b * m + a])), 0.5);
            H[a * m + b] = h; H[b * m + a] = lce__cconj(h);
        }
    if (info) info->degenerate = degen;
}

static lce_result lce__stab_eval1(double *min_eig, const double A[81], double theta, lce_stab_norm norm,
                                  lce_stab_info_t *info)
{
    lce__stab_sub sb;
    lce__cx H[9], Hw[9];
    double w[3], herm;
    int i, j, m;
    lce_result r;
    lce_stab_info_t loc;
    if (!info) info = &loc;
    memset(info, 0, sizeof *info);
    *min_eig = 0.0;
    r = lce__stab_subspace(A, theta, &sb);
    info->schur_iters = sb.iters;
    info->rcond = sb.rcond;
    if (r != LCE_OK) return r;
    m = sb.m;
    info->ndecay = m; info->nmarginal = sb.nmarg; info->ninfinite = sb.ninf;
    info->elliptic = sb.nbulk == 0;
    for (i = 0; i < m; i++) { info->q_re[i] = sb.q[i].re; info->q_im[i] = sb.q[i].im; }
    if (m == 0 && sb.nbl == 0) return LCE_ERR_RANGE;
    if (norm == LCE_STAB_NORM_IMPEDANCE) { /* append the boundary-layer limit directions */
        int b2;
        for (b2 = 0; b2 < sb.nbl && sb.m < 3; b2++, sb.m++)
            for (i = 0; i < 3; i++) { sb.X[3 * sb.m + i] = sb.XB[3 * b2 + i]; sb.Y[3 * sb.m + i] = sb.YB[3 * b2 + i]; }
        m = sb.m;
    } else if (m == 0) return LCE_ERR_RANGE;
    herm = lce__stab_form(&sb, H);
    info->herm_err = herm;
    /* conditioning of X via the eigenvalues of X^H X */
    {
        lce__cx G[9], Vg[9];
        double g[3];
        int a, b;
        for (a = 0; a < m; a++)
            for (b = 0; b < m; b++) {
                lce__cx t = lce__c(0, 0);
                for (i = 0; i < 3; i++) t = lce__cadd(t, lce__cmulc(sb.X[3 * a + i], sb.X[3 * b + i]));
                G[a * m + b] = t;
            }
        lce__cherm_eig(G, m, g, Vg);
        info->cond_x = g[0] > 0 ? sqrt(g[m - 1] / g[0]) : 1e300;
        if (norm == LCE_STAB_NORM_IMPEDANCE) {
            /* Z in an orthonormal basis of range X: W = Vg diag(g^-1/2), Z_r = W^H H W (keep g > 1e-24 g_max) */
            lce__cx Wm[9];
            int mk = 0;
            for (b = 0; b < m; b++) {
                if (!(g[b] > 1e-24 * g[m - 1])) continue;
                for (a = 0; a < m; a++) Wm[a * m + mk] = lce__cscl(Vg[a * m + b], 1.0 / sqrt(g[b]));
                mk++;
            }
            for (a = 0; a < mk; a++)
                for (b = 0; b < mk; b++) {
                    lce__cx t = lce__c(0, 0);
                    for (i = 0; i < m; i++)
                        for (j = 0; j < m; j++)
                            t = lce__cadd(t, lce__cmul(lce__cconj(Wm[i * m + a]), lce__cmul(H[i * m + j], Wm[j * m + b])));
                    Hw[a * mk + b] = lce__cscl(t, sb.s);
                }
            lce__cherm_eig(Hw, mk, w, NULL);
            for (i = 0; i < 3; i++) info->eig[i] = i < mk ? w[i] : 0;
            *min_eig = w[0];
            return LCE_OK;
        }
    }
    lce__stab_paper_form(A, theta, &sb, Hw, info);
    lce__cherm_eig(Hw, m, w, NULL);
    for (i = 0; i < 3; i++) info->eig[i] = i < m ? w[i] : 0;
    *min_eig = w[0];
    return LCE_OK;
}

/* A singular pencil (det M(q) = 0 for every q: a continuum of zero-energy fields, e.g. the relaxed
   pure LCE whose moduli A_2121 = A_3131 = A_2323 = A_3232 = A_2332 = 0 all vanish) shows up as a
   non-Hermitian form or a failed shift. It is then regularised as the limit f -> 1- of a neo-Hookean
   mixture: A + delta max|A| delta_ik delta_jl, delta = 1e-10, 1e-9, 1e-8, 1e-7 until the form is
   Hermitian to 1e-8. The impedance converges as delta -> 0+ (O(delta) away from degenerate angles,
   O(delta^1/2) near them; tests/validate_stab.c measures it); the paper form does not (its modes
   become parallel) and is flagged degenerate. */
/* lce_stab_eval: smallest eigenvalue of the energy form of the decaying solutions at angle theta
     [rad] of the wavevector from x. Reads A (81 moduli; major symmetry assumed, only A and A^T
     averaged are used). info may be NULL. Returns LCE_OK; LCE_ERR_NOCONV if the 6x6 Schur QR did
     not converge (never observed); LCE_ERR_RANGE if no finite decaying root exists (then *min_eig
     = 0: no surface mode, marginal); LCE_ERR_NAN for non-finite moduli. theta = 0 and pi/2 are
     exact (sin, cos set to 0/1). Accuracy: backward-stable Schur on the shifted pencil; measured
     Hermitian defect of the form 1e-16..1e-10 (info.herm_err); the isotropic half-space gives Z = mu
     to 4e-9 from FD moduli with error 2e-8 (tests). Near |Re q| -> 0 (loss of ellipticity) the
     decaying subspace itself is ill-conditioned. If the form is not Hermitian to 1e-8 or the
     shifted pencil is singular (a singular pencil), A + delta max|A| (d_ik d_jl) is used with
     delta = 1e-10, 1e-9, 1e-8, 1e-7 (first that passes; info.regularized). Cost: one 6x6 Schur form. */
LCEDEF lce_result lce_stab_eval(double *min_eig, const double A[81], double theta, lce_stab_norm norm,
                                lce_stab_info_t *info)
{
    static const double deltas[4] = {1e-10, 1e-9, 1e-8, 1e-7};
    lce_stab_info_t loc;
    double Ar[81], s = 0;
    int k, i, j;
    lce_result r;
    if (!info) info = &loc;
    r = lce__stab_eval1(min_eig, A, theta, norm, info);
    if ((r == LCE_OK && info->herm_err <= 1e-8) || (r != LCE_OK && r != LCE_ERR_NOCONV)) return r;
    for (i = 0; i < 81; i++) s = fmax(s, fabs(A[i]));
    for (k = 0; k < 4; k++) {
        memcpy(Ar, A, sizeof Ar);
        for (i = 0; i < 3; i++)
            for (j = 0; j < 3; j++) LCE__A(Ar, i, j, i, j) += deltas[k] * s;
        r = lce__stab_eval1(min_eig, Ar, theta, norm, info);
        info->regularized = deltas[k];
        if (r == LCE_OK && info->herm_err <= 1e-8) break;
    }
    if (norm == LCE_STAB_NORM_PAPER) info->degenerate = 1;
    return r;
}

LCEDEF lce_result lce_stab_impedance(double Zre[9], double Zim[9], const double A[81], double theta)
{
    lce__stab_sub sb;
    lce__cx X[9], Y[9];
    int piv[3], i, j;
    lce_result r = lce__stab_subspace(A, theta, &sb);
    if (r != LCE_OK) return r;
    if (sb.m != 3) return LCE_ERR_RANGE;
    /* Z = Y X^-1: solve X^T Z^T = Y^T (rows of Z) */
    for (i = 0; i < 3; i++)
        for (j = 0; j < 3; j++) { X[3 * i + j] = sb.X[3 * i + j]; Y[3 * i + j] = sb.Y[3 * i + j]; }
    /* X stored column-major (X[3*col + row]) = row-major X^T: LU of X^T, solve for each row of Z */
    if (!(lce__clu(X, 3, piv) > 1e-14)) return LCE_ERR_RANGE;
    for (i = 0; i < 3; i++) {
        lce__cx b[3];
        for (j = 0; j < 3; j++) b[j] = Y[3 * j + i]; /* row i of Y: Y_i,col */
        lce__clu_solve(X, 3, piv, b);
        for (j = 0; j < 3; j++) { Zre[3 * i + j] = b[j].re * sb.s; Zim[3 * i + j] = b[j].im * sb.s; }
    }
    return LCE_OK;
}

/* lce_stab_energy_k: a check of the energy identity and of its k-scaling. For the decaying field
     u = Re(sum_n c_n v_n e^{k q_n z} e^{i k x'}), v_n the unit eigenvectors of M(q_n) (distinct roots
     assumed: this is a check, not a solver), *E_vol is the energy per unit area by the volume
     integral of 1/2 A du du (x'-average, composite 5-point Gauss over z in [-40/(k min Re q), 0]), and
     *E_surf = (k/4) Re(U0^H t0) the surface form. Both are proportional to k. c: m complex amplitudes
     as (re, im) pairs, m = the number of decaying roots (else LCE_ERR_ARGS). */
LCEDEF lce_result lce_stab_energy_k(double *E_vol, double *E_surf, const double A[81], double theta, double k,
                                    const double *c_reim, int m)
{
    static const double gx[5] = {-0.9061798459386640, -0.5384693101056831, 0.0, 0.5384693101056831, 0.9061798459386640};
    static const double gw[5] = {0.2369268850561891, 0.4786286704993665, 0.5688888888888889, 0.4786286704993665, 0.2369268850561891};
    lce__stab_sub sb;
    double e[3], acc = 0, qmin = 1e300, zmax, dz, T[9], R[9], Q[9];
    lce__cx v[3][3], U0[3], t0[3], us = lce__c(0, 0);
    int n, i, j, kk, l, g, nseg = 2000;
    lce_result r;
    if (!(k > 0)) return LCE_ERR_ARGS;
    r = lce__stab_subspace(A, theta, &sb);
    if (r != LCE_OK) return r;
    if (m != sb.m || m == 0) return LCE_ERR_ARGS;
    e[0] = cos(theta); e[1] = sin(theta); e[2] = 0;
    if (theta == 0.5 * LCE__PI) e[0] = 0;
    lce__stab_coeffs(A, theta, 1.0, T, R, Q);
    for (i = 0; i < 3; i++) { U0[i] = lce__c(0, 0); t0[i] = lce__c(0, 0); }
    for (n = 0; n < m; n++) {
        lce__cx cn = lce__c(c_reim[2 * n], c_reim[2 * n + 1]);
        for (i = 0; i < 3; i++) v[n][i] = sb.V[3 * n + i];
        qmin = fmin(qmin, sb.q[n].re);
        for (i = 0; i < 3; i++) { /* t = (i R^T + q T) v, unscaled */
            lce__cx t = lce__c(0, 0);
            for (j = 0; j < 3; j++) {
                t = lce__cadd(t, lce__cmul(lce__c(0, R[3 * j + i]), v[n][j]));
                t = lce__cadd(t, lce__cmul(lce__cscl(sb.q[n], T[3 * i + j]), v[n][j]));
            }
            U0[i] = lce__cadd(U0[i], lce__cmul(cn, v[n][i]));
            t0[i] = lce__cadd(t0[i], lce__cmul(cn, t));
        }
    }
    for (i = 0; i < 3; i++) us = lce__cadd(us, lce__cmulc(U0[i], t0[i]));
    *E_surf = 0.25 * k * us.re;
    zmax = 40.0 / (k * qmin); dz = zmax / nseg;
    for (l = 0; l < nseg; l++)
        for (g = 0; g < 5; g++) {
            double z = -(l + 0.5 + 0.5 * gx[g]) * dz, wgt = 0.5 * dz * gw[g], dens = 0;
            lce__cx D[9]; /* amplitude of du_i/dX_j */
            for (i = 0; i < 9; i++) D[i] = lce__c(0, 0);
            for (n = 0; n < m; n++) {
                lce__cx cn = lce__c(c_reim[2 * n], c_reim[2 * n + 1]);
                double ex = exp(k * sb.q[n].re * z), ph = k * sb.q[n].im * z;
                lce__cx amp = lce__cmul(cn, lce__c(ex * cos(ph), ex * sin(ph)));
                for (i = 0; i < 3; i++)
                    for (j = 0; j < 3; j++) {
                        lce__cx gj = j < 2 ? lce__c(0, k * e[j]) : lce__cscl(sb.q[n], k);
                        D[3 * i + j] = lce__cadd(D[3 * i + j], lce__cmul(amp, lce__cmul(v[n][i], gj)));
                    }
            }
            for (i = 0; i < 9; i++)
                for (kk = 0; kk < 9; kk++) {
                    double c = 0.5 * (A[9 * i + kk] + A[9 * kk + i]);
                    if (c != 0) dens += c * lce__cmulc(D[i], D[kk]).re;
                }
            acc += wgt * 0.25 * dens; /* x'-average of 1/2 A du du = 1/4 Re conj(D) A D */
        }
    *E_vol = acc;
    return LCE_OK;
}

/* ---- base state and moduli ---- */

typedef struct lce__stab_matctx { const lce_material_t *m; } lce__stab_matctx;
static lce_result lce__stab_mat_pk1(void *ctx, const double F[9], double P[9])
{
    const lce__stab_matctx *c = (const lce__stab_matctx *)ctx;
    double W;
    return lce_law_pk1(c->m, F, &W, P, NULL);
}

static lce_result lce__stab_p33(lce_stab_pk1_fn fn, void *ctx, double gamma, double *p33, double *pz)
{
    double F[9], P[9];
    lce_result r;
    lce_m3_identity(F);
    F[8] += gamma;
    r = fn(ctx, F, P);
    if (r != LCE_OK) return r;
    *p33 = P[8];
    if (pz) *pz = sqrt(P[2] * P[2] + P[5] * P[5] + P[8] * P[8]);
    return LCE_OK;
}

LCEDEF lce_result lce_stab_base_state_fn(lce_stab_pk1_fn fn, void *ctx, double bulk_hint, double *gamma,
                                         lce_stab_base_stats_t *st)
{
    double g = 0, p, pa, pb, ga, gb, slope, h = 1e-6, pp, pm, scale, step;
    int it, have_a = 0, have_b = 0, nb = 0;
    lce_result r;
    lce_stab_base_stats_t loc;
    if (!st) st = &loc;
    memset(st, 0, sizeof *st);
    *gamma = 0;
    r = lce__stab_p33(fn, ctx, 0.0, &p, NULL);
    if (r != LCE_OK) return r;
    scale = fabs(p) + fabs(bulk_hint) + 1.0;
    ga = gb = pa = pb = 0;
    for (it = 0; it < 100; it++) {
        double gn;
        if (fabs(p) <= 1e-12 * scale) break;
        if (p < 0) { ga = g; pa = p; have_a = 1; } else { gb = g; pb = p; have_b = 1; }
        if (have_a && have_b && fabs(gb - ga) <= 1e-15) break;
        r = lce__stab_p33(fn, ctx, g + h, &pp, NULL); if (r != LCE_OK) return r;
        r = lce__stab_p33(fn, ctx, g - h, &pm, NULL); if (r != LCE_OK) return r;
        slope = (pp - pm) / (2 * h);
        gn = slope > 0 ? g - p / slope : g - (p > 0 ? 0.01 : -0.01);
        if (have_a && have_b) {
            double lo = fmin(ga, gb), hi = fmax(ga, gb);
            if (!(gn > lo && gn < hi)) { gn = 0.5 * (ga + gb); nb++; }
        } else {
            /* no bracket yet: limit the step, expanding */
            step = gn - g;
            if (fabs(step) > 0.1) step = step > 0 ? 0.1 : -0.1;
            gn = g + step;
            if (gn < -0.5) gn = -0.5;
            if (gn > 0.5) gn = 0.5;
            if (gn == g) { st->iterations = it; return LCE_ERR_NOCONV; }
        }
        g = gn;
        r = lce__stab_p33(fn, ctx, g, &p, NULL);
        if (r != LCE_OK) return r;
    }
    st->iterations = it;
    st->bisections = nb;
    {
        double pz;
        r = lce__stab_p33(fn, ctx, g, &p, &pz);
        if (r != LCE_OK) return r;
        st->residual = pz;
    }
    *gamma = g;
    if (it >= 100) return LCE_ERR_NOCONV;
    return LCE_OK;
}

/* lce_stab_base_state: gamma with P_33(I + gamma z (x) z) = 0 by safeguarded Newton (slope by
     central differences of P_33, step 1e-6) inside an expanding sign-change bracket, falling back to
     bisection whenever Newton leaves the bracket. Reads m (any law; with bulk = 0 an incompressible
     law has no unique gamma: LCE_ERR_ARGS). |gamma| <= 0.5 searched. Converges to |P_33| <= 1e-12
     (|P| + B) or a bracket of 1e-15; st may be NULL. Returns LCE_OK, LCE_ERR_NOCONV (no sign change
     in [-0.5, 0.5] or 100 iterations), or the law's error. Cost: ~10-20 PK1 evaluations x 3. */
LCEDEF lce_result lce_stab_base_state(const lce_material_t *m, double *gamma, lce_stab_base_stats_t *st)
{
    lce__stab_matctx c;
    const char *what;
    lce_result r = lce_material_check(m, &what);
    if (r != LCE_OK) return r;
    if (!(m->bulk > 0)) return LCE_ERR_ARGS;
    c.m = m;
    return lce_stab_base_state_fn(lce__stab_mat_pk1, &c, m->bulk, gamma, st);
}

LCEDEF lce_stab_fd_options_t lce_stab_fd_options_default(void)
{
    lce_stab_fd_options_t o;
    o.h = 1e-4;
    o.richardson = 0;
    o.zero_tol = 0;
    o.symmetrize = 1;
    o.reflect = 1;
    return o;
}

static lce_result lce__stab_fd_col(lce_stab_pk1_fn fn, void *ctx, const double F0[9], int kl, double h,
                                   double col[9])
{
    double Fp[9], Fm[9], Pp[9], Pm[9];
    int i;
    lce_result r;
    memcpy(Fp, F0, sizeof Fp); memcpy(Fm, F0, sizeof Fm);
    Fp[kl] += h; Fm[kl] -= h;
    r = fn(ctx, Fp, Pp); if (r != LCE_OK) return r;
    r = fn(ctx, Fm, Pm); if (r != LCE_OK) return r;
    for (i = 0; i < 9; i++) col[i] = (Pp[i] - Pm[i]) / (2 * h);
    return LCE_OK;
}

LCEDEF lce_result lce_stab_moduli_fn(double A[81], lce_stab_pk1_fn fn, void *ctx, const double F0[9],
                                     const lce_stab_fd_options_t *o, lce_stab_fd_stats_t *st)
{
    lce_stab_fd_options_t d = lce_stab_fd_options_default();
    lce_stab_fd_stats_t loc;
    double A2[81], c1[9], c2[9], err = 0, asym = 0;
    int kl, ij, nz = 0;
    lce_result r;
    if (!o) o = &d;
    if (!st) st = &loc;
    memset(st, 0, sizeof *st);
    if (!(o->h > 0)) return LCE_ERR_ARGS;
    for (kl = 0; kl < 9; kl++) {
        r = lce__stab_fd_col(fn, ctx, F0, kl, o->h, c1); if (r != LCE_OK) return r;
        r = lce__stab_fd_col(fn, ctx, F0, kl, 2 * o->h, c2); if (r != LCE_OK) return r;
        for (ij = 0; ij < 9; ij++) {
            A[9 * ij + kl] = o->richardson ? (4 * c1[ij] - c2[ij]) / 3 : c1[ij];
            A2[9 * ij + kl] = c2[ij];
            err = fmax(err, fabs(c1[ij] - c2[ij]) / 3);
        }
    }
    st->nevals = 36;
    for (ij = 0; ij < 9; ij++)
        for (kl = ij + 1; kl < 9; kl++) {
            double a = A[9 * ij + kl], b = A[9 * kl + ij];
            asym = fmax(asym, fabs(a - b));
            if (o->symmetrize) A[9 * ij + kl] = A[9 * kl + ij] = 0.5 * (a + b);
        }
    if (o->reflect && F0[1] == 0 && F0[2] == 0 && F0[3] == 0 && F0[5] == 0 && F0[6] == 0 && F0[7] == 0) {
        int cnt[3], e;
        st->reflected = 1;
        for (ij = 0; ij < 81; ij++) {
            cnt[0] = cnt[1] = cnt[2] = 0;
            cnt[ij / 27]++; cnt[(ij / 9) % 3]++; cnt[(ij / 3) % 3]++; cnt[ij % 3]++;
            for (e = 0; e < 3; e++)
                if (cnt[e] & 1) { st->sym_removed = fmax(st->sym_removed, fabs(A[ij])); A[ij] = 0; break; }
        }
    }
    if (o->zero_tol > 0)
        for (ij = 0; ij < 81; ij++)
            if (fabs(A[ij]) <= o->zero_tol && A[ij] != 0) { A[ij] = 0; nz++; }
    (void)A2;
    st->err_est = err; st->asym = asym; st->nzeroed = nz;
    return LCE_OK;
}

LCEDEF lce_result lce_stab_moduli(double A[81], const lce_material_t *m, const double F0[9],
                                  const lce_stab_fd_options_t *o, lce_stab_fd_stats_t *st)
{
    lce__stab_matctx c;
    const char *what;
    lce_result r = lce_material_check(m, &what);
    if (r != LCE_OK) return r;
    c.m = m;
    if (!((fabs(m->n0[0]) == 1 || fabs(m->n0[1]) == 1 || fabs(m->n0[2]) == 1))) {
        lce_stab_fd_options_t o2 = o ? *o : lce_stab_fd_options_default();
        o2.reflect = 0; /* n0 off the axes: no reflection symmetry of the frame */
        return lce_stab_moduli_fn(A, lce__stab_mat_pk1, &c, F0, &o2, st);
    }
    return lce_stab_moduli_fn(A, lce__stab_mat_pk1, &c, F0, o, st);
}

LCEDEF lce_result lce_stab_seeded_eval(const void *ctx, const double F[9], double *W, double P[9], double n[3])
{
    const lce_stab_seeded_t *sd = (const lce_stab_seeded_t *)ctx;
    double w, Pl[9];
    int i;
    lce_result r = lce_tab_exact(sd->tab, NULL, F, sd->have_seed ? sd->seed : NULL, &w, Pl, NULL, NULL);
    (void)n;
    if (r != LCE_OK) return r;
    *W = sd->mu * w;
    if (P) for (i = 0; i < 9; i++) P[i] = sd->mu * Pl[i];
    return LCE_OK;
}

/* Relaxed law through a table (section 7), the paper's route: "we explicitly re-minimize W_R2 at the
   finite-difference points". lce_stab_relaxed_moduli: the microstructure is found once at the
   isochoric base state (lce_tab_exact, seed NULL: CG from the table's neighbours), then every
   evaluation (base-state iterations and the 36 FD points) is ONE CG seeded from it, so all points
   follow one minimisation branch (an unseeded multi-start could jump between equivalent variants
   and corrupt the differences). Material: f W_R (table, scaled by mu) + (1-f) W_NH, bulk wrapper B.
   *gamma, bs, st may be NULL. Cost ~ (3 x base iterations + 36) laminate CG runs. Returns LCE_OK or the first table / law error. */
LCEDEF lce_result lce_stab_relaxed_moduli(double A[81], double *gamma, const lce_table_t *t, double mu,
                                          double bulk, double f, const lce_stab_fd_options_t *o,
                                          lce_stab_fd_stats_t *st, lce_stab_base_stats_t *bs)
{
    lce_material_t m;
    lce_stab_seeded_t sd;
    lce_tab_micro_t mic;
    double Fb[9], F0[9], w, P[9], g = 0;
    lce_result r;
    if (!t || !(mu > 0) || !(bulk > 0) || !(f >= 0 && f <= 1)) return LCE_ERR_ARGS;
    m = lce_material_default(LCE_LAW_R2);
    r = lce_tab_material(&m, t, 1);
    if (r != LCE_OK) return r;
    memset(&sd, 0, sizeof sd);
    sd.tab = t; sd.mu = mu;
    m.relaxed = lce_stab_seeded_eval; m.relaxed_ctx = &sd;
    m.mu = mu; m.bulk = bulk; m.f = f;
    /* (1) microstructure at I, (2) base state on that branch, (3) re-seed at the isochoric F0 */
    lce_m3_identity(Fb);
    r = lce_tab_exact(t, NULL, Fb, NULL, &w, P, &mic, NULL);
    if (r != LCE_OK) return r;
    memcpy(sd.seed, mic.l, sizeof sd.seed); sd.have_seed = 1;
    r = lce_stab_base_state(&m, &g, bs);
    if (r != LCE_OK) return r;
    lce_m3_identity(Fb); Fb[8] += g;
    lce_m3_scale(Fb, Fb, 1.0 / cbrt(1.0 + g));
    r = lce_tab_exact(t, NULL, Fb, sd.seed, &w, P, &mic, NULL);
    if (r != LCE_OK) return r;
    memcpy(sd.seed, mic.l, sizeof sd.seed);
    if (gamma) *gamma = g;
    lce_m3_identity(F0); F0[8] += g;
    return lce_stab_moduli(A, &m, F0, o, st);
}

/* SI "Linear stability analysis", the listed W_N^{pattern} values (units of mu). Each entry: the
   two F positions (row*3+col, 0-based) and the value; a 2 in the pattern is ij == kl. */
typedef struct lce__stab_lit { int ij, kl; double v; } lce__stab_lit;
static const lce__stab_lit lce__stab_paper_fc[15] = {
    {0, 0, 100.2039}, {0, 4, 99.7018}, {0, 8, 99.7671}, {1, 1, 0.2333}, {1, 3, 0.2332},
    {2, 2, 0.2336}, {2, 6, 0.2334}, {3, 3, 0.03702}, {4, 4, 99.8917}, {4, 8, 99.8831},
    {5, 5, 0.03702}, {5, 7, 0.03699}, {6, 6, 0.03702}, {7, 7, 0.03702}, {8, 8, 100.0226}};
static const lce__stab_lit lce__stab_paper_lce[12] = {
    {0, 0, 100.17212}, {0, 4, 99.7121}, {0, 8, 99.7793}, {1, 1, 0.2118}, {1, 3, 0.2117},
    {2, 2, 0.2121}, {2, 6, 0.2119}, {3, 3, 0.0100}, {4, 4, 99.8512}, {4, 8, 99.8985},
    {6, 6, 0.0100}, {8, 8, 99.9858}};

/* The Supplement's listed moduli at its base states (B = 100 mu, lambda_s = 2, alpha = 0.05):
     LCE_STAB_PAPER_LCE  pure relaxed LCE, 12 non-zero values, gamma = -0.0006792
     LCE_STAB_PAPER_FC   mixture at f = f_c = 0.963, 15 values, gamma = -0.0006544
   Notation decoded: W_N^{pattern}, pattern a 3x3 array whose entries (row r, column c) mark
   Lambda_rc; two 1s mark d2W/dLambda_ij dLambda_kl, a 2 marks d2W/dLambda_ij^2.
   transpose = 0 reads Lambda_rc as F_rc (our F_ij = delta_ij + du_i/dX_j): then the list implies
     S_33 = A_1313 - A_1331 ~ 2e-4 ~ 0 (free top) and S_11 = A_2121 - A_1221 = -0.20, consistent with
     an equilibrium base state; transpose = 1 reads Lambda_rc = delta_rc + du_c/dX_r (the form the
     Supplement's equations EL(1)-EL(3) are written in, e.g. W^((0,0,2),..) multiplies cos^2 in the
     z-equation), i.e. A_ijkl = W^{ji,lk}. Returns LCE_ERR_ARGS for an unknown `which`. */
LCEDEF lce_result lce_stab_moduli_paper(double A[81], int which, int transpose, double *gamma)
{
    const lce__stab_lit *L;
    int n, e;
    if (which == LCE_STAB_PAPER_LCE) { L = lce__stab_paper_lce; n = 12; if (gamma) *gamma = -0.0006792; }
    else if (which == LCE_STAB_PAPER_FC) { L = lce__stab_paper_fc; n = 15; if (gamma) *gamma = -0.0006544; }
    else return LCE_ERR_ARGS;
    memset(A, 0, 81 * sizeof(double));
    for (e = 0; e < n; e++) {
        int ij = L[e].ij, kl = L[e].kl;
        if (transpose) { ij = 3 * (ij % 3) + ij / 3; kl = 3 * (kl % 3) + kl / 3; }
        A[9 * ij + kl] = L[e].v;
        A[9 * kl + ij] = L[e].v;
    }
    return LCE_OK;
}

/* ---- sweep and threshold ---- */

LCEDEF lce_stab_sweep_options_t lce_stab_sweep_options_default(void)
{
    lce_stab_sweep_options_t o;
    o.steps = 50;
    o.norm = LCE_STAB_NORM_IMPEDANCE;
    o.refine = 1;
    o.theta_max = 0.5 * LCE__PI;
    return o;
}

static lce_result lce__stab_at(const double A[81], double th, lce_stab_norm norm, double *v,
                               lce_stab_sweep_stats_t *st)
{
    lce_stab_info_t in;
    lce_result r = lce_stab_eval(v, A, th, norm, &in);
    if (st) {
        st->evaluations++;
        if (r == LCE_OK || r == LCE_ERR_RANGE) {
            if (!in.elliptic && r == LCE_OK) st->nonelliptic++;
            if (in.degenerate) st->degenerate++;
            if (in.regularized > 0) st->regularized++;
            if (r == LCE_ERR_RANGE) { st->norange++; if (in.nmarginal > 0) st->nonelliptic++; }
        }
    }
    if (r == LCE_ERR_RANGE) { *v = 0; return LCE_OK; }
    return r;
}

LCEDEF lce_result lce_stab_sweep(double *theta_min, double *eig_min, double *curve, const double A[81],
                                 const lce_stab_sweep_options_t *o, lce_stab_sweep_stats_t *st)
{
    lce_stab_sweep_options_t d = lce_stab_sweep_options_default();
    int s, sbest = 0, ev;
    double vbest = 1e300, v, th;
    lce_result r;
    if (!o) o = &d;
    if (st) memset(st, 0, sizeof *st);
    if (o->steps < 1 || !(o->theta_max > 0)) return LCE_ERR_ARGS;
    for (s = 0; s <= o->steps; s++) {
        th = s == o->steps ? o->theta_max : o->theta_max * s / o->steps;
        r = lce__stab_at(A, th, o->norm, &v, st);
        if (r != LCE_OK) return r;
        if (curve) curve[s] = v;
        if (v < vbest) { vbest = v; sbest = s; }
    }
    *theta_min = o->theta_max * sbest / o->steps;
    if (sbest == o->steps) *theta_min = o->theta_max;
    *eig_min = vbest;
    if (o->refine) { /* golden section on the neighbouring grid interval */
        double a = o->theta_max * (sbest > 0 ? sbest - 1 : 0) / o->steps;
        double b = o->theta_max * (sbest < o->steps ? sbest + 1 : o->steps) / o->steps;
        double gr = 0.5 * (sqrt(5.0) - 1), x1, x2, f1, f2;
        x1 = b - gr * (b - a); x2 = a + gr * (b - a);
        r = lce__stab_at(A, x1, o->norm, &f1, NULL); if (r != LCE_OK) return r;
        r = lce__stab_at(A, x2, o->norm, &f2, NULL); if (r != LCE_OK) return r;
        ev = 2;
        while (b - a > 1e-7) {
            ev++;
            if (f1 < f2) { b = x2; x2 = x1; f2 = f1; x1 = b - gr * (b - a); r = lce__stab_at(A, x1, o->norm, &f1, NULL); }
            else { a = x1; x1 = x2; f1 = f2; x2 = a + gr * (b - a); r = lce__stab_at(A, x2, o->norm, &f2, NULL); }
            if (r != LCE_OK) return r;
        }
        if (st) st->evaluations += ev;
        if (f1 < vbest) { vbest = f1; *theta_min = x1; }
        if (f2 < vbest) { vbest = f2; *theta_min = x2; }
        *eig_min = vbest;
    }
    return LCE_OK;
}

static lce_result lce__stab_g(lce_stab_moduli_at_fn fn, void *ctx, double p, const lce_stab_sweep_options_t *o,
                              double *g, double *th)
{
    double A[81];
    lce_result r = fn(ctx, p, A);
    if (r != LCE_OK) return r;
    return lce_stab_sweep(th, g, NULL, A, o, NULL);
}

LCEDEF lce_result lce_stab_find(double *p_c, double *theta_c, lce_stab_moduli_at_fn fn, void *ctx,
                                double p_a, double p_b, double ptol, const lce_stab_sweep_options_t *o,
                                lce_stab_find_stats_t *st)
{
    double ga, gb, ta, tb, a = p_a, b = p_b;
    int it = 0, side = 0;
    lce_result r;
    lce_stab_find_stats_t loc;
    if (!st) st = &loc;
    memset(st, 0, sizeof *st);
    if (!(ptol > 0)) ptol = 1e-7;
    r = lce__stab_g(fn, ctx, a, o, &ga, &ta); if (r != LCE_OK) return r;
    r = lce__stab_g(fn, ctx, b, o, &gb, &tb); if (r != LCE_OK) return r;
    it = 2;
    if ((ga < 0) == (gb < 0)) { st->iterations = it; st->g_lo = ga; st->g_hi = gb; return LCE_ERR_ARGS; }
    while (fabs(b - a) > ptol && it < 200) {
        double c = (a * gb - b * ga) / (gb - ga), gc, tc;
        double lo = fmin(a, b), hi = fmax(a, b);
        if (!(c > lo + 0.02 * (hi - lo) && c < hi - 0.02 * (hi - lo))) c = 0.5 * (a + b);
        r = lce__stab_g(fn, ctx, c, o, &gc, &tc); if (r != LCE_OK) return r;
        it++;
        if ((gc < 0) == (ga < 0)) {
            a = c; ga = gc; ta = tc;
            if (side == -1) gb *= 0.5; /* Illinois */
            side = -1;
        } else {
            b = c; gb = gc; tb = tc;
            if (side == 1) ga *= 0.5;
            side = 1;
        }
    }
    *p_c = 0.5 * (a + b);
    *theta_c = ga < 0 ? ta : tb;
    st->iterations = it; st->bracket = fabs(b - a); st->g_lo = ga; st->g_hi = gb;
    return LCE_OK;
}

/* ======================================================================================
   10. OUTPUT: SVG plots, PNG images and annotated maps
   ====================================================================================== */
/* METHOD NOTES
   Shared helpers (used by every section's file formats; they sit here with the writers, and go to
   section 1 if an earlier section is to call them):
     lce__fnv1a      FNV-1a 64-bit (offset basis 0xcbf29ce484222325, prime 0x100000001b3), chainable.
     lce__wall_seconds  monotonic wall clock: POSIX clock_gettime(CLOCK_MONOTONIC) where the headers
                     expose it (see the prelude at the top of the file), else C11 timespec_get
                     (real time, not monotonic), else time() (1 s resolution).
     lce__put/get_u32, _u64, _f64: little-endian, byte by byte, so files are the same on any host;
                     doubles travel as their IEEE-754 bit pattern (memcpy to uint64_t).
     lce__file_begin/commit/abort: atomic file writes (see the section banner). The temporary is
                     "<path>.tmp<8 hex digits>", created beside path so that rename() replaces path
                     in one step (POSIX); a symbolic link at path is replaced by the new file, not
                     followed. Not synced to disk (no fsync): atomic against failed writes and
                     concurrent readers, not against power loss. On Windows the old file is removed
                     before the rename (a short window without the file).
   Deflate (RFC 1951) in a zlib stream (RFC 1950, header 0x78 0x9c, Adler-32 trailer):
     LZ77 over a 32 KB window: a hash of the next 3 bytes heads a chain through earlier positions
     (at most LCE__Z_CHAIN links, stopping at a 258-byte match); lazy evaluation as in zlib: a match
     shorter than LCE__Z_LAZY is deferred when the next position has a longer one. Tokens are cut into
     blocks of LCE__Z_BLOCK; each block is emitted as the cheapest of stored, fixed-Huffman and
     dynamic-Huffman (exact bit counts), so incompressible input grows by 5 bytes per block (a
     block of literals is 32 KB: 0.015%, measured 3000000 -> 3001523 bytes on random RGB).
     Huffman code lengths from the two-queue tree on sorted frequencies; when a code is deeper than
     the limit (15 bits, 7 for the code-length code) the frequencies are halved (rounding up, so no
     used symbol vanishes) and the tree rebuilt: not optimal, but within a fraction of a percent, and
     the loop ends because equal frequencies give a balanced tree. A code with fewer than two used
     symbols gets a second, unused length-1 code, so every code is complete (strict inflaters accept).
   PNG (ISO/IEC 15948, W3C PNG 2nd ed.): IHDR 8-bit RGB or palette (then PLTE), one IDAT, IEND,
     CRC-32 per chunk (table of the reflected polynomial 0xEDB88320). Each row's filter (None, Sub, Up, Average, Paeth) is the
     one minimising the sum of |filtered byte| read as signed bytes (spec section 12.8 heuristic).
   Map: the image is drawn in palette indices (250 colour-map levels, then white, black, the NaN
     grey, the box grey) and written as an 8-bit palette PNG, a third of the RGB data before
     compression; each sample is a scale x scale block (nearest sample, no smoothing, so what is
     seen is the data; the pixel aspect is that of the samples, the arrow is mapped through the
     axes' units per pixel so it points the right way on anisotropic axes). Ticks are 1/2/5 x 10^k
     steps, coarsened until the labels fit, refined until two fall inside the range. The font is 95
     glyphs of 5x9 bits (7 above the baseline, 2 descender rows), one uint64_t per glyph, row r in
     bits 5r..5r+4, leftmost column in the highest of those bits. */


/* ---- growable byte buffer and LSB-first bit writer ---- */
typedef struct lce__buf { unsigned char *p; size_t n, cap; int err; } lce__buf_t;

static int lce__buf_reserve(lce__buf_t *b, size_t extra)
{
    size_t want = b->n + extra, cap = b->cap ? b->cap : 4096;
    unsigned char *q;
    if (b->err) return 0;
    if (want <= b->cap) return 1;
    while (cap < want) cap *= 2;
    q = (unsigned char *)LCE_REALLOC(b->p, cap);
    if (!q) { b->err = 1; return 0; }
    b->p = q; b->cap = cap;
    return 1;
}
static void lce__buf_put(lce__buf_t *b, const void *d, size_t n)
{
    if (n && lce__buf_reserve(b, n)) { memcpy(b->p + b->n, d, n); b->n += n; }
}

typedef struct lce__bitw { lce__buf_t *b; uint32_t acc; int nacc; } lce__bitw_t;

static void lce__bits(lce__bitw_t *w, uint32_t v, int n) /* n <= 24 */
{
    w->acc |= v << w->nacc;
    w->nacc += n;
    while (w->nacc >= 8) {
        unsigned char c = (unsigned char)w->acc;
        if (w->b->n < w->b->cap) w->b->p[w->b->n++] = c;
        else lce__buf_put(w->b, &c, 1);
        w->acc >>= 8; w->nacc -= 8;
    }
}
static void lce__bits_align(lce__bitw_t *w)
{
    if (w->nacc > 0) lce__bits(w, 0, 8 - w->nacc);
}

/* ---- Huffman codes ---- */
/* Code lengths len[0..n) for frequencies freq[0..n), no code longer than maxbits (see the notes). */
static void lce__huff_lengths(const uint32_t *freq, int n, int maxbits, unsigned char *len)
{
    uint32_t f[288], w[2 * 288];
    int sym[288], parent[2 * 288], depth[2 * 288];
    int m, i, j;
    for (i = 0; i < n; i++) { f[i] = freq[i]; len[i] = 0; }
    for (;;) {
        int nl, ni, li = 0, ii, maxd = 0;
        m = 0;
        for (i = 0; i < n; i++)
            if (f[i]) sym[m++] = i;
        if (m < 2) { /* a complete code needs two symbols: add an unused one */
            int a = m ? sym[0] : 0;
            len[a] = 1; len[a == 0 ? 1 : 0] = 1;
            return;
        }
        for (i = 1; i < m; i++) { /* insertion sort by frequency (n <= 288) */
            int s = sym[i];
            for (j = i; j > 0 && f[sym[j - 1]] > f[s]; j--) sym[j] = sym[j - 1];
            sym[j] = s;
        }
        /* nodes 0..m-1 are the sorted leaves, m.. the internal nodes in creation order */
        for (i = 0; i < m; i++) w[i] = f[sym[i]];
        nl = m; ni = m; ii = m;
        for (i = 0; i < m - 1; i++) {
            int k, a[2];
            for (k = 0; k < 2; k++) {
                if (li < nl && (ii >= ni || w[li] <= w[ii])) a[k] = li++;
                else a[k] = ii++;
            }
            w[ni] = w[a[0]] + w[a[1]];
            parent[a[0]] = parent[a[1]] = ni;
            ni++;
        }
        depth[ni - 1] = 0;
        for (i = ni - 2; i >= 0; i--) {
            depth[i] = depth[parent[i]] + 1;
            if (i < m && depth[i] > maxd) maxd = depth[i];
        }
        if (maxd <= maxbits) {
            for (i = 0; i < m; i++) len[sym[i]] = (unsigned char)depth[i];
            return;
        }
        for (i = 0; i < n; i++) f[i] = (f[i] + 1) / 2;
    }
}

/* Canonical codes (RFC 1951 3.2.2), bit-reversed for the LSB-first stream. */
static void lce__huff_codes(const unsigned char *len, int n, uint16_t *code)
{
    int count[16] = {0}, next[16], i, b, c = 0;
    for (i = 0; i < n; i++) count[len[i]]++;
    count[0] = 0;
    for (b = 1; b < 16; b++) { c = (c + count[b - 1]) << 1; next[b] = c; }
    for (i = 0; i < n; i++)
        if (len[i]) {
            int v = next[len[i]]++, r = 0;
            for (b = 0; b < len[i]; b++) { r = (r << 1) | (v & 1); v >>= 1; }
            code[i] = (uint16_t)r;
        }
}

/* ---- deflate ---- */
#define LCE__Z_WIN 32768
#define LCE__Z_HBITS 15
#define LCE__Z_CHAIN 128
#define LCE__Z_LAZY 32
#define LCE__Z_BLOCK 32768

static const uint16_t lce__z_lbase[29] = {3, 4, 5, 6, 7, 8, 9, 10, 11, 13, 15, 17, 19, 23, 27, 31,
                                          35, 43, 51, 59, 67, 83, 99, 115, 131, 163, 195, 227, 258};
static const unsigned char lce__z_lext[29] = {0, 0, 0, 0, 0, 0, 0, 0, 1, 1, 1, 1, 2, 2, 2, 2,
                                              3, 3, 3, 3, 4, 4, 4, 4, 5, 5, 5, 5, 0};
static const uint16_t lce__z_dbase[30] = {1, 2, 3, 4, 5, 7, 9, 13, 17, 25, 33, 49, 65, 97, 129, 193,
                                          257, 385, 513, 769, 1025, 1537, 2049, 3073, 4097, 6145,
                                          8193, 12289, 16385, 24577};
static const unsigned char lce__z_dext[30] = {0, 0, 0, 0, 1, 1, 2, 2, 3, 3, 4, 4, 5, 5, 6, 6,
                                              7, 7, 8, 8, 9, 9, 10, 10, 11, 11, 12, 12, 13, 13};
static const unsigned char lce__z_clorder[19] = {16, 17, 18, 0, 8, 7, 9, 6, 10, 5, 11, 4, 12, 3, 13, 2,
                                                 14, 1, 15};

typedef struct lce__z {
    const unsigned char *in; size_t n;
    int32_t head[1 << LCE__Z_HBITS], prev[LCE__Z_WIN];
    size_t ins;                          /* positions below this are in the hash chains */
    uint16_t tlen[LCE__Z_BLOCK], tval[LCE__Z_BLOCK]; /* len 0: literal tval; else length, distance */
    unsigned char lcode[259], dcode_lo[512]; /* length -> code; distance-1 >> 0/7 -> code */
    int nt;
    size_t bstart;                       /* input offset where the current block starts */
    lce__bitw_t w;
} lce__z_t;

static int lce__z_dcode(const lce__z_t *z, int d)
{
    return d <= 256 ? z->dcode_lo[d - 1] : z->dcode_lo[256 + ((d - 1) >> 7)];
}

static uint32_t lce__z_hash(const unsigned char *p)
{
    uint32_t v = (uint32_t)p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16;
    return (v * 2654435761u) >> (32 - LCE__Z_HBITS);
}

/* longest match for position i among earlier positions within the window */
static int lce__z_find(lce__z_t *z, size_t i, int *dist)
{
    const unsigned char *in = z->in;
    size_t maxlen = z->n - i;
    int best = 0, chain = LCE__Z_CHAIN;
    int32_t c;
    if (maxlen < 3) return 0;
    if (maxlen > 258) maxlen = 258;
    while (z->ins < i) { /* bring the chains up to i - 1 */
        size_t p = z->ins++;
        if (p + 3 <= z->n) {
            uint32_t h = lce__z_hash(in + p);
            z->prev[p & (LCE__Z_WIN - 1)] = z->head[h];
            z->head[h] = (int32_t)p;
        }
    }
    c = z->head[lce__z_hash(in + i)];
    while (c >= 0 && i - (size_t)c <= LCE__Z_WIN && chain-- > 0) {
        const unsigned char *a = in + c, *b = in + i;
        if (a[best] == b[best] && a[0] == b[0] && a[1] == b[1]) {
            size_t l = 2;
            while (l < maxlen && a[l] == b[l]) l++;
            if ((int)l > best) {
                best = (int)l; *dist = (int)(i - (size_t)c);
                if (l == maxlen) break;
            }
        }
        {
            int32_t nx = z->prev[c & (LCE__Z_WIN - 1)];
            if (nx >= c) break; /* a slot reused by a newer position: the chain ends */
            c = nx;
        }
    }
    return best >= 3 ? best : 0;
}

/* Emits the tokens gathered so far as one block (stored, fixed or dynamic, whichever is shortest). */
static void lce__z_block(lce__z_t *z, size_t bend, int final)
{
    uint32_t lf[286], df[30], cf[19];
    unsigned char ll[286 + 30], *dl = ll + 286, cl[19], fl[288], fd[30], rle[286 + 30], rlx[286 + 30];
    uint16_t lc[286], dc[30], cc[19];
    int i, k, nlit, ndist, nclen, nrle = 0;
    uint64_t extra = 0, cdyn, cfix, csto, nbytes = bend - z->bstart;
    memset(lf, 0, sizeof lf); memset(df, 0, sizeof df); memset(cf, 0, sizeof cf);
    for (k = 0; k < z->nt; k++) {
        if (!z->tlen[k]) lf[z->tval[k]]++;
        else {
            int a = z->lcode[z->tlen[k]], d = lce__z_dcode(z, z->tval[k]);
            lf[257 + a]++; df[d]++;
            extra += lce__z_lext[a] + lce__z_dext[d];
        }
    }
    lf[256] = 1;
    lce__huff_lengths(lf, 286, 15, ll);
    lce__huff_lengths(df, 30, 15, dl);
    for (nlit = 286; nlit > 257 && !ll[nlit - 1]; nlit--) {}
    for (ndist = 30; ndist > 1 && !dl[ndist - 1]; ndist--) {}
    /* run-length code of the literal/length lengths followed by the distance lengths (RFC 3.2.7) */
    {
        unsigned char all[286 + 30];
        int tot = nlit + ndist;
        memcpy(all, ll, (size_t)nlit); memcpy(all + nlit, dl, (size_t)ndist);
        for (i = 0; i < tot;) {
            int r = 1;
            while (i + r < tot && all[i + r] == all[i]) r++;
            if (all[i] == 0 && r >= 3) {
                if (r > 138) r = 138;
                if (r <= 10) { rle[nrle] = 17; rlx[nrle++] = (unsigned char)(r - 3); }
                else { rle[nrle] = 18; rlx[nrle++] = (unsigned char)(r - 11); }
                i += r;
            } else if (all[i] != 0 && r >= 4) {
                rle[nrle] = all[i]; rlx[nrle++] = 0; i++;
                r--;
                if (r > 6) r = 6;
                rle[nrle] = 16; rlx[nrle++] = (unsigned char)(r - 3);
                i += r;
            } else { rle[nrle] = all[i]; rlx[nrle++] = 0; i++; }
        }
    }
    for (i = 0; i < nrle; i++) cf[rle[i]]++;
    lce__huff_lengths(cf, 19, 7, cl);
    for (nclen = 19; nclen > 4 && !cl[lce__z_clorder[nclen - 1]]; nclen--) {}
    /* exact sizes in bits */
    cdyn = 3 + 5 + 5 + 4 + 3 * (uint64_t)nclen + extra;
    for (i = 0; i < nrle; i++) cdyn += cl[rle[i]] + (rle[i] == 16 ? 2 : rle[i] == 17 ? 3 : rle[i] == 18 ? 7 : 0);
    for (i = 0; i < 286; i++) cdyn += (uint64_t)lf[i] * ll[i];
    for (i = 0; i < 30; i++) cdyn += (uint64_t)df[i] * dl[i];
    for (i = 0; i < 288; i++) fl[i] = (unsigned char)(i < 144 ? 8 : i < 256 ? 9 : i < 280 ? 7 : 8);
    for (i = 0; i < 30; i++) fd[i] = 5;
    cfix = 3 + extra;
    for (i = 0; i < 286; i++) cfix += (uint64_t)lf[i] * fl[i];
    for (i = 0; i < 30; i++) cfix += (uint64_t)df[i] * 5;
    csto = 8 * (nbytes + 5 * (nbytes / 65535 + 1)) + 8; /* with up to a byte of alignment */

    if (csto < cdyn && csto < cfix) {
        size_t pos = z->bstart;
        do {
            size_t len = bend - pos > 65535 ? 65535 : bend - pos;
            unsigned char hdr[4];
            lce__bits(&z->w, (final && pos + len == bend) ? 1u : 0u, 3);
            lce__bits_align(&z->w);
            hdr[0] = (unsigned char)len; hdr[1] = (unsigned char)(len >> 8);
            hdr[2] = (unsigned char)~len; hdr[3] = (unsigned char)(~len >> 8);
            lce__buf_put(z->w.b, hdr, 4);
            lce__buf_put(z->w.b, z->in + pos, len);
            pos += len;
        } while (pos < bend);
    } else {
        const unsigned char *L = ll, *D = dl;
        if (cfix <= cdyn) {
            lce__bits(&z->w, final ? 3u : 2u, 3); /* BTYPE 01 */
            L = fl; D = fd;
            lce__huff_codes(fl, 286, lc); lce__huff_codes(fd, 30, dc);
        } else {
            lce__bits(&z->w, final ? 5u : 4u, 3); /* BTYPE 10 */
            lce__bits(&z->w, (uint32_t)(nlit - 257), 5);
            lce__bits(&z->w, (uint32_t)(ndist - 1), 5);
            lce__bits(&z->w, (uint32_t)(nclen - 4), 4);
            for (i = 0; i < nclen; i++) lce__bits(&z->w, cl[lce__z_clorder[i]], 3);
            lce__huff_codes(cl, 19, cc);
            for (i = 0; i < nrle; i++) {
                lce__bits(&z->w, cc[rle[i]], cl[rle[i]]);
                if (rle[i] >= 16) lce__bits(&z->w, rlx[i], rle[i] == 16 ? 2 : rle[i] == 17 ? 3 : 7);
            }
            lce__huff_codes(ll, 286, lc); lce__huff_codes(dl, 30, dc);
        }
        for (k = 0; k < z->nt; k++) {
            if (!z->tlen[k]) lce__bits(&z->w, lc[z->tval[k]], L[z->tval[k]]);
            else {
                int len = z->tlen[k], d = z->tval[k], a = z->lcode[len], b = lce__z_dcode(z, d);
                lce__bits(&z->w, lc[257 + a], L[257 + a]);
                if (lce__z_lext[a]) lce__bits(&z->w, (uint32_t)(len - lce__z_lbase[a]), lce__z_lext[a]);
                lce__bits(&z->w, dc[b], D[b]);
                if (lce__z_dext[b]) lce__bits(&z->w, (uint32_t)(d - lce__z_dbase[b]), lce__z_dext[b]);
            }
        }
        lce__bits(&z->w, lc[256], L[256]);
    }
    z->nt = 0;
    z->bstart = bend;
}

static uint32_t lce__adler32(const unsigned char *p, size_t n)
{
    uint32_t a = 1, b = 0;
    while (n > 0) {
        size_t k = n < 5552 ? n : 5552; /* largest run without 32-bit overflow (zlib's NMAX) */
        n -= k;
        while (k--) { a += *p++; b += a; }
        a %= 65521u; b %= 65521u;
    }
    return (b << 16) | a;
}

/* zlib stream (RFC 1950) of in[0..n) into *out (allocated, *outn bytes; free with LCE_FREE). */
LCE__MAYBE_UNUSED static lce_result lce__zlib_compress(unsigned char **out, size_t *outn, const unsigned char *in, size_t n)
{
    lce__z_t *z;
    lce__buf_t b = {NULL, 0, 0, 0};
    size_t i = 0;
    int k, len = 0, dist = 0, pending = 0;
    unsigned char tail[4];
    *out = NULL; *outn = 0;
    if ((!in && n) || n > 0x7fffffffu) return LCE_ERR_ARGS;
    z = (lce__z_t *)LCE_MALLOC(sizeof *z);
    if (!z) return LCE_ERR_NOMEM;
    z->in = in; z->n = n; z->ins = 0; z->nt = 0; z->bstart = 0;
    for (k = 0; k < (1 << LCE__Z_HBITS); k++) z->head[k] = -1;
    for (k = 0; k < 29; k++) { /* length -> code */
        int l, top = k < 28 ? lce__z_lbase[k + 1] : 259;
        for (l = lce__z_lbase[k]; l < top && l <= 258; l++) z->lcode[l] = (unsigned char)k;
    }
    z->lcode[258] = 28;
    for (k = 0; k < 30; k++) { /* distance -> code, direct below 257, by d-1 >> 7 above */
        int d, top = k < 29 ? lce__z_dbase[k + 1] : 32769;
        for (d = lce__z_dbase[k]; d < top; d++) {
            if (d <= 256) z->dcode_lo[d - 1] = (unsigned char)k;
            else z->dcode_lo[256 + ((d - 1) >> 7)] = (unsigned char)k;
        }
    }
    z->w.b = &b; z->w.acc = 0; z->w.nacc = 0;
    lce__buf_reserve(&b, n / 2 + 64);
    { static const unsigned char hdr[2] = {0x78, 0x9c}; lce__buf_put(&b, hdr, 2); }
    while (i < n && !b.err) {
        if (!pending) len = lce__z_find(z, i, &dist);
        pending = 0;
        if (len && len < LCE__Z_LAZY && i + 1 < n) { /* lazy: a longer match one byte later wins */
            int d2 = 0, l2 = lce__z_find(z, i + 1, &d2);
            if (l2 > len) {
                z->tlen[z->nt] = 0; z->tval[z->nt++] = in[i];
                i++; len = l2; dist = d2; pending = 1;
                if (z->nt == LCE__Z_BLOCK) lce__z_block(z, i, 0);
                continue;
            }
        }
        if (len) { z->tlen[z->nt] = (uint16_t)len; z->tval[z->nt++] = (uint16_t)dist; i += (size_t)len; }
        else { z->tlen[z->nt] = 0; z->tval[z->nt++] = in[i]; i++; }
        if (z->nt == LCE__Z_BLOCK) lce__z_block(z, i, 0);
    }
    lce__z_block(z, n, 1);
    lce__bits_align(&z->w);
    lce__put_be32(tail, lce__adler32(in, n));
    lce__buf_put(&b, tail, 4);
    LCE_FREE(z);
    if (b.err) { LCE_FREE(b.p); return LCE_ERR_NOMEM; }
    *out = b.p; *outn = b.n;
    return LCE_OK;
}

/* ---- PNG ---- */
static uint32_t lce__crc_table[256];
static int lce__crc_ready = 0;

static uint32_t lce__crc32(uint32_t crc, const unsigned char *p, size_t n)
{
    size_t i;
    if (!lce__crc_ready) { /* table of the reflected polynomial 0xEDB88320 (PNG spec, annex D) */
        uint32_t c, k;
        int j;
        for (k = 0; k < 256; k++) {
            c = k;
            for (j = 0; j < 8; j++) c = (c & 1) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
            lce__crc_table[k] = c;
        }
        lce__crc_ready = 1;
    }
    crc = ~crc;
    for (i = 0; i < n; i++) crc = lce__crc_table[(crc ^ p[i]) & 0xff] ^ (crc >> 8);
    return ~crc;
}

static void lce__png_chunk(FILE *fp, const char *type, const unsigned char *data, uint32_t n)
{
    unsigned char hdr[8], crcb[4];
    uint32_t crc;
    lce__put_be32(hdr, n);
    memcpy(hdr + 4, type, 4);
    crc = lce__crc32(0, hdr + 4, 4);
    if (n) crc = lce__crc32(crc, data, n);
    lce__put_be32(crcb, crc);
    fwrite(hdr, 1, 8, fp); /* errors are sticky: lce__file_commit sees them */
    if (n) fwrite(data, 1, n, fp);
    fwrite(crcb, 1, 4, fp);
}

static int lce__paeth(int a, int b, int c)
{
    int p = a + b - c, pa = abs(p - a), pb = abs(p - b), pc = abs(p - c);
    return pa <= pb && pa <= pc ? a : pb <= pc ? b : c;
}

/* 8-bit PNG of pix (bpp = 3: RGB; bpp = 1: indices into pal[3*npal], 1 <= npal <= 256) */
static lce_result lce__png_write(const char *path, int w, int h, const unsigned char *pix, int bpp,
                                 const unsigned char *pal, int npal)
{
    static const unsigned char sig[8] = {137, 80, 78, 71, 13, 10, 26, 10};
    unsigned char ihdr[13], *raw, *z = NULL, *cand;
    size_t stride, rawn, zn = 0;
    lce__file_t f;
    lce_result r;
    int y;
    if (w <= 0 || h <= 0 || !pix || (double)w * h > (double)(1 << 28)) return LCE_ERR_ARGS;
    stride = (size_t)bpp * w;
    rawn = (size_t)h * (stride + 1);
    raw = (unsigned char *)LCE_MALLOC(rawn);
    cand = (unsigned char *)LCE_MALLOC(5 * stride);
    if (!raw || !cand) { LCE_FREE(raw); LCE_FREE(cand); return LCE_ERR_NOMEM; }
    for (y = 0; y < h; y++) { /* the five filters of each row; keep the least sum of |signed byte| */
        const unsigned char *cur = pix + (size_t)y * stride, *up = y ? cur - stride : NULL;
        unsigned long best = 0;
        int ft, bestf = 0;
        size_t x;
        for (ft = 0; ft < 5; ft++) {
            unsigned char *o = cand + (size_t)ft * stride;
            unsigned long sum = 0;
            for (x = 0; x < stride; x++) {
                int a = x >= (size_t)bpp ? cur[x - bpp] : 0, b = up ? up[x] : 0;
                int c = (x >= (size_t)bpp && up) ? up[x - bpp] : 0;
                int pred = ft == 0 ? 0 : ft == 1 ? a : ft == 2 ? b : ft == 3 ? (a + b) / 2 : lce__paeth(a, b, c);
                unsigned char v = (unsigned char)(cur[x] - pred);
                o[x] = v;
                sum += v < 128 ? v : 256u - v;
            }
            if (ft == 0 || sum < best) { best = sum; bestf = ft; }
        }
        raw[(size_t)y * (stride + 1)] = (unsigned char)bestf;
        memcpy(raw + (size_t)y * (stride + 1) + 1, cand + (size_t)bestf * stride, stride);
    }
    LCE_FREE(cand);
    r = lce__zlib_compress(&z, &zn, raw, rawn);
    LCE_FREE(raw);
    if (r != LCE_OK) return r;
    lce__put_be32(ihdr, (uint32_t)w); lce__put_be32(ihdr + 4, (uint32_t)h);
    ihdr[8] = 8; ihdr[9] = (unsigned char)(bpp == 3 ? 2 : 3); /* 8-bit RGB or palette */
    ihdr[10] = 0; ihdr[11] = 0; ihdr[12] = 0;                  /* deflate, adaptive filters, no interlace */
    r = lce__file_begin(&f, path, "wb");
    if (r != LCE_OK) { LCE_FREE(z); return r; }
    fwrite(sig, 1, 8, f.fp);
    lce__png_chunk(f.fp, "IHDR", ihdr, 13);
    if (bpp == 1) lce__png_chunk(f.fp, "PLTE", pal, (uint32_t)(3 * npal));
    lce__png_chunk(f.fp, "IDAT", z, (uint32_t)zn);
    lce__png_chunk(f.fp, "IEND", NULL, 0);
    LCE_FREE(z);
    return lce__file_commit(&f);
}

LCEDEF lce_result lce_png_write_rgb(const char *path, int w, int h, const unsigned char *rgb)
{
    return lce__png_write(path, w, h, rgb, 3, NULL, 0);
}

LCEDEF void lce_colormap(double t, unsigned char rgb[3])
{
    /* viridis anchor colours at t = 0, 1/4, 1/2, 3/4, 1, interpolated linearly */
    static const double c[5][3] = {{68, 1, 84}, {59, 82, 139}, {33, 145, 140}, {94, 201, 98}, {253, 231, 37}};
    double s;
    int k, i;
    if (!(t > 0)) t = 0;
    if (t > 1) t = 1;
    s = t * 4.0;
    k = (int)s;
    if (k > 3) k = 3;
    s -= k;
    for (i = 0; i < 3; i++) rgb[i] = (unsigned char)(c[k][i] + s * (c[k + 1][i] - c[k][i]) + 0.5);
}

/* ---- raster drawing: pixels, rectangles, thick lines, bitmap text ---- */
static const uint64_t lce__font[95] = { /* ASCII 32..126, see the method notes */
    0x000000000000ull, 0x000100421084ull, 0x00000000014aull, 0x000295f57d4aull, 0x00013c5751e4ull, /*   ! " # $ */
    0x0000e6820b38ull, 0x00036554524cull, 0x000000000084ull, 0x000088842082ull, 0x000208210888ull, /* % & ' ( ) */
    0x000009575480ull, 0x0000084f9080ull, 0x082318000000ull, 0x0000000f8000ull, 0x000318000000ull, /* * + , - . */
    0x000020820820ull, 0x0003a39ace2eull, 0x000388421184ull, 0x0007d041062eull, 0x0003a211105full, /* / 0 1 2 3 */
    0x000085f928c2ull, 0x0003a210fa1full, 0x0003a31f4106ull, 0x00021082083full, 0x0003a317462eull, /* 4 5 6 7 8 */
    0x00030417c62eull, 0x000018c03180ull, 0x004118c03180ull, 0x000088882082ull, 0x000001f07c00ull, /* 9 : ; < = */
    0x000208208888ull, 0x00010041062eull, 0x0003a17ade2eull, 0x0004631fc62eull, 0x0007a31f463eull, /* > ? @ A B */
    0x0003a308422eull, 0x00072518c65cull, 0x0007e10f421full, 0x0004210f421full, 0x0003e31bc22eull, /* C D E F G */
    0x0004631fc631ull, 0x00038842108eull, 0x000324210847ull, 0x0004654c5251ull, 0x0007e1084210ull, /* H I J K L */
    0x0004631ad771ull, 0x00046319d731ull, 0x0003a318c62eull, 0x0004210f463eull, 0x00036558c62eull, /* M N O P Q */
    0x0004654f463eull, 0x00078217420full, 0x00010842109full, 0x0003a318c631ull, 0x00011518c631ull, /* R S T U V */
    0x0004775ac631ull, 0x000462a22a31ull, 0x000108422a31ull, 0x0007e082083full, 0x00039084210eull, /* W X Y Z [ */
    0x000002222200ull, 0x00038421084eull, 0x000000004544ull, 0x00f800000000ull, 0x000000000088ull, /* \ ] ^ _ ` */
    0x0003e2f0b800ull, 0x0007a31cda10ull, 0x0003a3083800ull, 0x0003e319b421ull, 0x0003a1f8b800ull, /* a b c d e */
    0x0002108e2126ull, 0x0e885f18bc00ull, 0x0004631cda10ull, 0x000388423004ull, 0x0c9084211802ull, /* f g h i j */
    0x0004a98a4a10ull, 0x00038842108cull, 0x0004635ae800ull, 0x0004631cd800ull, 0x0003a318b800ull, /* k l m n o */
    0x1087a318f800ull, 0x010be318bc00ull, 0x0004210cd800ull, 0x000782e83800ull, 0x000192847108ull, /* p q r s t */
    0x00036718c400ull, 0x00011518c400ull, 0x0002ab58c400ull, 0x000454454400ull, 0x0e885f18c400ull, /* u v w x y */
    0x0007d0417c00ull, 0x000088441082ull, 0x000108421084ull, 0x000208411088ull, 0x0000002aa000ull  /* z { | } ~ */
};

/* the map is drawn in palette indices: LCE__MAP_LEVELS colour-map levels, then the annotation inks */
#define LCE__MAP_LEVELS 250
enum { LCE__INK_WHITE = LCE__MAP_LEVELS, LCE__INK_BLACK, LCE__INK_NAN, LCE__INK_BOX, LCE__INK_COUNT };
typedef struct lce__img { unsigned char *p; int w, h; } lce__img_t;

static void lce__img_px(lce__img_t *im, int x, int y, int c)
{
    if (x >= 0 && y >= 0 && x < im->w && y < im->h) im->p[(size_t)y * im->w + x] = (unsigned char)c;
}
static void lce__img_rect(lce__img_t *im, int x, int y, int w, int h, int c)
{
    int i, j;
    for (j = y; j < y + h; j++)
        for (i = x; i < x + w; i++) lce__img_px(im, i, j, c);
}
/* a line of thickness th (a th x th square stamped every pixel step) */
static void lce__img_line(lce__img_t *im, double xa, double ya, double xb, double yb, int th, int c)
{
    double dx = xb - xa, dy = yb - ya, L = fabs(dx) > fabs(dy) ? fabs(dx) : fabs(dy);
    int k, n = (int)ceil(L) + 1;
    for (k = 0; k < n; k++) {
        double t = n > 1 ? (double)k / (n - 1) : 0;
        lce__img_rect(im, (int)floor(xa + t * dx - 0.5 * (th - 1) + 0.5),
                      (int)floor(ya + t * dy - 0.5 * (th - 1) + 0.5), th, th, c);
    }
}
static int lce__text_w(const char *s, int sc) { int n = s ? (int)strlen(s) : 0; return n ? (6 * n - 1) * sc : 0; }
/* text with its top-left corner (cap height 7 sc, descenders 2 sc below) at (x, y); vertical != 0:
   rotated a quarter turn anticlockwise, reading upwards, its first letter's bottom-left at (x, y) */
static void lce__img_text(lce__img_t *im, int x, int y, const char *s, int sc, int vertical, int c)
{
    int k, r, col;
    for (k = 0; s && s[k]; k++) {
        int ch = (unsigned char)s[k];
        uint64_t g = lce__font[(ch >= 32 && ch <= 126 ? ch : '?') - 32];
        for (r = 0; r < 9; r++)
            for (col = 0; col < 5; col++)
                if ((g >> (5 * r + 4 - col)) & 1) {
                    int gx = 6 * k + col;
                    if (!vertical) lce__img_rect(im, x + gx * sc, y + r * sc, sc, sc, c);
                    else lce__img_rect(im, x + r * sc, y - (gx + 1) * sc, sc, sc, c);
                }
    }
}

/* "nice" tick spacing: 1, 2 or 5 times a power of ten, about n ticks over [lo, hi] */
static double lce__nice_step(double lo, double hi, int n)
{
    double raw = (hi - lo) / n, p, f;
    if (!(raw > 0) || !lce__finite(raw)) return 1.0;
    p = pow(10.0, floor(log10(raw)));
    f = raw / p;
    return (f < 1.5 ? 1 : f < 3.5 ? 2 : f < 7.5 ? 5 : 10) * p;
}
/* a nice step with at least two ticks inside [lo, hi] (refined 5 -> 2 -> 1 -> 0.5 as needed) */
static double lce__nice_ticks(double lo, double hi, int n)
{
    double st = lce__nice_step(lo, hi, n);
    int k;
    for (k = 0; k < 4 && floor(hi / st + 1e-9) - ceil(lo / st - 1e-9) < 1; k++) {
        double f = st / pow(10.0, floor(log10(st) + 1e-9));
        st *= f > 4.5 ? 0.4 : 0.5;
    }
    return st;
}
/* the next coarser nice step (1 -> 2 -> 5 -> 10) */
static double lce__nice_up(double st)
{
    double f = st / pow(10.0, floor(log10(st) + 1e-9));
    return st * (f < 1.5 ? 2 : f < 3.5 ? 2.5 : 2);
}
/* tick label of k*step with as many decimals as the step needs */
static void lce__tick_label(char *buf, double v, double step)
{
    int dec = step >= 1 ? 0 : (int)ceil(-log10(step) - 1e-9);
    if (fabs(v) < 1e-9 * step) v = 0;
    if (dec > 9 || fabs(v) >= 1e6) sprintf(buf, "%.3g", v);
    else sprintf(buf, "%.*f", dec, v);
}
/* range of integer tick indices for [lo, hi] */
static void lce__tick_range(double lo, double hi, double step, long *k0, long *k1)
{
    if (!(fabs(lo / step) < 1e12 && fabs(hi / step) < 1e12)) { *k0 = 1; *k1 = 0; return; } /* no ticks */
    *k0 = (long)ceil(lo / step - 1e-9);
    *k1 = (long)floor(hi / step + 1e-9);
    if (*k1 - *k0 > 100) *k1 = *k0 + 100;
}

/* palette index of value v: the nearest of the colour map's levels, or the NaN ink */
static int lce__map_level(double v, double vmin, double vmax)
{
    double t = (v - vmin) / (vmax - vmin);
    if (!lce__finite(v)) return LCE__INK_NAN;
    if (!(t > 0)) t = 0;
    if (t > 1) t = 1;
    return (int)floor(t * (LCE__MAP_LEVELS - 1) + 0.5);
}

/* the map's layout (pixels): field scale, axis and colour-bar ranges and tick steps, margins */
typedef struct lce__map_layout {
    double x0, x1, y0, y1, vmin, vmax, xs, ys, vs;  /* axis ranges, colour range, tick steps */
    int s, ts, pad, tl, lh;    /* pixels per sample, text scale, padding, tick length, line height */
    int PW, PH, left, top;     /* the field's size and position */
    int right0, bw, cbh, vbw;  /* colour bar: left, width, height, widest tick label */
    int abox, aw, sq, hasarrow; /* arrow box: height, width, the arrow's square */
    int W, H;                  /* the image */
} lce__map_layout_t;

/* text scale, margins from the widest labels, tick steps coarsened until the labels fit;
   LCE_ERR_ARGS for an image over 2^27 pixels of field */
static lce_result lce__map_layout(const lce_image_map_t *m, lce__map_layout_t *L)
{
    double x0, x1, y0, y1, vmin, vmax, xs, ys, vs;
    int s, ts, pad, tl, lh, PW, PH, left, top, bottom, right0, bw, cbh, colw, ybw = 0, vbw = 0;
    int abox = 0, aw = 0, sq = 0, W, H, i, j, nxl, hasarrow;
    long k, k0, k1;
    char lab[64];
    s = m->scale;
    if (s == 0) { s = (int)floor(600.0 / (m->nx > m->ny ? m->nx : m->ny) + 0.5); if (s < 1) s = 1; }
    if ((double)m->nx * s * (double)m->ny * s > (double)(1 << 27)) return LCE_ERR_ARGS;
    PW = m->nx * s; PH = m->ny * s;
    x0 = m->x0; x1 = m->x1; y0 = m->y0; y1 = m->y1;
    if (!(x1 != x0) || !lce__finite(x1 - x0)) { x0 = 0; x1 = m->nx; }
    if (!(y1 != y0) || !lce__finite(y1 - y0)) { y0 = 0; y1 = m->ny; }
    vmin = m->vmin; vmax = m->vmax;
    if (!(vmax > vmin) || !lce__finite(vmax - vmin)) {
        vmin = HUGE_VAL; vmax = -HUGE_VAL;
        for (i = 0; i < m->nx * m->ny; i++)
            if (lce__finite(m->v[i])) { vmin = m->v[i] < vmin ? m->v[i] : vmin; vmax = m->v[i] > vmax ? m->v[i] : vmax; }
        if (!lce__finite(vmin)) { vmin = 0; vmax = 1; }
        if (!(vmax > vmin)) { double d = vmin != 0 ? 0.05 * fabs(vmin) : 0.5; vmin -= d; vmax += d; }
    }
    hasarrow = (m->arrow[0] != 0 || m->arrow[1] != 0) && lce__finite(m->arrow[0]) && lce__finite(m->arrow[1]);
    /* layout (pixels): text scale, margins from the widest labels */
    ts = (PW > PH ? PW : PH) >= 400 ? 2 : 1;
    pad = 8 * ts; tl = 4 * ts; lh = 9 * ts;
    xs = lce__nice_ticks(fmin(x0, x1), fmax(x0, x1), PW >= 300 ? 6 : 4);
    ys = lce__nice_ticks(fmin(y0, y1), fmax(y0, y1), PH >= 300 ? 6 : 4);
    for (j = 0; j < 8; j++) { /* coarser x ticks until the widest label fits between two */
        int wmax = 0;
        lce__tick_range(fmin(x0, x1), fmax(x0, x1), xs, &k0, &k1);
        for (k = k0; k <= k1; k++) { lce__tick_label(lab, k * xs, xs); i = lce__text_w(lab, ts); wmax = i > wmax ? i : wmax; }
        if (xs / fabs(x1 - x0) * PW >= wmax + 12 * ts || k1 <= k0 + 1) break;
        xs = lce__nice_up(xs);
    }
    while (ys / fabs(y1 - y0) * PH < 2.5 * lh && floor(fmax(y0, y1) / ys) - ceil(fmin(y0, y1) / ys) > 1)
        ys = lce__nice_up(ys);
    lce__tick_range(fmin(y0, y1), fmax(y0, y1), ys, &k0, &k1);
    for (k = k0; k <= k1; k++) { lce__tick_label(lab, k * ys, ys); i = lce__text_w(lab, ts); ybw = i > ybw ? i : ybw; }
    lce__tick_range(fmin(x0, x1), fmax(x0, x1), xs, &k0, &k1);
    lce__tick_label(lab, (x1 > x0 ? k1 : k0) * xs, xs);
    nxl = lce__text_w(lab, ts) / 2; /* the last x label may reach past the plot's right edge */
    left = pad + (m->ylabel ? lh + pad : 0) + ybw + 2 * ts + tl;
    top = pad + (m->title ? lh + pad : 0) + 4 * ts;
    bottom = tl + 2 * ts + lh + (m->xlabel ? pad + lh : 0) + pad;
    right0 = left + PW + (nxl + 2 * ts > 6 * ts + 6 ? nxl + 2 * ts : 6 * ts + 6); /* colour bar's left */
    bw = 10 * ts + 4;
    if (hasarrow) { /* the arrow's square: about a third of the plot's height, label line below */
        sq = (int)(0.35 * PH);
        sq = sq > 64 * ts ? 64 * ts : sq < 28 * ts ? 28 * ts : sq;
        abox = sq + (m->arrow_label ? lh + pad / 2 : 0);
    }
    cbh = hasarrow ? PH - abox - 2 * pad : PH;
    if (cbh < 6 * lh) cbh = 6 * lh;
    i = cbh / (4 * lh); /* colour-bar ticks at least 4 text lines apart */
    vs = lce__nice_ticks(vmin, vmax, i < 2 ? 2 : i > 6 ? 6 : i);
    lce__tick_range(vmin, vmax, vs, &k0, &k1);
    for (k = k0; k <= k1; k++) { lce__tick_label(lab, k * vs, vs); i = lce__text_w(lab, ts); vbw = i > vbw ? i : vbw; }
    colw = bw + tl + 2 * ts + vbw + (m->vlabel ? pad + lh : 0);
    if (hasarrow) {
        aw = lce__text_w(m->arrow_label, ts) + 2 * pad;
        aw = aw > colw ? aw : colw;
        aw = aw > sq ? aw : sq;
    }
    W = right0 + (colw > aw ? colw : aw) + pad;
    H = top + (PH > cbh + (hasarrow ? abox + 2 * pad : 0) ? PH : cbh + (hasarrow ? abox + 2 * pad : 0)) + bottom;
    if (m->title && lce__text_w(m->title, ts) + 2 * pad > W) W = lce__text_w(m->title, ts) + 2 * pad;
    L->x0 = x0; L->x1 = x1; L->y0 = y0; L->y1 = y1; L->vmin = vmin; L->vmax = vmax;
    L->xs = xs; L->ys = ys; L->vs = vs;
    L->s = s; L->ts = ts; L->pad = pad; L->tl = tl; L->lh = lh;
    L->PW = PW; L->PH = PH; L->left = left; L->top = top;
    L->right0 = right0; L->bw = bw; L->cbh = cbh; L->vbw = vbw;
    L->abox = abox; L->aw = aw; L->sq = sq; L->hasarrow = hasarrow;
    L->W = W; L->H = H;
    return LCE_OK;
}

/* the field's frame, the x and y ticks with their numbers (outside the data), title, axis labels */
static void lce__map_draw_axes(lce__img_t *im, const lce_image_map_t *m, const lce__map_layout_t *L)
{
    const int black = LCE__INK_BLACK;
    const double x0 = L->x0, x1 = L->x1, y0 = L->y0, y1 = L->y1, xs = L->xs, ys = L->ys;
    const int ts = L->ts, pad = L->pad, tl = L->tl, lh = L->lh, PW = L->PW, PH = L->PH;
    const int left = L->left, top = L->top, W = L->W;
    int th = ts > 1 ? 2 : 1;
    long k, k0, k1;
    char lab[64];
    lce__img_rect(im, left - th, top - th, PW + 2 * th, th, black);
    lce__img_rect(im, left - th, top + PH, PW + 2 * th, th, black);
    lce__img_rect(im, left - th, top, th, PH, black);
    lce__img_rect(im, left + PW, top, th, PH, black);
    lce__tick_range(fmin(x0, x1), fmax(x0, x1), xs, &k0, &k1);
    for (k = k0; k <= k1; k++) {
        int px = left + (int)floor((k * xs - x0) / (x1 - x0) * PW + 0.5);
        if (px > left + PW - 1) px = left + PW - 1;
        lce__img_rect(im, px - th / 2, top + PH, th, tl + th, black);
        lce__tick_label(lab, k * xs, xs);
        lce__img_text(im, px - lce__text_w(lab, ts) / 2, top + PH + th + tl + 2 * ts, lab, ts, 0, black);
    }
    lce__tick_range(fmin(y0, y1), fmax(y0, y1), ys, &k0, &k1);
    for (k = k0; k <= k1; k++) {
        int py = top + PH - (int)floor((k * ys - y0) / (y1 - y0) * PH + 0.5);
        if (py > top + PH - 1) py = top + PH - 1;
        lce__img_rect(im, left - th - tl, py - th / 2, tl + th, th, black);
        lce__tick_label(lab, k * ys, ys);
        lce__img_text(im, left - th - tl - 2 * ts - lce__text_w(lab, ts), py - 7 * ts / 2, lab, ts, 0, black);
    }
    if (m->title) { /* centred over the plot, kept inside the image */
        int tw = lce__text_w(m->title, ts), tx = left + PW / 2 - tw / 2;
        if (tx + tw > W - pad) tx = W - pad - tw;
        lce__img_text(im, tx < pad ? pad : tx, pad, m->title, ts, 0, black);
    }
    if (m->xlabel)
        lce__img_text(im, left + PW / 2 - lce__text_w(m->xlabel, ts) / 2, top + PH + th + tl + 2 * ts + lh + pad,
                      m->xlabel, ts, 0, black);
    if (m->ylabel)
        lce__img_text(im, pad, top + PH / 2 + lce__text_w(m->ylabel, ts) / 2, m->ylabel, ts, 1, black);
}

/* the colour bar (vmax at the top) with its ticks and label; the arrow's box under it */
static void lce__map_draw_bar(lce__img_t *im, const lce_image_map_t *m, const lce__map_layout_t *L)
{
    const int black = LCE__INK_BLACK, boxc = LCE__INK_BOX;
    const double x0 = L->x0, x1 = L->x1, y0 = L->y0, y1 = L->y1, vmin = L->vmin, vmax = L->vmax, vs = L->vs;
    const int ts = L->ts, pad = L->pad, tl = L->tl, PW = L->PW, PH = L->PH, top = L->top;
    const int right0 = L->right0, bw = L->bw, cbh = L->cbh, vbw = L->vbw, abox = L->abox, aw = L->aw, sq = L->sq;
    int th = ts > 1 ? 2 : 1, j;
    long k, k0, k1;
    char lab[64];
    /* colour bar: vmax at the top */
    for (j = 0; j < cbh; j++)
        lce__img_rect(im, right0, top + j, bw, 1,
                      (int)floor((LCE__MAP_LEVELS - 1) * (1.0 - (double)j / (cbh > 1 ? cbh - 1 : 1)) + 0.5));
    lce__img_rect(im, right0 - th, top - th, bw + 2 * th, th, black);
    lce__img_rect(im, right0 - th, top + cbh, bw + 2 * th, th, black);
    lce__img_rect(im, right0 - th, top, th, cbh, black);
    lce__img_rect(im, right0 + bw, top, th, cbh, black);
    lce__tick_range(vmin, vmax, vs, &k0, &k1);
    for (k = k0; k <= k1; k++) {
        int py = top + cbh - 1 - (int)floor((k * vs - vmin) / (vmax - vmin) * (cbh - 1) + 0.5);
        lce__img_rect(im, right0 + bw + th, py - th / 2, tl, th, black);
        lce__tick_label(lab, k * vs, vs);
        lce__img_text(im, right0 + bw + th + tl + 2 * ts, py - 7 * ts / 2, lab, ts, 0, black);
    }
    if (m->vlabel)
        lce__img_text(im, right0 + bw + th + tl + 2 * ts + vbw + pad, top + cbh / 2 + lce__text_w(m->vlabel, ts) / 2,
                      m->vlabel, ts, 1, black);
    if (L->hasarrow) { /* a box under the colour bar; the direction mapped through the axes' scales */
        int bx = right0, by = top + cbh + 2 * pad, half = aw / 2;
        double du = m->arrow[0] * PW / (x1 - x0), dv = -m->arrow[1] * PH / (y1 - y0), nd = sqrt(du * du + dv * dv);
        double cx = bx + half, cy = by + 0.5 * sq, La = 0.5 * sq - 5 * ts, hx, hy;
        int at = ts + 1;
        lce__img_rect(im, bx, by, aw, 1, boxc); lce__img_rect(im, bx, by + abox - 1, aw, 1, boxc);
        lce__img_rect(im, bx, by, 1, abox, boxc); lce__img_rect(im, bx + aw - 1, by, 1, abox, boxc);
        if (nd > 0 && lce__finite(nd)) {
            du /= nd; dv /= nd;
            lce__img_line(im, cx - La * du, cy - La * dv, cx + La * du, cy + La * dv, at, black);
            hx = cx + La * du; hy = cy + La * dv;
            /* head: two strokes at +-150 degrees from the direction */
            lce__img_line(im, hx, hy, hx + 0.35 * La * (-0.866 * du - 0.5 * dv), hy + 0.35 * La * (-0.866 * dv + 0.5 * du), at, black);
            lce__img_line(im, hx, hy, hx + 0.35 * La * (-0.866 * du + 0.5 * dv), hy + 0.35 * La * (-0.866 * dv - 0.5 * du), at, black);
        }
        if (m->arrow_label)
            lce__img_text(im, bx + half - lce__text_w(m->arrow_label, ts) / 2, by + sq, m->arrow_label, ts, 0, black);
    }
}

LCEDEF lce_result lce_png_write_map(const char *path, const lce_image_map_t *m)
{
    unsigned char pal[3 * LCE__INK_COUNT];
    lce__img_t im;
    lce__map_layout_t L;
    int s, PW, PH, W, i, j;
    size_t npx;
    lce_result r;
    if (!m || !m->v || m->nx <= 0 || m->ny <= 0 || m->scale < 0) return LCE_ERR_ARGS;
    r = lce__map_layout(m, &L);
    if (r != LCE_OK) return r;
    s = L.s; PW = L.PW; PH = L.PH; W = L.W;
    npx = (size_t)L.W * (size_t)L.H;
    im.w = L.W; im.h = L.H;
    im.p = (unsigned char *)LCE_MALLOC(npx);
    if (!im.p) return LCE_ERR_NOMEM;
    memset(im.p, LCE__INK_WHITE, npx);
    for (i = 0; i < LCE__MAP_LEVELS; i++) lce_colormap((double)i / (LCE__MAP_LEVELS - 1), pal + 3 * i);
    memset(pal + 3 * LCE__INK_WHITE, 255, 3); memset(pal + 3 * LCE__INK_BLACK, 0, 3);
    memset(pal + 3 * LCE__INK_NAN, 210, 3); memset(pal + 3 * LCE__INK_BOX, 120, 3);
    /* the field, y up */
    for (j = 0; j < PH; j++) {
        const double *row = m->v + (size_t)(m->ny - 1 - j / s) * m->nx;
        unsigned char *o = im.p + (size_t)(L.top + j) * W + L.left;
        for (i = 0; i < PW; i++) o[i] = (unsigned char)lce__map_level(row[i / s], L.vmin, L.vmax);
    }
    lce__map_draw_axes(&im, m, &L);
    lce__map_draw_bar(&im, m, &L);
    r = lce__png_write(path, L.W, L.H, im.p, 1, pal, LCE__INK_COUNT);
    LCE_FREE(im.p);
    return r;
}

LCEDEF lce_result lce_png_write_field(const char *path, int w, int h, const double *v, double vmin,
                                      double vmax, int scale)
{
    lce_image_map_t m;
    double *flip;
    lce_result r;
    int j;
    if (w <= 0 || h <= 0 || !v) return LCE_ERR_ARGS;
    flip = (double *)LCE_MALLOC(sizeof(double) * (size_t)w * (size_t)h);
    if (!flip) return LCE_ERR_NOMEM;
    for (j = 0; j < h; j++) memcpy(flip + (size_t)j * w, v + (size_t)(h - 1 - j) * w, sizeof(double) * (size_t)w);
    memset(&m, 0, sizeof m);
    m.v = flip; m.nx = w; m.ny = h; m.vmin = vmin; m.vmax = vmax; m.scale = scale < 1 ? 1 : scale;
    r = lce_png_write_map(path, &m);
    LCE_FREE(flip);
    return r;
}

/* ---- SVG ---- */
static void lce__svg_text(FILE *fp, const char *s)
{
    for (; s && *s; s++) {
        if (*s == '<') fputs("&lt;", fp);
        else if (*s == '>') fputs("&gt;", fp);
        else if (*s == '&') fputs("&amp;", fp);
        else if (*s == '"') fputs("&quot;", fp);
        else fputc(*s, fp);
    }
}

typedef struct lce__svg_frame { double x0, x1, y0, y1, sx, sy; int L, T, W, H, R, B; } lce__svg_frame_t;
#define LCE__SVG_PX(f, x) ((f)->L + ((x) - (f)->x0) * (f)->sx)
#define LCE__SVG_PY(f, y) ((f)->H - (f)->B - ((y) - (f)->y0) * (f)->sy)

static void lce__svg_frame_set(lce__svg_frame_t *f)
{
    f->sx = (f->W - f->L - f->R) / (f->x1 - f->x0);
    f->sy = (f->H - f->T - f->B) / (f->y1 - f->y0);
}

/* how many curve points or line samples (every <= 2 px) fall in the box [bx0,bx1] x [by0,by1] */
static long lce__svg_hits(const lce_svg_plot_t *pl, const lce__svg_frame_t *f, double bx0, double by0,
                          double bx1, double by1)
{
    long hits = 0;
    int s, i;
    for (s = 0; s < pl->nseries; s++) {
        const lce_svg_series_t *se = &pl->series[s];
        double px = 0, py = 0;
        int have = 0;
        for (i = 0; i < se->n; i++) {
            double qx, qy;
            if (!lce__finite(se->x[i]) || !lce__finite(se->y[i])) { have = 0; continue; }
            qx = LCE__SVG_PX(f, se->x[i]); qy = LCE__SVG_PY(f, se->y[i]);
            if (qx >= bx0 - 4 && qx <= bx1 + 4 && qy >= by0 - 4 && qy <= by1 + 4) hits++;
            if (have && se->style != 1) {
                double len = sqrt((qx - px) * (qx - px) + (qy - py) * (qy - py));
                int k, ns = len > 2 ? (int)ceil(len / 2) : 1;
                if (ns > 4000) ns = 4000;
                if (!(fmax(px, qx) < bx0 - 2 || fmin(px, qx) > bx1 + 2 || fmax(py, qy) < by0 - 2 || fmin(py, qy) > by1 + 2))
                    for (k = 1; k < ns; k++) {
                        double t = (double)k / ns, x = px + t * (qx - px), y = py + t * (qy - py);
                        if (x >= bx0 - 2 && x <= bx1 + 2 && y >= by0 - 2 && y <= by1 + 2) hits++;
                    }
            }
            px = qx; py = qy; have = 1;
        }
    }
    return hits;
}

static const char *const lce__svg_pal[] = {"#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b", "#17becf", "#7f7f7f"};

/* 1 if band i repeats the (label, colour) of an earlier labelled band (which then holds its key) */
static int lce__svg_band_dup(const lce_svg_plot_t *pl, int i)
{
    const lce_svg_band_t *b = &pl->bands[i];
    int j, dup = 0;
    for (j = 0; j < i && !dup; j++)
        dup = pl->bands[j].label && !strcmp(pl->bands[j].label, b->label) &&
              !strcmp(pl->bands[j].color ? pl->bands[j].color : "", b->color ? b->color : "");
    return dup;
}

/* legend entries (labelled series, then each distinct (label, colour) of the bands) and the
   legend's box lw x lhh at (lx, ly): the first free inside corner, else outside on the right
   (widening the right margin of f). Returns the number of entries, 0 = no legend */
static int lce__svg_legend_place(const lce_svg_plot_t *pl, lce__svg_frame_t *f, double *lx, double *ly,
                                 int *lw, int *lhh)
{
    int s, i, nent = 0, maxc = 0, outside = 0;
    for (s = 0; s < pl->nseries; s++)
        if (pl->series[s].label) { nent++; i = (int)strlen(pl->series[s].label); maxc = i > maxc ? i : maxc; }
    for (i = 0; i < pl->nbands; i++) {
        int j;
        if (!pl->bands[i].label || lce__svg_band_dup(pl, i)) continue;
        nent++; j = (int)strlen(pl->bands[i].label); maxc = j > maxc ? j : maxc;
    }
    if (pl->legend < 0) nent = 0;
    if (nent) {
        *lw = 40 + 7 * maxc; *lhh = 10 + 16 * nent;
        outside = pl->legend == 1;
        if (!outside) { /* first free inside corner, else outside */
            int c, found = 0;
            for (c = 0; c < 4 && !found; c++) {
                double bx = (c == 0 || c == 2) ? f->W - f->R - 8 - *lw : f->L + 8;
                double by = c < 2 ? f->T + 8 : f->H - f->B - 8 - *lhh;
                if (lce__svg_hits(pl, f, bx, by, bx + *lw, by + *lhh) == 0) { found = 1; *lx = bx; *ly = by; }
            }
            outside = !found;
        }
        if (outside) {
            f->R = 20 + *lw + 12;
            if (f->W - f->L - f->R < 120) f->W = f->L + f->R + 120;
            lce__svg_frame_set(f);
            *lx = f->W - f->R + 12; *ly = f->T;
        }
    }
    return nent;
}

/* the legend box, keys in each entry's own style */
static void lce__svg_legend_draw(FILE *fp, const lce_svg_plot_t *pl, double lx, double ly, int lw, int lhh)
{
    int s, i, row = 0;
    fprintf(fp, "<rect x=\"%.1f\" y=\"%.1f\" width=\"%d\" height=\"%d\" fill=\"white\" fill-opacity=\"0.9\" stroke=\"#999\"/>\n", lx, ly, lw, lhh);
    for (s = 0; s < pl->nseries; s++) {
        const lce_svg_series_t *se = &pl->series[s];
        const char *col = se->color ? se->color : lce__svg_pal[s % 8];
        double ty = ly + 5 + 16 * row + 12;
        if (!se->label) continue;
        if (se->style != 1)
            fprintf(fp, "<line x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\" stroke=\"%s\" stroke-width=\"1.8\"/>", lx + 8, ty - 4, lx + 30, ty - 4, col);
        if (se->style >= 1)
            fprintf(fp, "<circle cx=\"%.1f\" cy=\"%.1f\" r=\"2.5\" fill=\"%s\"/>", lx + 19, ty - 4, col);
        fprintf(fp, "<text x=\"%.1f\" y=\"%.1f\">", lx + 36, ty);
        lce__svg_text(fp, se->label);
        fprintf(fp, "</text>\n");
        row++;
    }
    for (i = 0; i < pl->nbands; i++) {
        const lce_svg_band_t *b = &pl->bands[i];
        double ty = ly + 5 + 16 * row + 12;
        if (!b->label || lce__svg_band_dup(pl, i)) continue;
        fprintf(fp, "<rect x=\"%.1f\" y=\"%.1f\" width=\"22\" height=\"10\" fill=\"%s\" fill-opacity=\"0.25\" stroke=\"#999\"/>",
                lx + 8, ty - 9, b->color ? b->color : "#cccccc");
        fprintf(fp, "<text x=\"%.1f\" y=\"%.1f\">", lx + 36, ty);
        lce__svg_text(fp, b->label);
        fprintf(fp, "</text>\n");
        row++;
    }
}

LCEDEF lce_result lce_svg_plot_write(const char *path, const lce_svg_plot_t *pl)
{
    lce__svg_frame_t fr, *f = &fr;
    double x0 = HUGE_VAL, x1 = -HUGE_VAL, y0 = HUGE_VAL, y1 = -HUGE_VAL, dx, dy, lx = 0, ly = 0;
    int s, i, nent, lw = 0, lhh = 0;
    long k, k0, k1;
    lce__file_t file;
    FILE *fp;
    lce_result r;
    if (!pl || pl->nseries < 0 || pl->nbands < 0 || (pl->nseries && !pl->series) || (pl->nbands && !pl->bands))
        return LCE_ERR_ARGS;
    for (s = 0; s < pl->nseries; s++) {
        if (pl->series[s].n > 0 && (!pl->series[s].x || !pl->series[s].y)) return LCE_ERR_ARGS;
        for (i = 0; i < pl->series[s].n; i++) {
            double x = pl->series[s].x[i], y = pl->series[s].y[i];
            if (!lce__finite(x) || !lce__finite(y)) continue;
            x0 = x < x0 ? x : x0; x1 = x > x1 ? x : x1;
            y0 = y < y0 ? y : y0; y1 = y > y1 ? y : y1;
        }
    }
    if (!(x1 >= x0)) { x0 = 0; x1 = 1; }
    if (!(y1 >= y0)) { y0 = 0; y1 = 1; }
    if (pl->y_zero_line) { y0 = y0 > 0 ? 0 : y0; y1 = y1 < 0 ? 0 : y1; }
    if (x1 == x0) { x0 -= 0.5; x1 += 0.5; }
    if (y1 == y0) { double d = fabs(y0) > 0 ? 0.1 * fabs(y0) : 0.5; y0 -= d; y1 += d; }
    dx = lce__nice_ticks(x0, x1, 6); dy = lce__nice_ticks(y0, y1, 6);
    { double mg = 0.04 * (y1 - y0); y0 -= mg; y1 += mg; }
    f->x0 = x0; f->x1 = x1; f->y0 = y0; f->y1 = y1;
    f->W = pl->width > 0 ? pl->width : 640; f->H = pl->height > 0 ? pl->height : 420;
    f->L = 78; f->R = 20; f->T = 36; f->B = 54;
    lce__svg_frame_set(f);
    nent = lce__svg_legend_place(pl, f, &lx, &ly, &lw, &lhh);
    r = lce__file_begin(&file, path, "w");
    if (r != LCE_OK) return r;
    fp = file.fp;
    fprintf(fp, "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"%d\" height=\"%d\" font-family=\"sans-serif\" font-size=\"12\">\n", f->W, f->H);
    fprintf(fp, "<rect width=\"100%%\" height=\"100%%\" fill=\"white\"/>\n");
    for (i = 0; i < pl->nbands; i++) {
        double a = pl->bands[i].x0 < x0 ? x0 : pl->bands[i].x0, b = pl->bands[i].x1 > x1 ? x1 : pl->bands[i].x1;
        if (!(b > a)) continue;
        fprintf(fp, "<rect x=\"%.2f\" y=\"%d\" width=\"%.2f\" height=\"%d\" fill=\"%s\" fill-opacity=\"0.25\"/>\n",
                LCE__SVG_PX(f, a), f->T, (b - a) * f->sx, f->H - f->T - f->B, pl->bands[i].color ? pl->bands[i].color : "#cccccc");
    }
    fprintf(fp, "<rect x=\"%d\" y=\"%d\" width=\"%d\" height=\"%d\" fill=\"none\" stroke=\"black\"/>\n", f->L, f->T, f->W - f->L - f->R, f->H - f->T - f->B);
    lce__tick_range(x0, x1, dx, &k0, &k1);
    for (k = k0; k <= k1; k++) {
        char lab[64];
        lce__tick_label(lab, k * dx, dx);
        fprintf(fp, "<line x1=\"%.2f\" y1=\"%d\" x2=\"%.2f\" y2=\"%d\" stroke=\"black\"/>", LCE__SVG_PX(f, k * dx), f->H - f->B, LCE__SVG_PX(f, k * dx), f->H - f->B + 5);
        fprintf(fp, "<text x=\"%.2f\" y=\"%d\" text-anchor=\"middle\">%s</text>\n", LCE__SVG_PX(f, k * dx), f->H - f->B + 18, lab);
    }
    lce__tick_range(y0, y1, dy, &k0, &k1);
    for (k = k0; k <= k1; k++) {
        char lab[64];
        lce__tick_label(lab, k * dy, dy);
        fprintf(fp, "<line x1=\"%d\" y1=\"%.2f\" x2=\"%d\" y2=\"%.2f\" stroke=\"black\"/>", f->L - 5, LCE__SVG_PY(f, k * dy), f->L, LCE__SVG_PY(f, k * dy));
        fprintf(fp, "<text x=\"%d\" y=\"%.2f\" text-anchor=\"end\">%s</text>\n", f->L - 8, LCE__SVG_PY(f, k * dy) + 4, lab);
    }
    if (pl->y_zero_line && y0 < 0 && y1 > 0)
        fprintf(fp, "<line x1=\"%d\" y1=\"%.2f\" x2=\"%d\" y2=\"%.2f\" stroke=\"#888\" stroke-dasharray=\"4,3\"/>\n", f->L, LCE__SVG_PY(f, 0.0), f->W - f->R, LCE__SVG_PY(f, 0.0));
    for (s = 0; s < pl->nseries; s++) {
        const lce_svg_series_t *se = &pl->series[s];
        const char *col = se->color ? se->color : lce__svg_pal[s % 8];
        int pen = 0;
        if (se->style != 1) {
            fprintf(fp, "<path fill=\"none\" stroke=\"%s\" stroke-width=\"1.8\" d=\"", col);
            for (i = 0; i < se->n; i++) {
                if (!lce__finite(se->x[i]) || !lce__finite(se->y[i])) { pen = 0; continue; }
                fprintf(fp, "%c%.2f %.2f ", pen ? 'L' : 'M', LCE__SVG_PX(f, se->x[i]), LCE__SVG_PY(f, se->y[i]));
                pen = 1;
            }
            fprintf(fp, "\"/>\n");
        }
        if (se->style >= 1)
            for (i = 0; i < se->n; i++)
                if (lce__finite(se->x[i]) && lce__finite(se->y[i]))
                    fprintf(fp, "<circle cx=\"%.2f\" cy=\"%.2f\" r=\"2.5\" fill=\"%s\"/>\n", LCE__SVG_PX(f, se->x[i]), LCE__SVG_PY(f, se->y[i]), col);
    }
    if (nent) lce__svg_legend_draw(fp, pl, lx, ly, lw, lhh);
    if (pl->title) { fprintf(fp, "<text x=\"%d\" y=\"22\" text-anchor=\"middle\" font-size=\"14\">", f->W / 2); lce__svg_text(fp, pl->title); fprintf(fp, "</text>\n"); }
    if (pl->xlabel) { fprintf(fp, "<text x=\"%d\" y=\"%d\" text-anchor=\"middle\">", f->L + (f->W - f->L - f->R) / 2, f->H - 14); lce__svg_text(fp, pl->xlabel); fprintf(fp, "</text>\n"); }
    if (pl->ylabel) { fprintf(fp, "<text transform=\"translate(18,%d) rotate(-90)\" text-anchor=\"middle\">", f->T + (f->H - f->T - f->B) / 2); lce__svg_text(fp, pl->ylabel); fprintf(fp, "</text>\n"); }
    fprintf(fp, "</svg>\n");
    return lce__file_commit(&file);
}
#undef LCE__SVG_PX
#undef LCE__SVG_PY

#endif /* LCE__IMPLEMENTATION_DONE */
#endif /* LCE_IMPLEMENTATION */

/*
------------------------------------------------------------------------------
This software is available under 2 licenses -- choose whichever you prefer.
------------------------------------------------------------------------------
ALTERNATIVE A - MIT License
Copyright (c) 2026 the lce.h authors
Permission is hereby granted, free of charge, to any person obtaining a copy of
this software and associated documentation files (the "Software"), to deal in
the Software without restriction, including without limitation the rights to
use, copy, modify, merge, publish, distribute, sublicense, and/or sell copies
of the Software, and to permit persons to whom the Software is furnished to do
so, subject to the following conditions:
The above copyright notice and this permission notice shall be included in all
copies or substantial portions of the Software.
THE SOFTWARE IS PROVIDED "AS IS", WITHOUT WARRANTY OF ANY KIND, EXPRESS OR
IMPLIED, INCLUDING BUT NOT LIMITED TO THE WARRANTIES OF MERCHANTABILITY,
FITNESS FOR A PARTICULAR PURPOSE AND NONINFRINGEMENT. IN NO EVENT SHALL THE
AUTHORS OR COPYRIGHT HOLDERS BE LIABLE FOR ANY CLAIM, DAMAGES OR OTHER
LIABILITY, WHETHER IN AN ACTION OF CONTRACT, TORT OR OTHERWISE, ARISING FROM,
OUT OF OR IN CONNECTION WITH THE SOFTWARE OR THE USE OR OTHER DEALINGS IN THE
SOFTWARE.
------------------------------------------------------------------------------
ALTERNATIVE B - Public Domain (www.unlicense.org)
This is free and unencumbered software released into the public domain.
Anyone is free to copy, modify, publish, use, compile, sell, or distribute this
software, either in source code form or as a compiled binary, for any purpose,
commercial or non-commercial, and by any means.
In jurisdictions that recognize copyright laws, the author or authors of this
software dedicate any and all copyright interest in the software to the public
domain. We make this dedication for the benefit of the public at large and to
the detriment of our heirs and successors. We intend this dedication to be an
overt act of relinquishment in perpetuity of all present and future rights to
this software under copyright law.
THE SOFTWARE IS PROVIDED "AS IS", WITHOUT WARRANTY OF ANY KIND, EXPRESS OR
IMPLIED, INCLUDING BUT NOT LIMITED TO THE WARRANTIES OF MERCHANTABILITY,
FITNESS FOR A PARTICULAR PURPOSE AND NONINFRINGEMENT. IN NO EVENT SHALL THE
AUTHORS BE LIABLE FOR ANY CLAIM, DAMAGES OR OTHER LIABILITY, WHETHER IN AN
ACTION OF CONTRACT, TORT OR OTHERWISE, ARISING FROM, OUT OF OR IN CONNECTION
WITH THE SOFTWARE OR THE USE OR OTHER DEALINGS IN THE SOFTWARE.
------------------------------------------------------------------------------
*/
