/*
 * Copyright 2026 The mctraj_planner authors.
 * SPDX-License-Identifier: Apache-2.0
 *
 * libmctraj_pardiso: the pardiso-project API (PARDISO >= 4, as Ipopt's
 * PardisoSolverInterface loads it through its option `pardisolib`) on top of
 * MKL PARDISO from the pinned `mkl` wheel. Ipopt 3.14 loads this library at
 * run time with `linear_solver pardiso` and `pardisolib <path of this file>`;
 * nothing of Ipopt is rebuilt. mctraj_planner/core/linsolve/__init__.py
 * builds the options, selects it and falls back to MUMPS.
 *
 * The two APIs have the same phases (11 analysis, 22 numerical factorization,
 * 33 solve, -1 release), the same 64-pointer handle and the same CSR input
 * (upper triangle, one-based, as Ipopt's TripletToCSRConverter writes it), but
 * different signatures (MKL has no DPARM and no error argument in
 * pardisoinit) and partly different IPARM meanings. Every call therefore
 * builds MKL's iparm from the caller's pardiso-project IPARM:
 *
 *   IPARM  pardiso-project (what Ipopt sets)      MKL iparm here
 *   [1]    ordering 0 AMD, 2 METIS, 3 par. METIS  same; other values -> 2
 *   [2]    number of processors                   reserved: 0 (MKL runs one
 *                                                 thread, see open_mkl)
 *   [5]    write the solution into b              same
 *   [7]    max. iterative refinement steps        same (0: two steps after
 *                                                 perturbed pivots)
 *   [9]    pivot perturbation 10^-IPARM[9] (12)   same
 *   [10]   scaling (Ipopt: 2)                     [10] = [12] = 1 (MKL's weighted
 *   [12]   matching, 0 off (what Ipopt sends:     matching and scaling) unless
 *          pardiso_matching_strategy's index:     [12] is 0: then both 0 (MKL's
 *          complete 0, complete+2x2 1, the        default for symmetric
 *          default, constraints 2)                indefinite matrices)
 *   [20]   pivoting 0 1x1, else 1x1+2x2 (Ipopt 3) 0 -> 0, else 1 (Bunch-
 *                                                 Kaufman 1x1 and 2x2)
 *   [23]   parallel factorization (Ipopt: 1)      0 (classic, one thread)
 *   [24]   parallel solve (Ipopt: 1)              0
 *   [28]   32/64-bit factorization                [27] precision: same value
 *   [29]   Ipopt interface size (80)              output only in MKL: 0
 *   [31]   iterative (multi-recursive) solver     not in MKL: refused
 *   [34]   -                                      0: one-based indices
 *
 * and copies MKL's outputs of the phase back to the same places: [6]
 * refinement steps performed, [13] perturbed pivots, [14]-[17] memory and
 * factor size, [21]/[22] the numbers of positive/negative eigenvalues (the
 * inertia Ipopt checks). Error codes agree where Ipopt reads them (-4 zero
 * pivot and -7 singular diagonal mean "singular" to Ipopt; others are fatal).
 *
 * Two choices differ from what Ipopt asks of pardiso-project's library, both
 * measured on the planner's KKT matrices (acrobot 5.3k rows, arm 7.9k):
 *
 * - Ipopt 3.14 writes the index of its pardiso_matching_strategy into
 *   IPARM[12] (complete 0, complete+2x2 1, constraints 2), not the IPAR(13)
 *   value its documentation names (1, 2, 3); in pardiso-project's own
 *   meaning 0 is "no matching". That is what this library does with it: 0
 *   (`pardiso_matching_strategy complete`) factors without MKL's weighted
 *   matching and scaling, each numerical factorization 1.3 to 1.6 times
 *   faster; anything else (Ipopt's default) with them (MKL has one symmetric
 *   weighted matching). Without them MKL's inertia can be wrong (248
 *   negative eigenvalues reported for a KKT matrix of 244 variables and 236
 *   constraints, which has 244; test_linsolve), and Ipopt's path leaves
 *   MUMPS's further (the paper acrobot 101 iterations to another optimum,
 *   87 to MUMPS's with them; the shipped arm at rest no convergence);
 * - a factorization with perturbed pivots (MKL's static pivoting replaces
 *   pivots below 10^-IPARM[9] |A| instead of delaying them as MUMPS does) is
 *   reported as a zero pivot (-4), so Ipopt treats the matrix as singular and
 *   regularises it (delta_c, delta_w), as it does when MUMPS finds a singular
 *   matrix. Accepting it, Ipopt's default, gave steps with relative residuals
 *   up to 1e27 that refinement could not repair, and solves that did not
 *   converge in 300 iterations; redoing the analysis first
 *   (pardiso_repeated_perturbation_means_singular) ends the same way at the
 *   price of one more analysis per such matrix (with the matching, which the
 *   analysis computes from the values: the paper arm 23 iterations instead
 *   of 20, 2.7 times the CPU time). These zero pivots are where PARDISO's
 *   path leaves MUMPS's, which factors the same matrices with delayed
 *   pivots: on the paper arm 10 of them in the first two iterations, where
 *   Ipopt then takes delta_w = 1e-2 and, after three such iterations, keeps
 *   delta_c > 0 for the rest of the solve.
 *
 * MKL is opened with dlopen from this library's own folder (the venv's lib/,
 * where the mkl wheel installs libmkl_rt) and its symbols are looked up in
 * that handle only: this library exports `pardiso` and `pardisoinit` itself,
 * so a direct link would make its calls resolve to itself. If MKL cannot be
 * opened, pardisoinit reports error -10 ("no license", in pardiso-project's
 * codes) and Ipopt stops cleanly; the planner then falls back to MUMPS.
 *
 * Besides the API, the library counts what it did (calls, CPU seconds per phase,
 * the inertia of recent factorizations) for benchmarks and tests:
 * mctraj_pardiso_stats, mctraj_pardiso_inertia_log, mctraj_pardiso_reset.
 */

