"""Runs: the run folder's layout and files (`folder`, a foreign code's run: `foreign`), the batch analysis of
every snapshot (`runner`), a run's chains through time (`tracks`), two runs or analyses side by side
(`compare`) and against a reference run (`accuracy`).
"""
