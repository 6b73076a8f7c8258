"""Sweeps: a sweep file (spec), its cases (cases, random_cases), one run in a worker
(worker), the results journal (journal), the Dask runner (runner) and the report (report).
"""
