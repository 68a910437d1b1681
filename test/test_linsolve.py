# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
The run-time KKT solver (core/linsolve): MKL PARDISO behind the pardiso-project API.

What is checked: the library ``make setup`` builds loads and passes its
self-test; the inertia it reports for Ipopt's own KKT matrices (acrobot)
equals the inertia of their dense eigenvalues, and on the KKT matrices of a
quadratic program built from the acrobot's Hessian and Jacobian it equals what
MUMPS reports to Ipopt, trial factorization by trial factorization; the option
resolution (MUMPS by default, explicit, absent library); the fallback to MUMPS
when the library refuses at start or fails inside a solve.
"""

import ctypes
import logging
import re
import subprocess

import cyipopt
from mctraj_planner.core import kinematics
from mctraj_planner.core import linsolve
from mctraj_planner.core import mechanism
from mctraj_planner.core import nlp
from mctraj_planner.core import request
from mctraj_planner.core import suite
from mctraj_planner.core.request_limits import MAX_TIMEOUT
from mctraj_planner.core.solve import Planner
from mctraj_planner.core.types import PlanRequest
import numpy as np
import pytest
import scipy.sparse as sp

# A pardiso-project library that forwards to another one (REAL) but fails: FAIL_INIT makes
# pardisoinit report error -10 (pardiso-project's "no license"), FAIL_ABOVE makes every
# numerical factorization of a matrix larger than that fail with -2 ("not enough memory").
_FAULTY_C = r"""
#include <dlfcn.h>
typedef void (*init_fn)(void *, const int *, const int *, int *, double *, int *);
typedef void (*pardiso_fn)(void **, const int *, const int *, const int *, const int *,
                           const int *, const double *, const int *, const int *, int *,
                           const int *, int *, const int *, double *, double *, int *,
                           double *);
