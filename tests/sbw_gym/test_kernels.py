"""The compiled kernels' cache key: it covers every module whose compiled helpers they inline."""

from __future__ import annotations

from numba.core.dispatcher import Dispatcher

from sbw_gym import kernels


def test_the_cache_key_covers_every_module_the_kernels_inline_from():
    # numba's cache checks only kernels.py; a helper or constant from a module left out would be loaded stale
    inlined = {value.py_func.__module__ for value in vars(kernels).values() if isinstance(value, Dispatcher)}
    covered = {module.__name__ for module in kernels._INLINED} | {kernels.__name__}
    assert {"sbw_gym.delay", "sbw_gym.feedback", "sbw_gym.plant", "sbw_gym.state"} <= inlined <= covered
