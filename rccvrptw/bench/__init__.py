"""Benchmark studies: plain functions from cases to pandas DataFrames (no argparse here).

:mod:`~rccvrptw.bench.paper` (the seed paper's scalability study), :mod:`~rccvrptw.bench.hgs`
(HGS against proven optima and OR-Tools), :mod:`~rccvrptw.bench.scale` (HGS from 100 to 2000
customers against OR-Tools), :mod:`~rccvrptw.bench.robustness` (the price of
robustness, simulated); instances from :mod:`~rccvrptw.bench.generate` and the bundled files
of :mod:`~rccvrptw.bench.instances`; incremental, resumable CSVs by
:mod:`~rccvrptw.bench.results`. Every study is a list of cases run by
:mod:`~rccvrptw.bench.sweep` in this process, on local worker processes or on a Dask cluster.
The ``rccvrptw bench`` command lines are in ``rccvrptw.cli``.
"""
