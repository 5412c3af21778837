# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""Keep scipy's own BLAS on one thread while numpy's BLAS runs the large image products.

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

__all__ = ['scipy_blas_single_threaded']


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
