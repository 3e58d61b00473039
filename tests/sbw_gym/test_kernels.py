"""The compiled kernels' cache key: it covers every module whose compiled helpers they inline."""

from __future__ import annotations

from numba.core.dispatcher import Dispatcher

from sbw_gym import kernels


def test_the_cache_key_covers_every_module_the_kernels_inline_from():
    # numba's cache checks only kernels.py; a helper or constant from a module left out would be loaded stale
    inlined = {value.py_func.__module__ for value in vars(kernels).values() if isinstance(value, Dispatcher)}
    covered = {module.__name__ for module in kernels._INLINED} | {kernels.__name__}
    assert {"sbw_gym.delay", "sbw_gym.feedback", "sbw_gym.plant", "sbw_gym.state"} <= inlined <= covered


def test_a_controller_hold_that_inlines_the_step_is_keyed_on_all_of_it():
    # baselines.lqr's hold inlines held_step; numba checks only lqr.py, so the key must move with every source
    # the step is made of, kernels.py included
    import baselines.lqr as lqr

    inlined = {value.py_func.__module__ for value in vars(lqr).values() if isinstance(value, Dispatcher)}
    covered = {module.__name__ for module in kernels._INLINED} | {kernels.__name__, lqr.__name__}
    assert "sbw_gym.kernels" in inlined and inlined <= covered | {"baselines.lqr"}
    assert lqr._lqr_hold.py_func.__closure__[0].cell_contents == kernels.held_step_fingerprint()


def test_the_scheduled_lqr_hold_is_keyed_on_the_step_and_the_lqr_rows_it_inlines():
    # baselines.scheduled_lqr's hold inlines held_step and baselines.lqr's row helpers (measure_row, act_row)
    import baselines.lqr as lqr
    import baselines.scheduled_lqr as scheduled

    inlined = {value.py_func.__module__ for value in vars(scheduled).values() if isinstance(value, Dispatcher)}
    covered = {module.__name__ for module in kernels._INLINED} | {kernels.__name__, lqr.__name__}
    assert {"sbw_gym.kernels", "baselines.lqr"} <= inlined <= covered | {scheduled.__name__}
    key = scheduled._scheduled_hold.py_func.__closure__[0].cell_contents
    assert key == kernels.held_step_fingerprint(lqr) != kernels.held_step_fingerprint()
