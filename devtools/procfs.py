"""The resident memory of this process from Linux' /proc: what every memory probe of the benchmarks and tests reads."""

from __future__ import annotations


def status(key: str) -> int:
    """A size of ``/proc/self/status`` in bytes: ``VmRSS:`` (now), ``VmHWM:`` (the peak)."""
    with open("/proc/self/status") as stream:
        for line in stream:
            if line.startswith(key):
                return int(line.split()[1]) * 1024
    raise KeyError(key)


def reset_peak() -> None:
    """Bring the peak (``VmHWM``) back to the current size (``/proc/self/clear_refs``)."""
    with open("/proc/self/clear_refs", "w") as stream:
        stream.write("5")
