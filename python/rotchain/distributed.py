"""Atlases beyond one machine: the sweep split into chunks that Dask workers compute, each
with the Rust sweep, into a directory of chunk files that survives crashes.

The grid's points, in the atlas's flat order, are cut into chunks of ``chunk`` points.
Chunk ``k`` becomes the file ``chunk-<k>.npz`` in the store, written whole or not at all
(a temporary file renamed into place). A chunk whose file exists is done: a rerun after a
crash, or after a worker was lost, computes only the others. Dask itself reschedules the
tasks of a worker that dies. The merged atlas holds exactly what a single-machine sweep of
the same grid holds: each point is computed alone, so neither the chunks nor the workers
change a bit of it.
"""

from __future__ import annotations

import json
import os
import pathlib
import tempfile
import time

import numpy as np

from .stability import Air, LumpedModel

#: What the store's ``grid.json`` must match for its chunks to be reused.
_STORE_FORMAT = "rotchain-atlas-chunks"


def _spec(model: LumpedModel) -> dict:
    """The model as plain data, rebuilt on each worker (the Rust objects do not pickle)."""
    ch = model.chain
    return {
        "chain": [ch.length, ch.density, ch.diameter, ch.g, ch.fixed_end],
        "links": model.links,
        "stiffness": model.stiffness,
        "air": None if model.air is None else [model.air.density, model.air.c_f, model.air.c_n],
        "equilibrium": model.equilibrium_kind,
    }


def _model(spec: dict) -> LumpedModel:
    from .chain import Chain

    air = None if spec["air"] is None else Air(*spec["air"])
    return LumpedModel(Chain(*spec["chain"]), links=spec["links"], stiffness=spec["stiffness"], air=air, equilibrium=spec["equilibrium"])


def _chunk_path(store: pathlib.Path, k: int) -> pathlib.Path:
    return store / f"chunk-{k:06d}.npz"


def _compute_chunk(spec: dict, axes, start: int, stop: int, options: dict, store: str, k: int) -> int:
    """One chunk, on a worker: the Rust sweep of flat points ``start:stop``, to its file."""
    model = _model(spec)
    grids = np.meshgrid(*(np.asarray(a) for a in axes), indexing="ij")
    L, T, C = (np.ascontiguousarray(g.ravel()[start:stop]) for g in grids)
    if options["converge"]:
        out = model._core.converged_sweep(L, T, C, options["rtol"], options["atol"], options["max_links"], options["lambda_rtol"],
                                          options["lambda_atol"], options["stable_below"], options["threads"])
    else:
        out = model._core.sweep(L, T, C, options["rtol"], options["atol"], options["threads"])
    target = _chunk_path(pathlib.Path(store), k)
    fd, tmp = tempfile.mkstemp(dir=store, prefix=f".{target.name}.", suffix=".part")
    try:
        with os.fdopen(fd, "wb") as fh:
            np.savez(fh, **out)
        os.replace(tmp, target)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    return k


def distributed_sweep(client, model: LumpedModel, Lbar, Tbar, c, store, chunk=20000, progress=True, converge=False, max_links=80,
                      lambda_rtol=0.05, lambda_atol=1e-3, threads=None, rtol=1e-10, atol=1e-12):
    """:func:`rotchain.sweep` of ``model`` on the grid ``Lbar x Tbar x c`` by the Dask
    cluster of ``client`` (a ``dask.distributed.Client``), in chunks of ``chunk`` points
    written to the directory ``store`` (created if needed; it must be reachable from every
    worker, as a shared file system is). Chunks already in the store are not recomputed,
    so a rerun after a crash picks up where the last run stopped; a store made for another
    grid or model is refused. ``threads`` bounds the threads of each task (default: all
    the worker's cores). Returns the merged :class:`~rotchain.Atlas`.
    """
    from dask.distributed import as_completed
    from tqdm.auto import tqdm

    from .atlas import STABILITY_TOLERANCE, Atlas
    from .chain import _count
    from .sweep import _axis, _metadata

    axes = [_axis("Lbar", Lbar, 0.0, np.inf), _axis("Tbar", Tbar, 0.0, np.inf), _axis("c", c, 0.0, 1.0)]
    chunk = _count("chunk", chunk, 1)
    if threads is not None:
        threads = _count("threads", threads, 1)
    if converge:
        max_links = _count("max_links", max_links, model.links)
    store = pathlib.Path(store)
    store.mkdir(parents=True, exist_ok=True)
    spec = _spec(model)
    options = {"converge": bool(converge), "max_links": int(max_links), "lambda_rtol": float(lambda_rtol), "lambda_atol": float(lambda_atol),
               "stable_below": STABILITY_TOLERANCE, "rtol": float(rtol), "atol": float(atol), "threads": threads}
    description = {"format": _STORE_FORMAT, "model": spec, "axes": [a.tolist() for a in axes], "chunk": chunk,
                   "options": {k: v for k, v in options.items() if k != "threads"}}
    grid_file = store / "grid.json"
    if grid_file.exists():
        if json.loads(grid_file.read_text()) != description:
            raise ValueError(f"store {str(store)!r} holds chunks of another grid or model; use an empty directory")
    else:
        grid_file.write_text(json.dumps(description))
    n = int(np.prod([a.size for a in axes]))
    count = -(-n // chunk)
    todo = [k for k in range(count) if not _chunk_path(store, k).exists()]
    started = time.perf_counter()
    axes_list = [a.tolist() for a in axes]
    # A task whose worker dies is rescheduled by Dask; retries cover tasks that fail with it.
    futures = [client.submit(_compute_chunk, spec, axes_list, k * chunk, min(n, (k + 1) * chunk), options, str(store), k, retries=3, pure=False)
               for k in todo]
    with tqdm(total=count, initial=count - len(todo), unit="chunk", disable=not progress, desc="sweep") as bar:
        for future in as_completed(futures):
            future.result()
            bar.update(1)
    parts = []
    for k in range(count):
        with np.load(_chunk_path(store, k)) as z:
            parts.append({name: z[name] for name in z.files})
    flat = {name: np.concatenate([p[name] for p in parts]) for name in parts[0]}
    shape = tuple(a.size for a in axes)
    metadata = _metadata(model, rtol, atol, time.perf_counter() - started, threads, None, converge, max_links, lambda_rtol, lambda_atol)
    metadata["distributed"] = {"chunks": count, "computed": len(todo), "workers": len(client.scheduler_info()["workers"])}
    return Atlas(*axes, {name: arr.reshape(shape) for name, arr in flat.items()}, metadata)
