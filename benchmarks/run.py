"""`make bench`: run every benchmark and print (and save) one Markdown report."""

from __future__ import annotations

import platform
import time
from pathlib import Path

from benchmarks import analysis_bench

OUTPUT = Path("build/bench.md")


def main() -> None:
    started = time.strftime("%Y-%m-%d %H:%M:%S")
    lines = [f"# Benchmarks, {started}, {platform.node()} ({platform.processor() or platform.machine()})", ""]
    lines += analysis_bench.run()
    OUTPUT.parent.mkdir(exist_ok=True)
    OUTPUT.write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    print(f"\nwritten to {OUTPUT}")


if __name__ == "__main__":
    main()
