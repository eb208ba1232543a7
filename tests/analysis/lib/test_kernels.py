"""The compiled kernels: built where a C compiler is, and bit for bit the numba ones (`devtools.kernels_check`)."""

import os
import shutil
import sysconfig

import pytest

from analysis.lib import kernels
from analysis.lib.selftest import describe


@pytest.mark.skipif(shutil.which(sysconfig.get_config_var("CC").split()[0]) is None and not os.environ.get("CI"),
                    reason="no C compiler: the numba fallback is in use")
def test_the_c_kernels_are_in_use():
    """`make setup` builds analysis/lib/_kernels*.c wherever a compiler is (CI has one): a failed build must not pass unseen."""
    assert kernels.BACKEND == "c", describe()


def test_c_and_numba_kernels_are_identical_bit_for_bit(capsys):
    kernels_check = pytest.importorskip("devtools.kernels_check")
    if kernels.BACKEND != "c":
        pytest.skip("the C kernels are not built")
    assert kernels_check.main(["--examples", "30"]) == 0
    assert "identical" in capsys.readouterr().out