static void *real;
static void *sym(const char *name)
{
  if (!real) real = dlopen(REAL, RTLD_NOW | RTLD_LOCAL);
  return real ? dlsym(real, name) : 0;
}
void pardisoinit(void *pt, const int *mtype, const int *solver, int *iparm, double *dparm,
                 int *error)
{
  if (FAIL_INIT) { *error = -10; return; }
  ((init_fn)sym("pardisoinit"))(pt, mtype, solver, iparm, dparm, error);
}
void pardiso(void **pt, const int *maxfct, const int *mnum, const int *mtype,
             const int *phase, const int *n, const double *a, const int *ia, const int *ja,
             int *perm, const int *nrhs, int *iparm, const int *msglvl, double *b, double *x,
             int *error, double *dparm)
{
  if (*phase == 22 && *n > FAIL_ABOVE) { *error = -2; return; }
  ((pardiso_fn)sym("pardiso"))(pt, maxfct, mnum, mtype, phase, n, a, ia, ja, perm, nrhs,
                               iparm, msglvl, b, x, error, dparm);
}
void pardiso_ipopt_newinterface(void) {}
"""


# Ipopt's detailed output (print level 6) on a trial factorization of the wrong inertia, from
# IpMumpsSolverInterface.cpp and IpPardisoSolverInterface.cpp: the negative eigenvalues found.
_WRONG_INERTIA = re.compile(r'negevals_ = (\d+), but numberOfNegEVals = \d+'
                            r'|Wrong inertia: required are \d+, but we got (\d+)')
_PERTURBATION = re.compile(r'Perturbation parameters: delta_x=(\S+) delta_s=\S+\s+delta_c=(\S+)')
# The quadratic program of test_inertia_equals_mumps: an acrobot of QP_KNOTS knots at a random
# point, its Hessian of the Lagrangian (random multipliers) less QP_SHIFT I, so that Ipopt's
# first trial factorizations have the wrong inertia and it raises delta_w several times.
QP_KNOTS = 11
QP_SEED = 1
QP_SHIFT = 10.0


def _faulty_library(folder, fail_init, fail_above):
    source = folder / 'faulty.c'
    source.write_text(_FAULTY_C)
    target = folder / f'libfaulty_{int(fail_init)}_{fail_above}.so'
    real = str(linsolve.library_path()).replace('"', '')
    subprocess.run(['cc', '-O1', '-shared', '-fPIC', f'-DREAL="{real}"',
                    f'-DFAIL_INIT={int(fail_init)}', f'-DFAIL_ABOVE={int(fail_above)}',
                    '-o', str(target), str(source), '-ldl'], check=True)
    return str(target)


def _request(robot, **kwargs):
    model = mechanism.load_robot(robot)
    # The longest time limit: these solves must end by convergence on a loaded machine too.
    return PlanRequest(robot=robot, goal_position=mechanism.default_goal(model),
                       solve_id='test-linsolve', timeout=MAX_TIMEOUT, **kwargs)


def test_library_is_built_and_passes_its_self_test():
    path = linsolve.library_path()
    assert path is not None and path.name == linsolve.LIBRARY_NAME
    backend = linsolve.probe(str(path))
    assert backend.ok, backend.reason
    assert 'Math Kernel Library' in backend.version


def test_option_resolution(tmp_path, caplog):
    own = str(linsolve.library_path())
    # No linear_solver means MUMPS at every size; other solvers are left alone.
    assert linsolve.kkt_solver_options({'tol': 1e-6}) == {'tol': 1e-6, 'linear_solver': 'mumps'}
    assert linsolve.kkt_solver_options({'linear_solver': 'mumps'}) == {'linear_solver': 'mumps'}
    assert linsolve.kkt_solver_options({'linear_solver': 'ma27'}) == {'linear_solver': 'ma27'}
    # pardiso: this package's library, with its path for Ipopt's pardisolib.
    assert linsolve.kkt_solver_options({'linear_solver': 'pardiso'}) == {
        'linear_solver': 'pardiso', 'pardisolib': own}
    # A library that is not there, or refuses to start: MUMPS, logged once with the reason.
    missing = str(tmp_path / 'libnothing.so')
    refusing = _faulty_library(tmp_path, fail_init=True, fail_above=0)
    for path, reason in ((missing, 'cannot load'), (refusing, 'pardisoinit failed')):
        caplog.clear()
        with caplog.at_level(logging.WARNING, logger=linsolve.__name__):
            for _ in range(2):
                resolved = linsolve.kkt_solver_options(
                    {'linear_solver': 'pardiso', 'pardisolib': path})
                assert resolved == {'linear_solver': 'mumps'}
        assert len(caplog.records) == 1
        assert reason in caplog.records[0].getMessage()
        assert path in caplog.records[0].getMessage()


def test_shipped_option_sets_solve_on_mumps():
    # The automatic choice is MUMPS for every robot (README "Linear solver": no size or shape
    # where PARDISO keeps MUMPS's iterations and optima).
    for path in sorted((mechanism.config_dir() / 'solver').glob('*.yaml')):
        options = request.load_solver_options(path.stem)
        assert linsolve.kkt_solver_options(options)['linear_solver'] == 'mumps', path


def test_mumps_orders_with_amf_but_for_the_acrobot():
    # README "Linear solver": AMF (2) for every robot, the acrobot's set keeps AMD (0).
    assert request.load_solver_options('default')['mumps_pivot_order'] == 2
    acrobot = mechanism.load_robot('acrobot')
    assert request.load_solver_options(acrobot.settings['solver'])['mumps_pivot_order'] == 0
    user_arm = suite.load_arm('so101')  # a URDF with default settings
    assert request.load_solver_options(user_arm.settings['solver'])['mumps_pivot_order'] == 2
    # ... and it is what Ipopt runs with.
    result = Planner().plan(_request('arm', knots=11))
    assert int(result.stats.options['mumps_pivot_order']) == 2
    assert result.stats.solver_status == 0


def test_no_library_means_mumps(monkeypatch):
    monkeypatch.setattr(linsolve, 'library_path', lambda: None)
    for asked in ({}, {'linear_solver': 'pardiso'}):
        assert linsolve.kkt_solver_options(asked)['linear_solver'] == 'mumps'
    # The planner still plans (a small arm: a colcon install without the library).
    result = Planner().plan(_request('arm', knots=11, options={'linear_solver': 'pardiso'}))
    assert result.stats.options['linear_solver'] == 'mumps'
    assert 'pardisolib' not in result.stats.options
    assert result.stats.solver_status == 0


def test_fallback_options():
    on_pardiso = {'linear_solver': 'pardiso', 'pardisolib': '/x.so', 'tol': 1e-6}
    for status in linsolve.FALLBACK_STATUSES:
        assert linsolve.fallback_options(on_pardiso, status) == {
            'linear_solver': 'mumps', 'tol': 1e-6}
    for status in (0, 1, -1, -4, -5, 2):
        assert linsolve.fallback_options(on_pardiso, status) is None
    assert linsolve.fallback_options({'linear_solver': 'mumps'}, -3) is None


class _QuadraticProgram:
    """min 1/2 (x - z)^T H (x - z) s.t. J x = J z: Ipopt's KKT matrix [[H, J^T], [J, 0]]."""

    def __init__(self, hessian, jacobian, z):
        self.hessian_full = hessian.tocsr()
        self.lower = sp.tril(hessian).tocoo()
        self.jac = jacobian.tocoo()
        self.z = z

    def objective(self, x):
        d = x - self.z
        return 0.5 * float(d @ (self.hessian_full @ d))

    def gradient(self, x):
        return self.hessian_full @ (x - self.z)

    def constraints(self, x):
        return self.jac.tocsr() @ x

    def jacobianstructure(self):
        return self.jac.row, self.jac.col

    def jacobian(self, x):
        return self.jac.data

    def hessianstructure(self):
        return self.lower.row, self.lower.col

    def hessian(self, x, lagrange, obj_factor):
        return obj_factor * self.lower.data


