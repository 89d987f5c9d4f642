"""The step's parallel kernels, each compiled twice from one source: parallel, and a serial twin.

Numba compiles a ``parallel=True`` kernel several times slower than the same source without it
(its parfor passes), and on a first run that compilation is most of the wait; the parallel twins
step faster at any thread count, even one (Numba compiles a parallel loop's body as a function of
its own, which LLVM optimises better here; cause not isolated). So a run picks once, at its start
(``choose``), the serial twins when it is too short to pay back the parallel twins' compilation
on its thread count (``payback_s``), the parallel ones otherwise (benchmarks/threads.txt,
cold_start.txt). The choice depends on the case and the thread count only, not on what the cache
holds: the same run takes the same path on every machine. In the serial twin ``prange`` is
``range``; every kernel's loop writes only its own particle's entries, so both give the same
numbers, bit for bit except pass 2 (``rates``), whose fused sums LLVM contracts differently under
fastmath: the same rates to round-off (tests/solver/test_threads.py).
"""

from __future__ import annotations

import contextlib
import os
import types

import numba
from numba import njit

# benchmarks/threads.txt: the parallel twins of one shock step compile 12.1-13.5 s slower than
# the serial ones; they step at least 1.16 x (one thread) and 1.5 x (two or more) faster; a
# serial twin's RK4 particle-step takes 3.1-4.6 us on one core (more for small models).
COMPILE_EXTRA_S = 13.0
SPEED_UP = {1: 1.16, 2: 1.5}
SERIAL_STEP_S = 3.5e-6

_parallel = True  # which twin a call of a Twin runs; set by ``use``
TWINS: list[Twin] = []  # every Twin made, in the order of their modules' import


class Twin:
    """A kernel compiled parallel (``.parallel``) and serial (``.serial``) from one source; a
    call runs the twin that ``use`` set. The serial twin is a copy of the function under its own
    qualified name, so that Numba caches it in a file of its own (the cache key holds no
    compile flags)."""

    def __init__(self, py_func, options: dict):
        self.parallel = njit(cache=True, parallel=True, **options)(py_func)
        twin = types.FunctionType(py_func.__code__, py_func.__globals__, py_func.__name__, py_func.__defaults__,
                                  py_func.__closure__)
        twin.__qualname__ = f"{py_func.__qualname__}_serial"
        twin.__doc__ = py_func.__doc__
        # Numba compiles a parallel loop's body with NumPy's error model (a division by zero gives
        # inf, not an exception): the twin does too, for the same numbers
        self.serial = njit(cache=True, error_model="numpy", **options)(twin)
        self.__doc__, self.__name__, self.__qualname__ = py_func.__doc__, py_func.__name__, py_func.__qualname__
        self.__module__ = py_func.__module__
        TWINS.append(self)

    def __call__(self, *args):
        return (self.parallel if _parallel else self.serial)(*args)

    def cached(self, parallel: bool) -> bool:
        """Whether Numba's cache holds the parallel (True) or the serial twin (its index file)."""
        return os.path.exists((self.parallel if parallel else self.serial)._cache._cache_file._index_path)


def kernel(**options):
    """Decorator: ``@kernel(fastmath=FAST)`` in place of ``@njit(cache=True, parallel=True, ...)``."""
    return lambda py_func: Twin(py_func, options)


def payback_s(threads: int) -> float:
    """Seconds of serial stepping above which the parallel twins save more than their compilation
    costs: T (1 - 1/S) > COMPILE_EXTRA_S for the speed-up S on ``threads`` threads."""
    return COMPILE_EXTRA_S / (1.0 - 1.0 / SPEED_UP[min(threads, 2)])


def choose(model) -> bool:
    """Whether a run of a built model uses the parallel twins: when its serial stepping would
    take longer than ``payback_s`` of Numba's thread count. That time is a rough lower bound,
    N steps x ``SERIAL_STEP_S`` x (RHS per step)/(RK4's) with N the fluid particles built and steps =
    t_end c_w/(C_CFL h), the water's sound speed c_w the least signal speed of the step rule
    (docs/method.md §10): no fast tier is run for the choice, and a run resumed from a
    checkpoint takes the same path as the run it continues."""
    from solver.cost import RHS_PER_STEP

    case = model.case
    steps = case.time.t_end * model.sponge["c"] / (case.time.cfl * model.h)
    rhs = RHS_PER_STEP[case.integrator()] / RHS_PER_STEP["rk4"]
    return not model.info["n_fluid"] * steps * SERIAL_STEP_S * rhs < payback_s(numba.get_num_threads())


@contextlib.contextmanager
def use(parallel: bool):
    """Run the block with the parallel (True) or the serial twins; the previous choice after it."""
    global _parallel
    before, _parallel = _parallel, parallel
    try:
        yield
    finally:
        _parallel = before
