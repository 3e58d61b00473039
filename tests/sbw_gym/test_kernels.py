"""The compiled kernels' cache: its key covers every module they inline from, and a fresh process finds them in it."""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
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


def _compiled_functions(module) -> list[Dispatcher]:
    return [value for value in vars(module).values() if isinstance(value, Dispatcher)]


def test_no_kernel_closes_over_another_compiled_function():
    # numba pickles closure values into the cache key, a compiled function with an identity new in every process:
    # a kernel that closed over one would be compiled again by every run. They call each other as module globals.
    import baselines.lqr as lqr
    import baselines.scheduled_lqr as scheduled

    for module in (kernels, lqr, scheduled):
        for function in _compiled_functions(module):
            cells = function.py_func.__closure__ or ()
            assert all(isinstance(cell.cell_contents, int) for cell in cells), function.py_func.__qualname__


def test_the_step_is_compiled_once_and_called_by_every_kernel():
    # the control step's source lives in one compiled function; each kernel reaches it by its global name
    step = kernels._advance_rows.py_func
    assert "push_command" in step.__code__.co_names
    for function in kernels._KERNELS[1:]:
        assert "push_command" not in function.py_func.__code__.co_names, function.py_func.__qualname__
    callers = {
        f.py_func.__name__
        for f in kernels._KERNELS
        if {"_advance_rows", "held_step"} & set(f.py_func.__code__.co_names)
    }
    assert callers == {"held_step", "advance", "advance_parallel", "advance_held", "advance_feedback"}


_MODULE = """
from numba import njit


@njit(cache=True)
def twice(x):
    return 2 * x + {offset}
"""

_CHECK = """
import sys
sys.path.insert(0, {folder!r})
import cachedmod
from sbw_gym.kernels import cached
before = cached(cachedmod.twice)
value = cachedmod.twice(3)
print(before, value, sum(cachedmod.twice.stats.cache_hits.values()))
"""


def _fresh_process(folder, cache) -> list[str]:
    environment = {**os.environ, "NUMBA_CACHE_DIR": str(cache)}
    command = [sys.executable, "-c", _CHECK.format(folder=str(folder))]
    run = subprocess.run(command, capture_output=True, text=True, env=environment, check=True)
    return run.stdout.split()


def test_cached_tells_what_numbas_cache_will_load_in_a_fresh_process(tmp_path):
    # the answer must agree with numba's own: a cache hit in the next process, none after the source is edited
    folder, cache = tmp_path / "src", tmp_path / "cache"
    folder.mkdir()
    source = folder / "cachedmod.py"
    source.write_text(_MODULE.format(offset=0))
    assert _fresh_process(folder, cache) == ["False", "6", "0"]  # compiled, and written to the cache
    assert _fresh_process(folder, cache) == ["True", "6", "1"]  # loaded from it
    source.write_text(_MODULE.format(offset=10))  # numba's stamp of the file changes: the entry is stale
    assert _fresh_process(folder, cache) == ["False", "16", "0"]


def test_uncached_names_the_kernels_a_first_call_would_compile():
    assert set(kernels.uncached()) <= {f.py_func.__name__ for f in kernels._KERNELS}
    kernels.take_actions(np.zeros(1), np.zeros(1))  # compiled now, in this process if not before
    assert "take_actions" not in kernels.uncached()
    assert kernels.uncached([len]) == ()  # not a compiled function: not counted
    assert not kernels.cached(len)


def _specializations(function: Dispatcher) -> set:
    """The signatures of ``function`` compiled in this process or held in numba's cache for its current source."""
    cache = function._cache
    _, magic, code = cache._index_key(None, function.targetctx.codegen())
    index = cache._cache_file._load_index()
    stored = {key[0] for key in index if isinstance(key, tuple) and key[1:] == (magic, code)}
    return stored | {tuple(signature) for signature in function.signatures}


def test_every_kernel_calls_the_one_specialization_of_the_step():
    # a second signature of the step (a literal row index, say) would compile the whole step once more; the kernels
    # may come from numba's cache, so what it holds counts beside what this process compiled
    from sbw_gym.vector_env import SteerByWireVectorEnv

    env = SteerByWireVectorEnv(num_envs=2, max_episode_steps=5)
    env.reset(seed=[0, 1])
    env.step(np.zeros((2, 1), dtype=np.float32))
    env.step_held(np.zeros(2), 3)
    assert len(_specializations(kernels._advance_rows)) == 1
    assert len(_specializations(kernels.held_step)) == 1
