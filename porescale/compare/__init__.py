"""``porescale compare``: a matrix of run variants -> error against run time.

* :mod:`porescale.compare.matrix` reads a matrix file and expands it into run specifications;
* :mod:`porescale.compare.execute` runs them as Dask tasks (one run per task, own output folder,
  resumable, a dead worker costs only its own run);
* :mod:`porescale.compare.report` turns the rows into CSV, a Markdown table and a
  work-precision plot.
"""

from porescale.compare.matrix import Matrix, RunSpec, load_matrix

__all__ = ["Matrix", "RunSpec", "load_matrix"]
