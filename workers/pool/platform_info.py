"""What machine a run ran on: the CPU and the SIMD level numpy and OpenBLAS dispatch to.

These are information in ``config.json``, never a reason to refuse a resume: results are the
same bits on every x86-64 CPU with AVX2 and FMA (docs/reproducibility.md).
"""

from __future__ import annotations

import os
import platform

DISPATCH_VARIABLES = ("NPY_DISABLE_CPU_FEATURES", "NPY_ENABLE_CPU_FEATURES",
                      "OPENBLAS_CORETYPE", "OPENBLAS_L2_SIZE")
"""Environment variables that change which kernels numpy and OpenBLAS run."""


def _numpy_cpu_tables() -> tuple[list, list, dict]:
    try:
        from numpy._core._multiarray_umath import (__cpu_baseline__, __cpu_dispatch__,
                                                   __cpu_features__)
    except ImportError:  # numpy < 2
        from numpy.core._multiarray_umath import (__cpu_baseline__, __cpu_dispatch__,
                                                  __cpu_features__)
    return list(__cpu_baseline__), list(__cpu_dispatch__), dict(__cpu_features__)


def cpu_model() -> str:
    """The CPU's model name (from /proc/cpuinfo on Linux)."""
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as handle:
            for line in handle:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def numpy_simd() -> dict:
    """numpy's SIMD baseline and the dispatch targets active in this process."""
    baseline, dispatch, features = _numpy_cpu_tables()
    return {"baseline": baseline, "active": [f for f in dispatch if features.get(f)]}


def platform_info() -> dict:
    """CPU model, numpy SIMD level and the dispatch variables of this process."""
    return {"cpu_model": cpu_model(), "machine": platform.machine(),
            "numpy_simd": numpy_simd(),
            "dispatch_env": {k: os.environ[k] for k in DISPATCH_VARIABLES if k in os.environ}}


def lowered_dispatch_env() -> dict:
    """Environment variables that lower numpy and OpenBLAS below this CPU's native level.

    numpy: every active dispatch target above AVX2 (the AVX-512 groups) is disabled; on a CPU
    without AVX-512, every target above the baseline. OpenBLAS: an older core type (Haswell
    below AVX-512, else Sandybridge).
    """
    active = numpy_simd()["active"]
    above_avx2 = [f for f in active if f.startswith("AVX512") or f == "X86_V4"]
    disabled = above_avx2 or active
    return {"NPY_DISABLE_CPU_FEATURES": " ".join(disabled),
            "OPENBLAS_CORETYPE": "Haswell" if above_avx2 else "Sandybridge"}
