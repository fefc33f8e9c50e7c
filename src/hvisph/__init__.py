"""hvisph: SPH + FE hydrocode and study toolkit for hypervelocity impact (HVI) on spacecraft shielding.

SI units inside (m, kg, s, Pa, K, J/kg); configuration keys carry their unit and are converted once
by :mod:`hvisph.config`.
"""

import os

# Numba's OpenMP/workqueue threads spin while they wait by default; on a busy 2-core machine that made
# 2 threads 2.3x slower than 1 (bench/profile_step.py). Passive waiting costs nothing when idle.
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

__version__ = "0.1.0"

# before any kernel is loaded: drop compiled kernels that an edit of another module made stale
from hvisph.kernel_cache import ensure_fresh  # noqa: E402

ensure_fresh()