def _acrobot_qp():
    rng = np.random.default_rng(QP_SEED)
    model = mechanism.load_robot('acrobot')
    weights = nlp.CostWeights(ee=1.3, velocity_linear=0.2, velocity_angular=0.3, control=0.1,
                              attitude=0.4)
    problem = nlp.TrajectoryProblem(model, QP_KNOTS, 0.1, weights, False)
    x = kinematics.forward_kinematics(
        model, model.start_positions + rng.uniform(-1.0, 1.0, (QP_KNOTS, model.nj)))
    problem.set_parameters(x[:2], rng.normal(scale=0.5, size=3), 1e-4, None, x[..., 3:],
                           max_step=0.4, constr_viol_tol=1e-6)
    z = problem.pack(x, rng.normal(size=(QP_KNOTS - 1, model.nu)),
                     rng.normal(size=(QP_KNOTS - 2, model.nj, 5)))
    _, _, cl, cu = problem.bounds(model.effort_limit)
    rows, cols = problem.jacobianstructure()
    jacobian = sp.csr_matrix((problem.jacobian(z), (rows, cols)),
                             shape=(problem.m, problem.n))[np.flatnonzero(cl == cu)]
    rows, cols = problem.hessianstructure()
    lower = sp.csr_matrix((problem.hessian(z, rng.normal(size=problem.m), 1.0), (rows, cols)),
                          shape=(problem.n, problem.n))
    hessian = lower + sp.tril(lower, -1).T - QP_SHIFT * sp.identity(problem.n)
    return _QuadraticProgram(hessian, jacobian, z), z + 0.01 * rng.normal(size=problem.n)


def _first_iteration(qp, start, folder, options):
    """Ipopt's first iteration on the QP: the negative eigenvalues of each rejected trial."""
    out = folder / f'ipopt-{len(list(folder.iterdir()))}.out'
    b = qp.constraints(qp.z)
    n = len(qp.z)
    solver = cyipopt.Problem(n=n, m=len(b), problem_obj=qp, lb=np.full(n, -1e20),
                             ub=np.full(n, 1e20), cl=b, cu=b)
    # No least-squares multipliers (another matrix); one iteration: its trial factorizations.
    for name, value in {'max_iter': 1, 'constr_mult_init_max': 0.0, 'print_level': 0, 'sb': 'yes',
                        'output_file': str(out), 'file_print_level': 6, **options}.items():
        solver.add_option(name, value)
    try:
        solver.solve(start)
    finally:
        solver.close()
    text = out.read_text()
    negatives = [int(a or b) for a, b in _WRONG_INERTIA.findall(text)]
    singular = text.count('Factorization failed with retval = 1')
    return negatives, _PERTURBATION.findall(text), singular


def test_inertia_equals_mumps(tmp_path):
    qp, start = _acrobot_qp()
    mumps = _first_iteration(qp, start, tmp_path, {'linear_solver': 'mumps'})
    negatives, deltas, singular = mumps
    # The QP is built so that there is something to compare: rejected trials, then delta_w > 0.
    assert len(negatives) >= 3 and singular == 0 and float(deltas[-1][0]) > 0.0, mumps
    # PARDISO as linear_solver pardiso runs it: Ipopt's default strategy, MKL's matching and
    # scaling. (Without them, pardiso_matching_strategy complete, MKL reports 248 negative
    # eigenvalues of this 480 x 480 matrix with 244 variables, more than it can have.)
    pardiso = _first_iteration(qp, start, tmp_path, {
        'linear_solver': 'pardiso', 'pardisolib': str(linsolve.library_path())})
    assert pardiso == mumps, (pardiso, mumps)


def _read_iajaa(path):
    values = np.loadtxt(path)
    n, nnz = int(values[0]), int(values[1])
    ia = values[2:3 + n].astype(np.int32)
    ja = values[3 + n:3 + n + nnz].astype(np.int32)
    a = values[3 + n + nnz:3 + n + 2 * nnz]
    return n, ia, ja, a


