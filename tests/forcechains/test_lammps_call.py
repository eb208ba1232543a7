"""`forcechains.lammps()`: a LAMMPS instance from Python in one call, the wheel's MPI found (issue 19)."""

import importlib.util
import subprocess
import sys

import pytest

import forcechains

ONE_CALL = """
import sys
import forcechains
assert "lammps" not in sys.modules and "workflow" not in sys.modules  # import forcechains stays light
lmp = forcechains.lammps(cmdargs=["-screen", "none", "-log", "none"])
lmp.command("units si")
print(lmp.version())
lmp.close()
"""


@pytest.mark.engine("lammps")
def test_one_call_starts_lammps_in_a_fresh_interpreter():
    done = subprocess.run([sys.executable, "-c", ONE_CALL], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert int(done.stdout.split()[-1]) >= 20240829  # the version, as a date: lammps>=2024.8


def test_without_the_sim_extra_the_error_says_what_to_install(monkeypatch):
    find_spec = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec", lambda name, *args: None if name == "lammps" else find_spec(name, *args))
    with pytest.raises(ImportError, match=r"pip install 'forcechains\[sim\]'"):
        forcechains.lammps()
