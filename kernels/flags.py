"""Compilation flags of the kernels.

``FAST``: the hot lane loops. FMA contraction, and ``nnan``/``ninf`` (LLVM may assume
no NaN or infinity), which lets it turn the listing's ``min``/``sign`` selects into
vector min/max and blends: about 20% more rollouts/s on this project's machines. No
``reassoc``/``arcp``/``nsz``/``afn``: the operation order, hence the rounding, stays
the listing's, and they gained nothing when measured. Under ``nnan``/``ninf`` an
``x != x`` test is deleted, so no FAST code tests for NaN: event times start at
``layout.NOT_YET`` (not NaN), and the divergence check looks at the exponent bits
(``kernels.integrators.non_finite``).

``EXACT``: code that must see NaN and infinity as they are (a lane's initialization
and its summary), never inlined into FAST code at the Numba level.

Both compile with ``kernels.compiler.KernelCompiler``: Numba's pipeline, with the
layout's row arithmetic folded to constants before typing (a shorter cold start, the
same machine code).
"""

from .compiler import KernelCompiler

FAST = {"error_model": "numpy", "fastmath": {"contract", "nnan", "ninf"}, "pipeline_class": KernelCompiler}
EXACT = {"error_model": "numpy", "fastmath": {"contract"}, "pipeline_class": KernelCompiler}
