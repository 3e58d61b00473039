"""A batch of identical single-input single-output discrete filters, stepped as arrays.

Every controller here is designed in continuous time, discretized once with
``ct.sample_system`` and run as the plain recurrence

    y_k = C x_k + D u_k,    x_{k+1} = A x_k + B u_k

on a batch of N states (one row per env), so the vector env pays the Python
overhead once per step for all its envs.
"""

from __future__ import annotations

from dataclasses import dataclass

import control as ct
import numpy as np

__all__ = ["DiscreteFilter", "float32_rounded", "row_products"]


def float32_rounded(values: object) -> np.ndarray:
    """``values`` rounded to the nearest float32 and kept as float64: a design the same on every CPU.

    A design computed with BLAS and LAPACK (a Riccati equation's gain, a matrix
    power) differs in its last bits from one CPU to another, since the
    libraries pick their kernels, and so their order of summation, by the
    instruction set; a closed loop over stick-slip friction grows those bits
    into scores that differ at 1e-6 (relative, measured for the LQRs under
    OpenBLAS's kernels for another core: ``research/cpu/``). Rounded to float32
    (a relative step of 6e-8, far above those last bits and far below what moves
    a controller), the design is the same on every CPU but for a chance of
    about 1e-8 per entry. Not for a transfer function's polynomial
    coefficients, whose repeated roots float32 would move: only for gains and
    matrices of physical states.
    """
    return np.asarray(values, dtype=np.float64).astype(np.float32).astype(np.float64)


def row_products(x: np.ndarray, matrix: np.ndarray) -> np.ndarray:
    """``x @ matrix.T`` row by row, with the same summation order whatever the batch size.

    BLAS picks kernels by the batch size, so ``x @ M.T`` can differ in the
    last bit between a batch of one and a batch of many; an elementwise
    product summed along the last axis does not, so a batch is exactly the
    envs run one by one.
    """
    return (x[:, None, :] * matrix[None, :, :]).sum(axis=-1)


@dataclass(frozen=True)
class DiscreteFilter:
    """The matrices of a discrete SISO state-space filter.

    Examples
    --------
    >>> f = DiscreteFilter.from_system(ct.tf([1.0], [1.0, -0.5], 1.0))  # y_k = 0.5 y_{k-1} + u_{k-1}
    >>> x = f.initial_state()[None, :]
    >>> [float(f.step(x, np.array([1.0]))[0]) for _ in range(3)]
    [0.0, 1.0, 1.5]
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: float
    dt: float

    @classmethod
    def from_system(cls, system: ct.LTI) -> DiscreteFilter:
        """The filter realizing a discrete python-control system (transfer function or state space)."""
        if not system.isdtime(strict=True):
            raise ValueError("system must be discrete-time (discretize it with ct.sample_system first)")
        if system.ninputs != 1 or system.noutputs != 1:
            raise ValueError(f"system must be SISO, got {system.ninputs} inputs and {system.noutputs} outputs")
        ss = ct.ss(system)
        A, B, C, D = (np.asarray(m, dtype=float) for m in ct.ssdata(ss))
        return cls(A, B[:, 0].copy(), C[0].copy(), float(D[0, 0]), float(system.dt))

    @property
    def order(self) -> int:
        """Number of states."""
        return self.A.shape[0]

    def initial_state(self) -> np.ndarray:
        """The zero state of one filter, shape (order,)."""
        return np.zeros(self.order)

    def output(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """y_k for a batch: ``x`` (N, order), ``u`` (N,)."""
        return (x * self.C).sum(axis=-1) + self.D * u

    def advance(self, x: np.ndarray, u: np.ndarray) -> None:
        """x_{k+1} = A x_k + B u_k, in place."""
        x[...] = row_products(x, self.A) + u[:, None] * self.B

    def step(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """Output y_k and advance the state in place."""
        y = self.output(x, u)
        self.advance(x, u)
        return y
