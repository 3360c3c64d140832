"""Suites and Monte Carlo sweeps: many runs of varied scenarios, one statistical verdict.

``spec.load(path)`` reads a sweep file, ``plan.expand(sweep)`` resolves its runs,
``runner.run_sweep(sweep, SweepOptions(...))`` runs them on a local process pool or a
Dask cluster (``engines``) and writes sweep.json, runs.csv, junit.xml and report.html.
"""
