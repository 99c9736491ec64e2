"""Ensembles beyond one machine: each run of an ensemble a task for a Dask cluster's
workers. A run depends on the ensemble's seed and its own index alone, so the cluster
gives the runs this machine gives; a task whose worker dies is run again by another, so a
lost worker loses no run."""

from __future__ import annotations

from typing import TYPE_CHECKING

from .ensemble_runs import EnsembleJob, run_share

if TYPE_CHECKING:
    from dask.distributed import Client

    from .._core import EnsembleRecord

#: How many times a run is tried again after its worker failed or died.
RETRIES = 3


def run_on_cluster(client: Client, job: EnsembleJob, runs: int, progress: bool = False) -> list[EnsembleRecord]:
    """The raw runs ``0 .. runs - 1`` of ``job``, one task each, computed by the workers of
    ``client``'s cluster (each run on one worker thread; the engine releases the GIL, so a
    worker's threads run at once), in index order."""
    from dask.distributed import as_completed
    from tqdm.auto import tqdm

    # Every worker holds the job (its trajectory is the bulk of it), so a lost worker
    # loses no copy that the other tasks need.
    shared = client.scatter(job, broadcast=True)
    futures = [client.submit(run_share, shared, [k], retries=RETRIES, pure=False) for k in range(runs)]
    with tqdm(total=runs, unit="run", disable=not progress, desc="ensemble") as bar:
        for _ in as_completed(futures):
            bar.update(1)
    return [record for future in futures for record in future.result()]
