"""`make bench`: run every benchmark and print (and save) one Markdown report.

BENCH_SCENE=inputs/punch-default.toml make bench times the workflow on the
default scene (about 20 minutes) instead of the tiny one, whose fixed
start-up costs dominate.
"""

from __future__ import annotations

import os
import platform
import time
from pathlib import Path

from benchmarks import analysis_bench, workflow_bench

OUTPUT = Path("build/bench.md")


def main() -> None:
    started = time.strftime("%Y-%m-%d %H:%M:%S")
    lines = [f"# Benchmarks, {started}, {platform.node()} ({platform.processor() or platform.machine()})", ""]
    lines += analysis_bench.run()
    lines += [""] + workflow_bench.run(Path(os.environ.get("BENCH_SCENE", "inputs/punch-tiny.toml")))
    OUTPUT.parent.mkdir(exist_ok=True)
    OUTPUT.write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    print(f"\nwritten to {OUTPUT}")


if __name__ == "__main__":
    main()
