"""The one compiled module, analysis.lib._kernels (KERNEL_SOURCES); everything else is in pyproject.toml.

`pip install` (and `make setup`) build it; `python setup.py build_ext --inplace`
rebuilds it beside the sources. It must equal the numba kernels bit for bit,
so the compiler may neither reassociate (no -ffast-math) nor fuse a multiply
and an add into one FMA (-ffp-contract=off): these flags come after any
CFLAGS, so a user's -ffast-math or -march=native cannot change the results.
The build is optional: without a C compiler the install still succeeds and
the analysis falls back to numba, with a warning (see analysis/lib/kernels.py).
"""

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext

EXACT_FLOATING_POINT = {
    "unix": ["-ffp-contract=off", "-fno-fast-math", "-fno-math-errno"],  # gcc, clang
    "mingw32": ["-ffp-contract=off", "-fno-fast-math", "-fno-math-errno"],
    "msvc": ["/fp:precise", "/fp:contract-"],
}


KERNEL_SOURCES = [
    "analysis/lib/_kernels.c",  # the module: its method table and init
    "analysis/lib/_kernels_call.c",  # the buffers and the one table-driven wrapper
    "analysis/lib/_kernels_stress.c",  # eq. (1), eqs. (2)-(4)
    "analysis/lib/_kernels_links.c",  # eq. (5)'s sum, eqs. (6)-(7)
    "analysis/lib/_kernels_walks.c",  # Section V: link sorting, walks
]
"""The translation units of the one extension; each includes analysis/lib/_kernels.h (see there)."""


class BuildExt(build_ext):
    def build_extensions(self):
        flags = EXACT_FLOATING_POINT.get(self.compiler.compiler_type, [])
        for extension in self.extensions:
            extension.extra_compile_args = [*extension.extra_compile_args, *flags]
        super().build_extensions()


setup(
    ext_modules=[
        # depends: rebuilt when the header changes, and the header is in the sdist (no MANIFEST.in needed)
        Extension("analysis.lib._kernels", KERNEL_SOURCES, depends=["analysis/lib/_kernels.h"], optional=True),
    ],
    cmdclass={"build_ext": BuildExt},
)
