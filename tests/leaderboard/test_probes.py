"""The first-run notice: a run that will compile kernels says so before it does, a warm one says nothing."""

from __future__ import annotations

import importlib
import re

from leaderboard.probes import COMPILE_SECONDS, compile_notice

_POLICY = """
import numpy as np
from numba import njit


@njit(cache=True)
def act(x):
    return 0.0 * x


class _Zero:
    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        return np.zeros((len(observation), 1)), None


def factory(env):
    return _Zero()
"""


def _count(notice: str | None) -> int:
    return 0 if notice is None else int(re.match(r"compiling (\d+) kernels", notice).group(1))


def test_a_policys_uncompiled_kernel_is_announced_until_it_is_compiled(tmp_path, monkeypatch):
    # the policy's module is new (its numba cache empty): its kernel counts until this process compiles it
    (tmp_path / "fresh_policy_with_kernel.py").write_text(_POLICY)
    monkeypatch.syspath_prepend(str(tmp_path))
    policies = {"mine": "fresh_policy_with_kernel:factory"}
    before = compile_notice(policies)
    assert before is not None and "first run only" in before
    assert f"about {COMPILE_SECONDS * _count(before):.0f} s" in before or "min" in before
    importlib.import_module("fresh_policy_with_kernel").act(1.0)
    assert _count(compile_notice(policies)) == _count(before) - 1


def test_a_factory_that_cannot_be_imported_is_left_to_its_probe():
    assert _count(compile_notice({"gone": "no_such_module_anywhere:factory"})) >= 0  # no exception
