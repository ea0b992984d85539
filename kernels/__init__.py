"""Numba kernels of the six-wheel skid-steer model: pure computation on float64 arrays.

Units throughout are the thesis's: inch, lbm, lbf, second, radian.

Numba's on-disk cache keys a function on its own file only, so a change in a jitted
callee defined in another file would load a stale kernel (numba issues 1833, 9483).
Unless NUMBA_CACHE_DIR is set, the cache therefore lives in a folder named after a
hash of every source file of this package.
"""

import hashlib
import os
from pathlib import Path

import numba


def _sources_digest():
    digest = hashlib.sha256()
    root = Path(__file__).parent
    for path in sorted(root.rglob("*.py")):
        if path.name.startswith("reference"):  # plain NumPy, nothing jitted
            continue
        digest.update(str(path.relative_to(root)).encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()[:16]


SOURCES_DIGEST = _sources_digest()

if not os.environ.get("NUMBA_CACHE_DIR"):
    _cache_root = Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache"))
    numba.config.CACHE_DIR = str(_cache_root / "rollover-sweeper" / f"numba-{SOURCES_DIGEST}")


def _prefer_512_bit_vectors():
    """Let LLVM use 512-bit vectors on AVX-512 hosts (it prefers 256-bit by default).

    The lane loops run about 20% faster with them on this project's machines. Nothing
    changes on a host without AVX-512, or when the user sets NUMBA_CPU_NAME or
    NUMBA_CPU_FEATURES. Must run before the first compilation in the process.
    """
    if os.environ.get("NUMBA_CPU_NAME") or os.environ.get("NUMBA_CPU_FEATURES"):
        return
    import llvmlite.binding as llvm

    features = llvm.get_host_cpu_features()
    if not features.get("avx512f", False):
        return
    numba.config.CPU_NAME = llvm.get_host_cpu_name()
    numba.config.CPU_FEATURES = features.flatten() + ",-prefer-256-bit"


_prefer_512_bit_vectors()
