"""Batch planning at scale: many queries on a Dask cluster, results in a Parquet store.

* :func:`read_queries` reads MovingAI ``.scen`` files and CSV ``map,sx,sy,gx,gy[,radius]``
  files into :class:`Query` values (:mod:`prfplan.batch.queries`);
* :func:`run_batch` plans the queries not yet stored on a ``LocalCluster`` of N worker
  processes or an existing scheduler (:mod:`prfplan.batch.runner`), each worker loading
  each map once (:mod:`prfplan.batch.worker`), and writes one whole Parquet part per
  finished chunk (:mod:`prfplan.batch.store`): an interrupted run resumes where it stopped;
* :func:`summarize` gives per-map success rate, length / optimum and plan time
  (:mod:`prfplan.batch.summary`), :func:`~prfplan.batch.plot.distribution_figure` their
  picture.

Dask and pyarrow (the ``batch`` extra) are imported only when a run starts or a store is
read; importing this package costs neither.  See ``docs/BATCH.md``.
"""

from prfplan.batch.queries import Query, read_queries
from prfplan.batch.runner import BatchRun, run_batch
from prfplan.batch.store import COLUMNS, ResultStore
from prfplan.batch.summary import MapSummary, format_summary, summarize, summary_csv
from prfplan.batch.worker import PlanSettings

__all__ = [
    "COLUMNS",
    "BatchRun",
    "MapSummary",
    "PlanSettings",
    "Query",
    "ResultStore",
    "format_summary",
    "read_queries",
    "run_batch",
    "summarize",
    "summary_csv",
]
