# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
cyipopt's Ipopt through its C interface: the callbacks' values copied in one ``memmove``.

cyipopt 1.7 copies the values of the Jacobian and Hessian callbacks into
Ipopt's buffers one element at a time, through Python indexing (``np_jac_g``
and ``np_h`` are untyped in its ``ipopt_wrapper.pyx``, and every value goes
through ``np.array(...).flatten()`` first); its API offers no other path. On
the acrobot swing-up (27908 + 16733 nonzeros per iteration) that took about
9 % of the solve's CPU time. :class:`IpoptProblem` drives the same library,
the ``libipopt`` of the cyipopt wheel (which ``import cyipopt`` has already
loaded), through Ipopt's C interface (``IpStdCInterface.h``) with
:mod:`ctypes`: ``x`` and the multipliers arrive as numpy copies of Ipopt's
arrays and the values go back with one ``memmove`` each. Ipopt receives the
same numbers, so a solve is the same bit for bit (same iterates, multipliers
and factorizations: test_ipopt_c).

It behaves as ``cyipopt.Problem`` does for the methods the planner uses
(``add_option``, ``set_problem_scaling``, ``solve``, ``close``):
``CyIpoptEvaluationError`` raised in a callback makes it return false (Ipopt
then shortens the step, or stops with ``Invalid_Number_Detected`` in a
derivative), any other exception is kept, the solve stops at the next
iteration and the exception is raised again after it, and ``intermediate``
returning False stops the solve (``User_Requested_Stop``). Like cyipopt it
holds the GIL for the whole solve (:class:`ctypes.PyDLL`).
"""

import ctypes
import glob
import os
import sys
from typing import Any, Optional, Sequence, Tuple, Union

import cyipopt
import numpy as np

_C_INT, _C_DOUBLE, _PTR = ctypes.c_int, ctypes.c_double, ctypes.c_void_p
# Ipopt 3.14's Bool is C's bool: only the low byte of a returned register counts.
_C_BOOL = ctypes.c_bool
# Callback types of IpStdCInterface.h (Index is int, Number is double).
_EVAL_F = ctypes.CFUNCTYPE(_C_BOOL, _C_INT, _PTR, _C_BOOL, _PTR, _PTR)
_EVAL_GRAD_F = ctypes.CFUNCTYPE(_C_BOOL, _C_INT, _PTR, _C_BOOL, _PTR, _PTR)
_EVAL_G = ctypes.CFUNCTYPE(_C_BOOL, _C_INT, _PTR, _C_BOOL, _C_INT, _PTR, _PTR)
_EVAL_JAC_G = ctypes.CFUNCTYPE(_C_BOOL, _C_INT, _PTR, _C_BOOL, _C_INT, _C_INT, _PTR, _PTR,
                               _PTR, _PTR)
_EVAL_H = ctypes.CFUNCTYPE(_C_BOOL, _C_INT, _PTR, _C_BOOL, _C_DOUBLE, _C_INT, _PTR, _C_BOOL,
                           _C_INT, _PTR, _PTR, _PTR, _PTR)
_INTERMEDIATE = ctypes.CFUNCTYPE(_C_BOOL, _C_INT, _C_INT, *[_C_DOUBLE] * 8, _C_INT, _PTR)


def library_path() -> str:
    """Return the path of the ``libipopt`` bundled with the cyipopt wheel."""
    site = os.path.dirname(os.path.dirname(os.path.abspath(cyipopt.__file__)))
    found = sorted(glob.glob(os.path.join(site, 'cyipopt_wheels.libs', 'libipopt-*.so*')))
    if not found:
        raise RuntimeError(f'no libipopt next to cyipopt in {site} (cyipopt_wheels.libs)')
    return found[0]


def _load():
    lib = ctypes.PyDLL(library_path())
    lib.CreateIpoptProblem.restype = _PTR
    lib.CreateIpoptProblem.argtypes = [_C_INT, _PTR, _PTR, _C_INT, _PTR, _PTR, _C_INT, _C_INT,
                                       _C_INT, _EVAL_F, _EVAL_G, _EVAL_GRAD_F, _EVAL_JAC_G,
                                       _EVAL_H]
    lib.FreeIpoptProblem.argtypes = [_PTR]
    lib.FreeIpoptProblem.restype = None
    lib.AddIpoptStrOption.argtypes = [_PTR, ctypes.c_char_p, ctypes.c_char_p]
    lib.AddIpoptNumOption.argtypes = [_PTR, ctypes.c_char_p, _C_DOUBLE]
    lib.AddIpoptIntOption.argtypes = [_PTR, ctypes.c_char_p, _C_INT]
    lib.SetIpoptProblemScaling.argtypes = [_PTR, _C_DOUBLE, _PTR, _PTR]
    lib.SetIntermediateCallback.argtypes = [_PTR, _INTERMEDIATE]
    for name in ('AddIpoptStrOption', 'AddIpoptNumOption', 'AddIpoptIntOption',
                 'SetIpoptProblemScaling', 'SetIntermediateCallback'):
        getattr(lib, name).restype = _C_BOOL
    lib.IpoptSolve.argtypes = [_PTR] * 8
    lib.IpoptSolve.restype = _C_INT
    return lib


_LIB = _load()


def _read(address, size):
    """Return a numpy copy of Ipopt's array of ``size`` doubles at ``address``."""
    return np.array((_C_DOUBLE * size).from_address(address))


