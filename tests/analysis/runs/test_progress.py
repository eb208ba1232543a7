"""One progress bar per run of `ChainAnalysis.run`, whatever its batches (issue 19).

tqdm redraws a bar in place (``\\r``) and ends its line when the bar is
closed, so each line of stderr is one bar; its last state follows the last
``\\r``.
"""

import numpy as np
import pytest

from analysis.runs.runner import AnalysisOptions, ChainAnalysis, engine_frames
from analysis.testing import random_packing

STEPS = (0, 100, 200, 300, 400)


def bars(stderr: str) -> list[str]:
    """The final state of each progress bar in `stderr`."""
    return [line.rsplit("\r", 1)[-1] for line in stderr.split("\n") if "analyze" in line]  # not splitlines: it splits at \r


@pytest.mark.parametrize("workers", [1, 2])
@pytest.mark.parametrize("lazy", [True, False], ids=["lazy frames", "a list of frames"])
def test_a_batched_run_draws_one_bar_and_keeps_the_frame_order(lazy, workers, tmp_path, capsys):
    snapshots = [(step, random_packing(np.random.default_rng(k), 5, 5)) for k, step in enumerate(STEPS)]
    frames = engine_frames(iter(snapshots)) if lazy else list(engine_frames(snapshots))
    rows = ChainAnalysis(AnalysisOptions(), 1.0, tmp_path).run(frames, workers=workers, batch=2, progress=True)
    drawn = bars(capsys.readouterr().err)
    assert len(drawn) == 1, drawn
    bar = drawn[0]
    assert bar.startswith("analyze: ")
    assert (f"{len(STEPS)}frame [" if lazy else f"{len(STEPS)}/{len(STEPS)} [") in bar
    assert [row["timestep"] for row in rows] == list(STEPS)
    assert sorted(path.name for path in tmp_path.glob("step-*.json")) == sorted(f"step-{s}.json" for s in STEPS)


def test_no_bar_where_stderr_is_not_a_terminal(tmp_path, capsys):
    """By default the bar is drawn on a terminal only (pytest's captured stderr is none), as simulate's."""
    frames = list(engine_frames([(0, random_packing(np.random.default_rng(0), 5, 5))]))
    ChainAnalysis(AnalysisOptions(), 1.0, tmp_path).run(frames)
    assert bars(capsys.readouterr().err) == []