#define _GNU_SOURCE
#include <dlfcn.h>
#include <libgen.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

typedef void (*mkl_pardiso_fn)(
  void **pt, const int *maxfct, const int *mnum, const int *mtype, const int *phase,
  const int *n, const void *a, const int *ia, const int *ja, int *perm, const int *nrhs,
  int *iparm, const int *msglvl, void *b, void *x, int *error);
typedef void (*mkl_pardisoinit_fn)(void **pt, const int *mtype, int *iparm);
typedef int (*mkl_set_layer_fn)(int);
typedef void (*mkl_version_fn)(char *buffer, int length);

#define MKL_THREADING_SEQUENTIAL 1
#define MKL_INTERFACE_LP64 0
#define ERROR_NO_LIBRARY (-10)
#define ERROR_INPUT (-1)
#define ERROR_ZERO_PIVOT (-4)
#define INERTIA_LOG 4096

static void *mkl_handle = NULL;
static mkl_pardiso_fn mkl_pardiso = NULL;
static mkl_pardisoinit_fn mkl_pardisoinit = NULL;
static char mkl_error[512] = "";
static char mkl_version[256] = "";

/* Counters: see mctraj_pardiso_stats. */
static double stat_seconds[3];   /* analysis, factorization, solve */
static long stat_calls[3];
static long stat_perturbed;       /* factorizations with perturbed pivots (reported -4) */
static long stat_refinement;      /* refinement steps MKL performed in solves */
static long stat_errors;
static int last_error;
static int inertia_log[INERTIA_LOG][4];   /* n, positive, negative, perturbed */
static long inertia_count;