def _write(address, values, size, dtype=np.float64):
    """Copy ``values`` (``size`` of them) into Ipopt's array at ``address``."""
    values = np.ascontiguousarray(values, dtype=dtype).reshape(-1)
    if values.size != size:
        raise ValueError(f"{values.size} values for Ipopt's {size}")
    ctypes.memmove(address, values.ctypes.data, values.nbytes)


class IpoptProblem:
    """
    An Ipopt problem on the C interface, with cyipopt's problem-object protocol.

    Parameters
    ----------
    n, m : int
        Variables and constraints.
    problem_obj : object
        ``objective``, ``gradient``, and for m > 0 ``constraints``,
        ``jacobian``, ``jacobianstructure``; optionally ``hessian`` and
        ``hessianstructure`` (without ``hessian`` Ipopt's limited-memory
        approximation is used) and ``intermediate``, as for ``cyipopt.Problem``.
    lb, ub : array_like, shape (n,)
        Variable bounds.
    cl, cu : array_like, shape (m,), optional
        Constraint bounds.

    """

    def __init__(self, n: int, m: int, problem_obj: Any, lb: Sequence[float],
                 ub: Sequence[float], cl: Optional[Sequence[float]] = None,
                 cu: Optional[Sequence[float]] = None) -> None:
        self.n, self.m, self._obj = int(n), int(m), problem_obj
        self._exception = None
        self._nlp = None
        self._bounds = [np.array(v, dtype=float).reshape(-1) for v in (
            lb, ub, np.zeros(0) if cl is None else cl, np.zeros(0) if cu is None else cu)]
        sizes = [v.size for v in self._bounds]
        if sizes != [self.n, self.n, self.m, self.m]:
            raise ValueError(f'bounds of sizes {sizes} for n = {self.n}, m = {self.m}')
        if self.m:
            self._jac = [np.ascontiguousarray(v, dtype=np.int32)
                         for v in problem_obj.jacobianstructure()]
        else:
            self._jac = [np.zeros(0, dtype=np.int32)] * 2
        exact = getattr(problem_obj, 'hessian', None) is not None
        self._hess = ([np.ascontiguousarray(v, dtype=np.int32)
                       for v in problem_obj.hessianstructure()] if exact
                      else [np.zeros(0, dtype=np.int32)] * 2)
        self._intermediate = getattr(problem_obj, 'intermediate', None)
        self._scaling = None
        # Kept alive for as long as Ipopt may call them.
        self._callbacks = (_EVAL_F(self._eval_f), _EVAL_G(self._eval_g),
                           _EVAL_GRAD_F(self._eval_grad_f), _EVAL_JAC_G(self._eval_jac_g),
                           _EVAL_H(self._eval_h))
        self._on_iteration = _INTERMEDIATE(self._eval_intermediate)
        lb, ub, cl, cu = self._bounds
        self._nlp = _LIB.CreateIpoptProblem(
            self.n, lb.ctypes.data, ub.ctypes.data, self.m, cl.ctypes.data, cu.ctypes.data,
            self._jac[0].size, self._hess[0].size, 0, *self._callbacks)
        if not self._nlp:
            raise RuntimeError('Ipopt could not create the problem (check the sizes and bounds)')
        _LIB.SetIntermediateCallback(self._nlp, self._on_iteration)
        if not exact:
            self.add_option('hessian_approximation', 'limited-memory')

    # ------------------------------------------------------------------ callbacks

    def _call(self, evaluate):
        """Run one evaluation: false on CyIpoptEvaluationError, other errors kept for later."""
        try:
            evaluate()
        except cyipopt.CyIpoptEvaluationError:
            return False
        except BaseException:  # noqa: B902 - kept and raised again after the solve
            self._exception = sys.exc_info()
        return True

    def _eval_f(self, n, x, new_x, obj_value, user_data):
        def evaluate():
            _C_DOUBLE.from_address(obj_value).value = self._obj.objective(_read(x, n))
        return self._call(evaluate)

    def _eval_grad_f(self, n, x, new_x, grad_f, user_data):
        return self._call(lambda: _write(grad_f, self._obj.gradient(_read(x, n)), n))

    def _eval_g(self, n, x, new_x, m, g, user_data):
        return self._call(lambda: _write(g, self._obj.constraints(_read(x, n)), m))

    def _eval_jac_g(self, n, x, new_x, m, nele_jac, i_row, j_col, values, user_data):
        if not values:
            return self._call(lambda: self._structure(self._jac, i_row, j_col))
        return self._call(lambda: _write(values, self._obj.jacobian(_read(x, n)), nele_jac))

    def _eval_h(self, n, x, new_x, obj_factor, m, lambd, new_lambda, nele_hess, i_row, j_col,
                values, user_data):
        if not values:
            return self._call(lambda: self._structure(self._hess, i_row, j_col))
        return self._call(lambda: _write(
            values, self._obj.hessian(_read(x, n), _read(lambd, m), obj_factor), nele_hess))

    @staticmethod
    def _structure(rows_cols, i_row, j_col):
        rows, cols = rows_cols
        _write(i_row, rows, rows.size, np.int32)
        _write(j_col, cols, cols.size, np.int32)

    def _eval_intermediate(self, alg_mod, iter_count, obj_value, inf_pr, inf_du, mu, d_norm,
                           regularization_size, alpha_du, alpha_pr, ls_trials, user_data):
        if self._exception is not None:
            return False
        if self._intermediate is None:
            return True
        try:
            go_on = self._intermediate(alg_mod, iter_count, obj_value, inf_pr, inf_du, mu,
                                       d_norm, regularization_size, alpha_du, alpha_pr,
                                       ls_trials)
        except BaseException:  # noqa: B902 - kept and raised again after the solve
            self._exception = sys.exc_info()
            return False
        return go_on is None or bool(go_on)

    # ------------------------------------------------------------------ cyipopt's methods

    def add_option(self, keyword: Union[str, bytes], val: Union[str, bytes, int, float]) -> None:
        """Set an Ipopt option (str or bytes, int or float, as ``cyipopt.Problem.add_option``)."""
        key = keyword.encode() if isinstance(keyword, str) else keyword
        val = val.encode() if isinstance(val, str) else val
        if isinstance(val, bytes):
            ok = _LIB.AddIpoptStrOption(self._nlp, key, val)
        elif type(val) is float:
            ok = _LIB.AddIpoptNumOption(self._nlp, key, val)
        elif type(val) is int:
            ok = _LIB.AddIpoptIntOption(self._nlp, key, val)
        else:
            raise TypeError('Invalid option type')
        if not ok:
            raise TypeError('Error while assigning an option')

    def set_problem_scaling(self, obj_scaling: float = 1.0,
                            x_scaling: Optional[Sequence[float]] = None,
                            g_scaling: Optional[Sequence[float]] = None) -> None:
        """Ipopt's user scaling (used with ``nlp_scaling_method user-scaling``)."""
        self._scaling = [None if v is None else np.array(v, dtype=float).reshape(-1)
                         for v in (x_scaling, g_scaling)]
        x_s, g_s = (None if v is None else v.ctypes.data for v in self._scaling)
        if not _LIB.SetIpoptProblemScaling(self._nlp, float(obj_scaling), x_s, g_s):
            raise RuntimeError('Ipopt refused the problem scaling')

    def solve(self, x: Sequence[float], lagrange: Sequence[float] = (),
              zl: Sequence[float] = (), zu: Sequence[float] = ()) -> Tuple[np.ndarray, dict]:
        """
        Solve from ``x`` (and the multipliers of a warm start); as ``cyipopt.Problem.solve``.

        Returns
        -------
        x : ndarray, shape (n,)
        info : dict
            ``x``, ``g``, ``obj_val``, ``mult_g``, ``mult_x_L``, ``mult_x_U`` and
            ``status`` (Ipopt's ApplicationReturnStatus).

        """
        def start(values, size):
            values = np.array(values, dtype=float).reshape(-1)
            if values.size == 0:
                return np.zeros(size)
            if values.size != size:
                raise ValueError(f'{values.size} starting values for {size}')
            return values

        x = np.array(x, dtype=float).reshape(-1)
        if x.size != self.n:
            raise ValueError(f'a starting point of {x.size} values for {self.n} variables')
        g = np.zeros(self.m)
        mult_g, mult_x_l, mult_x_u = start(lagrange, self.m), start(zl, self.n), start(zu, self.n)
        obj_val = _C_DOUBLE(0.0)
        self._exception = None
        status = _LIB.IpoptSolve(self._nlp, x.ctypes.data, g.ctypes.data,
                                 ctypes.addressof(obj_val), mult_g.ctypes.data,
                                 mult_x_l.ctypes.data, mult_x_u.ctypes.data, None)
        if self._exception is not None:
            raise self._exception[1].with_traceback(self._exception[2])
        return x, {'x': x, 'g': g, 'obj_val': obj_val.value, 'mult_g': mult_g,
                   'mult_x_L': mult_x_l, 'mult_x_U': mult_x_u, 'status': int(status)}

    def close(self) -> None:
        """Free Ipopt's problem (idempotent)."""
        if self._nlp:
            _LIB.FreeIpoptProblem(self._nlp)
            self._nlp = None

    def __del__(self) -> None:
        if getattr(self, '_nlp', None):
            self.close()