def _factor_inertia(n, ia, ja, a):
    """Factor a one-based upper-CSR matrix through the library as Ipopt does; (pos, neg)."""
    lib = ctypes.CDLL(str(linsolve.library_path()))
    pt = (ctypes.c_void_p * 64)()
    iparm = np.zeros(64, dtype=np.int32)
    dparm = np.zeros(64)
    error = ctypes.c_int(0)

    def ref(value):
        return ctypes.byref(ctypes.c_int(value))

    def ptr(array):
        return array.ctypes.data_as(ctypes.c_void_p)

    lib.pardisoinit(pt, ref(-2), ref(0), ptr(iparm), ptr(dparm), ctypes.byref(error))
    assert error.value == 0
    for index, value in ((0, 1), (1, 0), (5, 1), (9, 12), (10, 2), (12, 2), (20, 3)):
        iparm[index] = value
    inertia = None
    for phase in (11, 22, -1):
        lib.pardiso(pt, ref(1), ref(1), ref(-2), ref(phase), ref(n), ptr(a), ptr(ia), ptr(ja),
                    None, ref(1), ptr(iparm), ref(0), None, None, ctypes.byref(error),
                    ptr(dparm))
        assert error.value in (0, -4), f'phase {phase}: error {error.value}'
        if phase == 22:
            inertia = (int(iparm[21]), int(iparm[22]), int(iparm[13]), error.value)
    return inertia


@pytest.mark.slow
def test_inertia_of_ipopt_kkt_matrices_matches_dense_eigenvalues(tmp_path, monkeypatch):
    # Ipopt's PARDISO interface writes every matrix it solves with (values as factored,
    # regularisation included) when IPOPT_WRITE_MAT is set: a 21-knot acrobot, 1.1k rows.
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv('IPOPT_WRITE_MAT', '1')
    Planner().plan(_request('acrobot', knots=21,
                            options={'linear_solver': 'pardiso', 'max_iter': 8}))
    files = sorted(tmp_path.glob('mat-ipopt_*.iajaa'))
    assert len(files) >= 8
    checked = 0
    for path in files[::2]:
        n, ia, ja, a = _read_iajaa(path)
        rows = np.repeat(np.arange(n), np.diff(ia))
        upper = sp.csr_matrix((a, (rows, ja - 1)), shape=(n, n))
        dense = (upper + sp.triu(upper, 1).T).toarray()
        # Symmetric Ruiz scaling D A D keeps the inertia (Sylvester) and removes the barrier
        # terms' range (up to 1e11 here), so that eigvalsh resolves every sign.
        for _ in range(10):
            d = 1.0 / np.sqrt(np.max(np.abs(dense), axis=1))
            dense = d[:, None] * dense * d[None, :]
        eigenvalues = np.linalg.eigvalsh(dense)
        scale = np.max(np.abs(eigenvalues))
        # Every eigenvalue is far above eigvalsh's error (a few eps |A|): its sign is sure.
        assert np.min(np.abs(eigenvalues)) > 100 * np.finfo(float).eps * scale
        pos, neg, perturbed, error = _factor_inertia(n, ia, ja, a)
        assert error == 0 and perturbed == 0
        assert (pos, neg) == (int(np.sum(eigenvalues > 0)), int(np.sum(eigenvalues < 0)))
        checked += 1
    assert checked >= 4


@pytest.mark.slow
def test_library_failing_inside_a_solve_falls_back_to_mumps(tmp_path, caplog):
    # Passes the 4 x 4 self-test, then fails every factorization of Ipopt's KKT matrix.
    failing = _faulty_library(tmp_path, fail_init=False, fail_above=4)
    assert linsolve.probe(failing).ok
    planner = Planner()
    with caplog.at_level(logging.WARNING, logger=linsolve.__name__):
        # Twice: the fallback is logged once per process.
        for _ in range(2):
            result = planner.plan(_request('arm', knots=11, options={
                'linear_solver': 'pardiso', 'pardisolib': failing}))
            assert result.stats.solver_status == 0, result.message
            assert result.stats.options['linear_solver'] == 'mumps'
    messages = [record.getMessage() for record in caplog.records]
    fallbacks = [m for m in messages if 'solving again on MUMPS' in m and failing in m]
    assert len(fallbacks) == 1, messages
    reference = Planner().plan(_request('arm', knots=11, options={'linear_solver': 'mumps'}))
    assert result.stats.iterations == reference.stats.iterations
    assert result.stats.cost == pytest.approx(reference.stats.cost, rel=1e-9)
