"""Arithmetic whose bits do not depend on the CPU's SIMD level.

numpy dispatches reductions, matrix products and vectorised transcendentals by the CPU's
SIMD width, and OpenBLAS picks its kernels by core type, so ``a @ b``, ``x.sum()``,
``np.sin(x)`` or ``np.linalg.inv(a)`` can differ in the last bits between an AVX2 laptop and
an AVX-512 server. Elementwise ``+ − × ÷`` and ``sqrt`` are exact IEEE operations at any
width. Everything result-affecting is built from those, from Python floats, and from glibc's
libm through the ``math`` module, which is the same on every x86-64 CPU with FMA (the
project's stated scope, docs/reproducibility.md).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np

Matrix = list[list[float]]


def libm(function: Callable[..., float], *arrays) -> np.ndarray:
    """Apply a ``math`` function elementwise (broadcasting), in a fixed order, via libm."""
    parts = np.broadcast_arrays(*[np.asarray(a, dtype=float) for a in arrays])
    shape = parts[0].shape
    flat = [p.reshape(-1).tolist() for p in parts]
    return np.array([function(*v) for v in zip(*flat)], dtype=float).reshape(shape)


def fsum(values) -> float:
    """The correctly rounded sum of ``values`` (independent of order and SIMD level)."""
    return math.fsum(float(v) for v in np.asarray(values, dtype=float).reshape(-1))


def mean(values) -> float:
    """The mean of ``values`` from the correctly rounded sum (NaN for none)."""
    flat = np.asarray(values, dtype=float).reshape(-1)
    return fsum(flat) / flat.size if flat.size else math.nan


def matmul(a: Sequence[Sequence[float]], b: Sequence[Sequence[float]]) -> Matrix:
    """The product of two small matrices (lists of rows), summed left to right."""
    columns = list(zip(*b))
    out = []
    for row in a:
        line = []
        for col in columns:
            total = 0.0
            for x, y in zip(row, col):
                total += x * y
            line.append(total)
        out.append(line)
    return out


def transpose(a: Sequence[Sequence[float]]) -> Matrix:
    """The transpose of a small matrix."""
    return [list(col) for col in zip(*a)]


def add(a: Sequence[Sequence[float]], b: Sequence[Sequence[float]],
        scale: float = 1.0) -> Matrix:
    """``a + scale · b`` for small matrices."""
    return [[x + scale * y for x, y in zip(ra, rb)] for ra, rb in zip(a, b)]


def identity(n: int) -> Matrix:
    """The n × n identity."""
    return [[1.0 if i == j else 0.0 for j in range(n)] for i in range(n)]


def inverse(a: Sequence[Sequence[float]]) -> Matrix:
    """The inverse of a small square matrix by Gauss–Jordan with partial pivoting."""
    n = len(a)
    work = [list(map(float, row)) + identity(n)[i] for i, row in enumerate(a)]
    for col in range(n):
        pivot = max(range(col, n), key=lambda r: abs(work[r][col]))
        if work[pivot][col] == 0.0:
            raise ValueError("fixed_order.inverse: the matrix is singular")
        work[col], work[pivot] = work[pivot], work[col]
        p = work[col][col]
        work[col] = [v / p for v in work[col]]
        for r in range(n):
            if r != col and work[r][col] != 0.0:
                f = work[r][col]
                work[r] = [v - f * w for v, w in zip(work[r], work[col])]
    return [row[n:] for row in work]


def correlate(signal: np.ndarray, weights: Sequence[float], count: int) -> np.ndarray:
    """``out[k] = Σ_j weights[j] · signal[k + j]`` for k < count, summed in j order.

    Elementwise numpy over k, one weight at a time: vectorised, yet the same bits at any
    SIMD width (unlike ``sliding_window_view(...) @ weights``, a BLAS product).
    """
    x = np.asarray(signal, dtype=float)
    if x.shape[0] < count + len(weights) - 1:
        raise ValueError(f"correlate: signal of {x.shape[0]} samples is too short for "
                         f"{count} outputs of {len(weights)} weights")
    out = np.zeros(count)
    for j, w in enumerate(weights):
        out += float(w) * x[j:j + count]
    return out