static double now(void)
{
  struct timespec t;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

/* Open libmkl_rt beside this library (or on the loader's path) once. */
static int open_mkl(void)
{
  if (mkl_pardiso != NULL) {
    return 1;
  }
  if (mkl_handle == NULL) {
    Dl_info info;
    char path[4096] = "";
    if (dladdr((void *)&open_mkl, &info) != 0 && info.dli_fname != NULL) {
      char own[4096];
      snprintf(own, sizeof(own), "%s", info.dli_fname);
      snprintf(path, sizeof(path), "%s/libmkl_rt.so.3", dirname(own));
      mkl_handle = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    }
    if (mkl_handle == NULL) {
      mkl_handle = dlopen("libmkl_rt.so.3", RTLD_NOW | RTLD_LOCAL);
    }
    if (mkl_handle == NULL) {
      const char *why = dlerror();
      snprintf(mkl_error, sizeof(mkl_error), "cannot open MKL (%s): %s", path,
               why ? why : "unknown error");
      return 0;
    }
  }
  mkl_set_layer_fn set_threading = (mkl_set_layer_fn)dlsym(mkl_handle,
                                                           "MKL_Set_Threading_Layer");
  mkl_set_layer_fn set_interface = (mkl_set_layer_fn)dlsym(mkl_handle,
                                                           "MKL_Set_Interface_Layer");
  mkl_version_fn version = (mkl_version_fn)dlsym(mkl_handle, "mkl_get_version_string");
  mkl_pardisoinit = (mkl_pardisoinit_fn)dlsym(mkl_handle, "pardisoinit");
  mkl_pardiso = (mkl_pardiso_fn)dlsym(mkl_handle, "pardiso");
  if (mkl_pardiso == NULL || mkl_pardisoinit == NULL || set_threading == NULL) {
    snprintf(mkl_error, sizeof(mkl_error), "MKL has no pardiso/pardisoinit/threading layer");
    mkl_pardiso = NULL;
    return 0;
  }
  /* One thread: the planner runs one solve per robot in parallel processes. */
  set_threading(MKL_THREADING_SEQUENTIAL);
  if (set_interface != NULL) {
    set_interface(MKL_INTERFACE_LP64);
  }
  if (version != NULL) {
    version(mkl_version, (int)sizeof(mkl_version) - 1);
    mkl_version[sizeof(mkl_version) - 1] = '\0';
  }
  return 1;
}

/* MKL's iparm for a call, from the caller's pardiso-project IPARM (table above). */
static void mkl_iparm_from(const int *ip, int *mk)
{
  memset(mk, 0, 64 * sizeof(int));
  mk[0] = 1;
  mk[1] = (ip[1] == 0 || ip[1] == 2 || ip[1] == 3) ? ip[1] : 2;
  mk[5] = ip[5] ? 1 : 0;
  mk[7] = ip[7];
  mk[9] = ip[9] > 0 ? ip[9] : 8;
  mk[10] = ip[12] != 0 ? 1 : 0;
  mk[12] = ip[12] != 0 ? 1 : 0;
  mk[17] = -1;   /* report the number of non-zeros in the factor */
  mk[20] = ip[20] ? 1 : 0;
  mk[27] = ip[28] ? 1 : 0;
}

/* Copy back the outputs of the phase just run (MKL leaves the others untouched in mk). */
static void copy_outputs(int phase, const int *mk, int *ip)
{
  static const int analysis[] = {14, 15, 16, 17};
  static const int factorization[] = {13, 17, 21, 22};
  static const int solve[] = {6};
  if (phase == 11 || phase == 12 || phase == 13) {
    for (size_t k = 0; k < sizeof(analysis) / sizeof(analysis[0]); ++k) {
      ip[analysis[k]] = mk[analysis[k]];
    }
  }
  if (phase == 22 || phase == 12 || phase == 13) {
    for (size_t k = 0; k < sizeof(factorization) / sizeof(factorization[0]); ++k) {
      ip[factorization[k]] = mk[factorization[k]];
    }
  }
  if (phase == 33 || phase == 23 || phase == 13) {
    ip[solve[0]] = mk[solve[0]];
  }
}

/* pardiso-project: pardisoinit(PT, MTYPE, SOLVER, IPARM, DPARM, ERROR). */
void pardisoinit(void *pt, const int *mtype, const int *solver, int *iparm, double *dparm,
                 int *error)
{
  (void)dparm;
  memset(pt, 0, 64 * sizeof(void *));
  if (!open_mkl()) {
    *error = ERROR_NO_LIBRARY;
    last_error = *error;
    ++stat_errors;
    return;
  }
  if (*solver != 0) {
    /* Only the direct solver: MKL has no multi-recursive iterative one. */
    *error = ERROR_INPUT;
    last_error = *error;
    ++stat_errors;
    return;
  }
  mkl_pardisoinit((void **)pt, mtype, iparm);
  *error = 0;
}

/* pardiso-project: pardiso(PT, MAXFCT, MNUM, MTYPE, PHASE, N, A, IA, JA, PERM, NRHS,
 * IPARM, MSGLVL, B, X, ERROR, DPARM). */
void pardiso(void **pt, const int *maxfct, const int *mnum, const int *mtype,
             const int *phase, const int *n, const double *a, const int *ia, const int *ja,
             int *perm, const int *nrhs, int *iparm, const int *msglvl, double *b, double *x,
             int *error, double *dparm)
{
  (void)dparm;
  int mk[64];
  if (!open_mkl()) {
    *error = ERROR_NO_LIBRARY;
    last_error = *error;
    ++stat_errors;
    return;
  }
  if (iparm[31] != 0) {
    *error = ERROR_INPUT;
    last_error = *error;
    ++stat_errors;
    return;
  }
  mkl_iparm_from(iparm, mk);
  double start = now();
  mkl_pardiso(pt, maxfct, mnum, mtype, phase, n, a, ia, ja, perm, nrhs, mk, msglvl, b, x,
              error);
  double seconds = now() - start;
  copy_outputs(*phase, mk, iparm);
  if ((*phase == 22 || *phase == 12 || *phase == 13) && *error == 0 && mk[13] != 0) {
    /* Perturbed pivots: report a zero pivot, so that Ipopt regularises (table above). */
    *error = ERROR_ZERO_PIVOT;
    ++stat_perturbed;
  }
  if (*error != 0) {
    last_error = *error;
    ++stat_errors;
  }
  int p = *phase;
  if (p == 11 || p == 12 || p == 13) {
    stat_seconds[0] += seconds;
    ++stat_calls[0];
  }
  if (p == 22 || p == 12 || p == 13) {
    stat_seconds[1] += seconds;
    ++stat_calls[1];
    if (*error == 0 || *error == ERROR_ZERO_PIVOT) {
      int *row = inertia_log[inertia_count % INERTIA_LOG];
      row[0] = *n;
      row[1] = mk[21];
      row[2] = mk[22];
      row[3] = mk[13];
      ++inertia_count;
    }
  }
  if (p == 33 || p == 23 || p == 13) {
    stat_seconds[2] += seconds;
    ++stat_calls[2];
    stat_refinement += mk[6];
  }
}

/* Ipopt checks for this symbol to know the library has the PARDISO >= 4 interface. */
void pardiso_ipopt_newinterface(void)
{
}

/*
 * Counters since load or the last mctraj_pardiso_reset, into out[0..len):
 * CPU seconds (this thread) in analysis, factorization, solve; calls of each; factorizations
 * with perturbed pivots; refinement steps; errors; last error code.
 * Returns the number of values written.
 */
int mctraj_pardiso_stats(double *out, int len)
{
  double values[] = {
    stat_seconds[0], stat_seconds[1], stat_seconds[2],
    (double)stat_calls[0], (double)stat_calls[1], (double)stat_calls[2],
    (double)stat_perturbed, (double)stat_refinement, (double)stat_errors, (double)last_error};
  int count = (int)(sizeof(values) / sizeof(values[0]));
  if (len < count) {
    count = len;
  }
  for (int k = 0; k < count; ++k) {
    out[k] = values[k];
  }
  return count;
}

/*
 * The last min(rows, 4096) factorizations, oldest first, as rows of
 * (dimension, positive eigenvalues, negative eigenvalues, perturbed pivots)
 * into out[4 * rows]. Returns the number of rows written.
 */
int mctraj_pardiso_inertia_log(int *out, int rows)
{
  long have = inertia_count < INERTIA_LOG ? inertia_count : INERTIA_LOG;
  if (rows > have) {
    rows = (int)have;
  }
  for (int r = 0; r < rows; ++r) {
    const int *row = inertia_log[(inertia_count - rows + r) % INERTIA_LOG];
    memcpy(out + 4 * r, row, 4 * sizeof(int));
  }
  return rows;
}

void mctraj_pardiso_reset(void)
{
  memset(stat_seconds, 0, sizeof(stat_seconds));
  memset(stat_calls, 0, sizeof(stat_calls));
  stat_perturbed = stat_refinement = stat_errors = 0;
  last_error = 0;
  inertia_count = 0;
}

/* MKL's version text, or why MKL could not be opened (empty before the first use). */
const char *mctraj_pardiso_backend(void)
{
  if (!open_mkl()) {
    return mkl_error;
  }
  return mkl_version;
}
