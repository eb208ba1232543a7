"""The machinery under the method: compiled loops and the frame-parallel map.

* `analysis.lib.kernels`: the fast path's loops, C (``_kernels*.c``, built at
  install) or numba (``_kernels_numba.py``, the fallback), equal bit for bit;
* `analysis.lib.selftest`: runs every kernel once (``make setup`` prints it);
* `analysis.lib.parallel`: one function over many frames, serial, in processes or on Dask;
* `analysis.lib.readonly`: the read-only views both result types hand out.
"""
