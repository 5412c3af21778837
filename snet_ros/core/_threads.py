# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""Keep scipy's own BLAS on one thread while numpy's BLAS runs the large image products.

(Also: :func:`blas_threads` and :func:`pin_blas_threads` set every BLAS of the process to a
given thread count, for the worker processes of :mod:`snet_ros.core.parallel`.)

The PyPI wheels of numpy and scipy each bundle their own OpenBLAS, each with its own thread pool.
OpenBLAS threads busy-wait for a while after every call, so when L-BFGS-B (scipy's BLAS, level-1
work on the parameter vector) alternates with the loss's image products (numpy's BLAS), the two
pools fight over the cores and both kinds of work slow down (``bench/bench_scaling.py
--threads`` measures a fit pinned against unpinned). scipy's part is vector work that gains
nothing from threads, so it is pinned to one thread for the duration of a solve and restored
afterwards. Where scipy does not ship its own OpenBLAS (conda, distro packages, MKL
builds), this is a no-op.
"""

import contextlib
import ctypes
import functools
import glob
import os

__all__ = ['scipy_blas_single_threaded', 'blas_threads', 'pin_blas_threads']


@functools.lru_cache(maxsize=None)
def _scipy_openblas_controls():
    """``(get_num_threads, set_num_threads)`` of the OpenBLAS in ``scipy.libs``, or None."""
    try:
        import scipy
    except ImportError:
        return None
    libs = os.path.join(os.path.dirname(os.path.dirname(scipy.__file__)), 'scipy.libs')
    for path in sorted(glob.glob(os.path.join(libs, 'libscipy_openblas*.so*'))):
        try:
            lib = ctypes.CDLL(path)     # the already-loaded library if scipy loaded it first
        except OSError:
            continue
        get = getattr(lib, 'scipy_openblas_get_num_threads', None)
        put = getattr(lib, 'scipy_openblas_set_num_threads', None)
        if get is not None and put is not None:
            get.restype, put.argtypes = ctypes.c_int, [ctypes.c_int]
            return get, put
    return None


@contextlib.contextmanager
def scipy_blas_single_threaded():
    """Context in which scipy's bundled OpenBLAS (if any) uses one thread."""
    controls = _scipy_openblas_controls()
    if controls is None:
        yield
        return
    get, put = controls
    before = get()
    put(1)
    try:
        yield
    finally:
        put(before)


@functools.lru_cache(maxsize=None)
def _bundled_openblas_controls():
    """``[(get, set)]`` of the OpenBLAS libraries bundled with the numpy and scipy wheels.

    The fallback of :func:`blas_threads` when threadpoolctl is not installed: the wheels'
    OpenBLAS builds export ``scipy_openblas_{get,set}_num_threads`` (numpy's 64-bit-integer
    build with the suffix ``64_``).
    """
    controls = []
    for module, suffixes in (('numpy', ('64_', '')), ('scipy', ('', '64_'))):
        try:
            mod = __import__(module)
        except ImportError:
            continue
        libs = os.path.join(os.path.dirname(os.path.dirname(mod.__file__)), f'{module}.libs')
        for path in sorted(glob.glob(os.path.join(libs, 'libscipy_openblas*.so*'))):
            try:
                lib = ctypes.CDLL(path)
            except OSError:
                continue
            for suffix in suffixes:
                get = getattr(lib, f'scipy_openblas_get_num_threads{suffix}', None)
                put = getattr(lib, f'scipy_openblas_set_num_threads{suffix}', None)
                if get is not None and put is not None:
                    get.restype, put.argtypes = ctypes.c_int, [ctypes.c_int]
                    controls.append((get, put))
                    break
    return controls


def _threadpoolctl():
    try:
        import threadpoolctl
    except ImportError:
        return None
    return threadpoolctl


@contextlib.contextmanager
def blas_threads(n_threads):
    """Context in which every BLAS of the process uses ``n_threads`` threads.

    With threadpoolctl installed, its ``threadpool_limits`` (every BLAS and OpenMP runtime it
    finds); otherwise the OpenBLAS libraries bundled with the numpy and scipy wheels. The
    previous counts are restored on exit.
    """
    tpc = _threadpoolctl()
    if tpc is not None:
        with tpc.threadpool_limits(limits=int(n_threads)):
            yield
        return
    controls = _bundled_openblas_controls()
    before = [get() for get, _ in controls]
    for _, put in controls:
        put(int(n_threads))
    try:
        yield
    finally:
        for (_, put), value in zip(controls, before):
            put(value)


_PINNED = {}


def pin_blas_threads(n_threads):
    """Set every BLAS of the process to ``n_threads`` threads for good (worker processes).

    Idempotent: a second call with the same count does nothing.
    """
    n_threads = int(n_threads)
    if _PINNED.get('n') == n_threads:
        return
    tpc = _threadpoolctl()
    if tpc is not None:
        # threadpool_limits applies on construction; keeping the object is only bookkeeping
        _PINNED['limits'] = tpc.threadpool_limits(limits=n_threads)
    else:
        for _, put in _bundled_openblas_controls():
            put(n_threads)
    _PINNED['n'] = n_threads
