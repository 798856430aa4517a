"""A run directory and what it holds, read and written by training and evaluation alike.

``config.yaml`` (the composed config the run started with, which every later command reloads
rather than today's ``conf/``), ``overrides.yaml``, ``checkpoints/`` (``step_<N>.pt``,
``last.pt`` with ``replay/``, ``best.pt``), ``metrics.parquet`` and what the trackers add.
``train`` writes runs and ``evaluation`` reads them; neither imports the other for it.
"""
