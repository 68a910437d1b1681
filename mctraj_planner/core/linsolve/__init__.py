# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
The KKT solver Ipopt uses: MUMPS, or MKL PARDISO loaded at run time.

The Ipopt in cyipopt's wheel (3.14.11) factors its KKT matrices with its
bundled MUMPS, and can load other solvers at run time from a library the user
names. ``mctraj_pardiso.c`` in this folder is such a library: the
pardiso-project API (Ipopt's ``linear_solver pardiso`` with ``pardisolib``)
forwarding to MKL PARDISO from the pinned ``mkl`` wheel, with the IPARM
meanings that differ between the two mapped (its header has the table) and the
inertia Ipopt's perturbation handling needs (the numbers of positive and
negative eigenvalues). ``make setup`` builds it into the venv's ``lib/``; an
install without it (colcon, ``pip install .``) plans on MUMPS.

How a solve picks its solver (:func:`kkt_solver_options`, the one hook in
:meth:`Planner.plan <mctraj_planner.core.solve.Planner.plan>`):

- ``linear_solver: pardiso`` (in the option set, ``config/solver/*.yaml``, or
  the request): PARDISO whenever the library works (this package's own unless
  ``pardisolib`` names another), MUMPS otherwise. Ipopt's
  ``pardiso_matching_strategy`` picks MKL's weighted matching and scaling
  (Ipopt's default, ``complete+2x2``) or none (``complete``; see the
  library's header for why);
- anything else (``mumps``, the HSL names): passed to Ipopt as it is; no
  ``linear_solver`` at all means MUMPS, at every size.

No size or shape takes PARDISO automatically: measured on the paper problems,
the robot suite and the shipped robots' defaults (README, "Linear solver"),
its static pivoting perturbs pivots of KKT matrices that MUMPS factors with
delayed pivots, Ipopt then regularises them as singular, and its path leaves
MUMPS's: fewer iterations on the paper acrobot (87 against 98, the same
optimum) but more, or another optimum, or no convergence on the shipped arm
and acrobot at rest and on suite robots of every size.

"Works" means the library loads and passes a self-test the first time it is
asked for (it factors a 4 x 4 saddle-point matrix through the same entry points
Ipopt calls and must report its inertia and solve it); the library stays
loaded from then on, so that MKL is loaded once per process, not per solve.
When it does not work, the solve runs on MUMPS and the reason is logged once
per process. A solve that Ipopt ends in an error of the linear algebra or of
the library (:data:`FALLBACK_STATUSES`) is solved again on MUMPS
(:func:`fallback_options`), also logged once: a broken PARDISO never costs
a plan.
"""

import ctypes
import dataclasses
import functools
import logging
import pathlib
import sys
import threading
from typing import Mapping, Optional

import numpy as np

LOG = logging.getLogger(__name__)

LIBRARY_NAME = 'libmctraj_pardiso.so'

# Ipopt's statuses after which a PARDISO solve is repeated on MUMPS: Restoration_Failed (what
# a factorization that keeps failing ends in), Error_In_Step_Computation, Invalid_Option (what
# Ipopt reports when the library does not load or refuses pardisoinit),
# Unrecoverable_Exception, Internal_Error.
FALLBACK_STATUSES = (-2, -3, -12, -100, -199)

_STATS_NAMES = ('analysis_s', 'factorization_s', 'solve_s', 'analyses', 'factorizations',
                'solves', 'perturbed_factorizations', 'refinement_steps', 'errors',
                'last_error')

_logged = set()
_lock = threading.Lock()


def _log_once(key, message, *args):
    """Log a warning the first time ``key`` is seen in this process."""
    with _lock:
        if key in _logged:
            return
        _logged.add(key)
    LOG.warning(message, *args)


@dataclasses.dataclass(frozen=True)
class Backend:
    """
    A PARDISO library as probed once per process.

    Attributes
    ----------
    path : str
        The library file.
    ok : bool
        It loaded and passed the self-test.
    reason : str
        Why not (empty when ``ok``).
    version : str
        The backend's own description (MKL's version text), when it has one.

    """

    path: str
    ok: bool
    reason: str = ''
    version: str = ''


def library_path() -> Optional[pathlib.Path]:
    """Return the library ``make setup`` built into the venv's ``lib/``, or None."""
    path = pathlib.Path(sys.prefix) / 'lib' / LIBRARY_NAME
    return path if path.is_file() else None


# Loaded libraries stay referenced here: Ipopt dlcloses its handle after every solve, and
# this keeps the library (and MKL behind it) in memory, with its counters.
_handles = {}


def _int_ref(value):
    return ctypes.byref(ctypes.c_int(value))


def _self_test(lib):
    """Factor and solve [[H, A^T], [A, 0]] with H = diag(2, 1), A = I as Ipopt would."""
    n = 4
    # Upper triangle, one-based CSR (what Ipopt's TripletToCSRConverter hands PARDISO).
    ia = np.array([1, 3, 5, 6, 7], dtype=np.int32)
    ja = np.array([1, 3, 2, 4, 3, 4], dtype=np.int32)
    a = np.array([2.0, 1.0, 1.0, 1.0, 0.0, 0.0])
    rhs = np.array([1.0, 2.0, 3.0, 4.0])
    expected = np.linalg.solve(np.array([[2.0, 0, 1, 0], [0, 1, 0, 1], [1, 0, 0, 0],
                                         [0, 1, 0, 0]]), rhs)
    pt = (ctypes.c_void_p * 64)()
    iparm = np.zeros(64, dtype=np.int32)
    dparm = np.zeros(64)
    error = ctypes.c_int(0)
    mtype = ctypes.c_int(-2)

    def ptr(array):
        return array.ctypes.data_as(ctypes.c_void_p)

    lib.pardisoinit(pt, ctypes.byref(mtype), _int_ref(0), ptr(iparm), ptr(dparm),
                    ctypes.byref(error))
    if error.value != 0:
        return f'pardisoinit failed with error {error.value}'
    # As PardisoSolverInterface::InitializeImpl sets them.
    for index, value in ((0, 1), (1, 2), (2, 1), (5, 1), (7, 0), (9, 12), (10, 2), (12, 2),
                         (20, 3), (23, 1), (24, 1), (28, 0), (29, 80)):
        iparm[index] = value
    b = rhs.copy()
    x = np.zeros(n)
    outcome = ''
    for phase in (11, 22, 33):
        lib.pardiso(pt, _int_ref(1), _int_ref(1), ctypes.byref(mtype), _int_ref(phase),
                    _int_ref(n), ptr(a), ptr(ia), ptr(ja), None, _int_ref(1), ptr(iparm),
                    _int_ref(0), ptr(b), ptr(x), ctypes.byref(error), ptr(dparm))
        if error.value != 0:
            outcome = f'phase {phase} failed with error {error.value}'
            break
        if phase == 22 and (iparm[21], iparm[22]) != (2, 2):
            outcome = f'inertia ({iparm[21]}, {iparm[22]}) instead of (2, 2)'
            break
    if not outcome and not np.allclose(b, expected, rtol=1e-12, atol=1e-12):
        outcome = f'wrong solution {b.tolist()} instead of {expected.tolist()}'
    lib.pardiso(pt, _int_ref(1), _int_ref(1), ctypes.byref(mtype), _int_ref(-1), _int_ref(n),
                None, None, None, None, _int_ref(1), ptr(iparm), _int_ref(0), None, None,
                ctypes.byref(error), ptr(dparm))
    return outcome


@functools.lru_cache(maxsize=None)
def probe(path: str) -> Backend:
    """
    Load a pardiso-project library once and run the self-test on it.

    Parameters
    ----------
    path : str
        The library file (Ipopt's ``pardisolib``).

    Returns
    -------
    Backend
        ``ok`` False, with the reason, if it does not load, lacks a symbol
        Ipopt needs, or fails the self-test.

    """
    try:
        lib = ctypes.CDLL(path)
        for symbol in ('pardisoinit', 'pardiso', 'pardiso_ipopt_newinterface'):
            getattr(lib, symbol)
    except (OSError, AttributeError) as exc:
        return Backend(path, False, f'cannot load {path}: {exc}')
    lib.pardisoinit.restype = None
    lib.pardiso.restype = None
    version = ''
    if hasattr(lib, 'mctraj_pardiso_backend'):
        lib.mctraj_pardiso_backend.restype = ctypes.c_char_p
        version = (lib.mctraj_pardiso_backend() or b'').decode(errors='replace')
    failure = _self_test(lib)
    if failure:
        return Backend(path, False, f'{path} failed its self-test: {failure}'
                       + (f' ({version})' if version else ''), version)
    _handles[path] = lib
    return Backend(path, True, '', version)


def kkt_solver_options(options: Mapping) -> dict:
    """
    Return Ipopt options with the linear solver resolved (module docstring).

    Parameters
    ----------
    options : mapping
        The solve's Ipopt options (option set merged with the request's).

    Returns
    -------
    dict
        A copy of ``options`` whose ``linear_solver`` is set, and
        ``pardisolib`` too when it is ``pardiso``.

    """
    resolved = dict(options)
    asked = str(resolved.get('linear_solver', '')).strip().lower()
    if asked != 'pardiso':
        resolved['linear_solver'] = resolved.get('linear_solver') or 'mumps'
        return resolved
    named = resolved.get('pardisolib')
    path = str(named) if named else library_path()
    if path is None:
        _log_once(('missing',), 'linear solver: %s is not built (make setup builds it); '
                  'solving on MUMPS', LIBRARY_NAME)
        resolved['linear_solver'] = 'mumps'
        resolved.pop('pardisolib', None)
        return resolved
    backend = probe(str(path))
    if not backend.ok:
        _log_once(('probe', backend.path), 'linear solver: PARDISO unusable, solving on MUMPS: %s',
                  backend.reason)
        resolved['linear_solver'] = 'mumps'
        resolved.pop('pardisolib', None)
        return resolved
    resolved['linear_solver'] = 'pardiso'
    resolved['pardisolib'] = backend.path
    return resolved


def fallback_options(options: Mapping, status: int) -> Optional[dict]:
    """
    Return MUMPS options to solve again with, if a PARDISO solve ended in a library error.

    Parameters
    ----------
    options : mapping
        The options the solve ran with (from :func:`kkt_solver_options`).
    status : int
        Ipopt's return status.

    Returns
    -------
    dict or None
        The same options on MUMPS, or None when no fallback applies.

    """
    if str(options.get('linear_solver', '')).lower() != 'pardiso':
        return None
    if int(status) not in FALLBACK_STATUSES:
        return None
    library = options.get('pardisolib')
    _log_once(('status', int(status), library), 'linear solver: Ipopt ended with status %d on '
              'PARDISO (%s); solving again on MUMPS', int(status), library)
    fallback = {k: v for k, v in options.items() if k != 'pardisolib'}
    fallback['linear_solver'] = 'mumps'
    return fallback


def pardiso_stats(path: Optional[str] = None) -> Optional[dict]:
    """
    Return the counters of this package's PARDISO library since load or the last reset.

    Parameters
    ----------
    path : str, optional
        The library; default :func:`library_path`.

    Returns
    -------
    dict or None
        ``analysis_s``, ``factorization_s``, ``solve_s`` (CPU seconds in MKL's
        phases 11, 22, 33), ``analyses``, ``factorizations``, ``solves``,
        ``perturbed_factorizations``, ``refinement_steps``, ``errors``,
        ``last_error``; None if the library is not loaded.

    """
    lib = _loaded(path)
    if lib is None:
        return None
    out = (ctypes.c_double * len(_STATS_NAMES))()
    count = lib.mctraj_pardiso_stats(out, len(_STATS_NAMES))
    return {name: float(out[k]) for k, name in enumerate(_STATS_NAMES[:count])}


def inertia_log(path: Optional[str] = None, rows: int = 4096) -> Optional[np.ndarray]:
    """
    Return the inertia of the last factorizations, oldest first.

    Parameters
    ----------
    path : str, optional
        The library; default :func:`library_path`.
    rows : int
        At most this many (the library keeps 4096).

    Returns
    -------
    ndarray of int, shape (k, 4), or None
        Per factorization: dimension, positive and negative eigenvalues,
        perturbed pivots; None if the library is not loaded.

    """
    lib = _loaded(path)
    if lib is None:
        return None
    out = np.zeros(4 * rows, dtype=np.int32)
    count = lib.mctraj_pardiso_inertia_log(out.ctypes.data_as(ctypes.c_void_p), rows)
    return out[:4 * count].reshape(count, 4).copy()


def reset_stats(path: Optional[str] = None) -> None:
    """Zero the counters and the inertia log of the library (if loaded)."""
    lib = _loaded(path)
    if lib is not None:
        lib.mctraj_pardiso_reset()


def _loaded(path):
    path = path or library_path()
    if path is None or not probe(str(path)).ok:
        return None
    lib = _handles[str(path)]
    return lib if hasattr(lib, 'mctraj_pardiso_stats') else None
