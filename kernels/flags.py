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

Neither builds a C-callable wrapper (``no_cfunc_wrapper``): the kernels are called from
Python or from each other, never through a C function pointer, so building one is
compile time spent for nothing.

Both compile with ``kernels.compiler.KernelCompiler``: Numba's pipeline, with the
layout's row arithmetic folded to constants before typing (a shorter cold start, the
same machine code).
"""

from .compiler import KernelCompiler

_COMMON = {"error_model": "numpy", "no_cfunc_wrapper": True, "pipeline_class": KernelCompiler}
FAST = {**_COMMON, "fastmath": {"contract", "nnan", "ninf"}}
EXACT = {**_COMMON, "fastmath": {"contract"}}
