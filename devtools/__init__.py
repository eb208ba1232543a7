"""Developer tools, outside the library and outside the tests: run from the checkout's root.

* ``python -m devtools.same_outputs make A`` / ``diff A B``: a refactor's outputs, byte for byte, before and after;
* ``python -m devtools.kernels_check``: the C kernels against the numba ones, bit for bit;
* `devtools.dumps`: large LIGGGHTS dumps of `analysis.testing.synthetic_packing`, cached (benchmarks, memory tests);
* `devtools.procfs`: a process' memory from ``/proc`` (peak resident set), for the memory tests and benchmarks.
"""
