"""Atlas files: HDF5 laid out as netCDF-4 (readable by xarray and netCDF tools), and npz.

Both hold the three axes, the variables with their units and descriptions, and the
metadata. Files are written to a temporary name beside the target and renamed into place,
so a crash never leaves a half-written file under the final name.
"""

from __future__ import annotations

import json
import os
import pathlib
import tempfile
import zipfile
from collections.abc import Iterable, Mapping
from typing import Any, NamedTuple, Protocol

import numpy as np
from numpy.typing import NDArray

from .._core import __version__
from .atlas_variables import ALL_VARIABLES, AXES, VARIABLES, described

FORMAT = "rotchain-atlas"
#: Bumped when the layout or the meaning of a field changes; files of other versions are
#: refused with the version that reads them. Version 2 records each atlas's link masses and,
#: for a converged atlas, where its lumped equilibria are pinned.
FORMAT_VERSION = 2
HDF5_SUFFIXES = (".h5", ".hdf5", ".nc")
#: Every suffix an atlas file may have.
SUFFIXES = (*HDF5_SUFFIXES, ".npz")


class Grid(Protocol):
    """What is written of an atlas (:class:`~rotchain.Atlas` is one)."""

    Lbar: NDArray[np.float64]
    Tbar: NDArray[np.float64]
    c: NDArray[np.float64]
    metadata: dict[str, Any]

    @property
    def data(self) -> dict[str, NDArray[Any]]: ...


class Contents(NamedTuple):
    """What an atlas file holds, in the order of :class:`~rotchain.Atlas`'s arguments."""

    Lbar: NDArray[np.float64]
    Tbar: NDArray[np.float64]
    c: NDArray[np.float64]
    data: dict[str, NDArray[Any]]
    metadata: dict[str, Any]


def flat_metadata(metadata: Mapping[str, Any]) -> dict[str, str | int | float]:
    """Metadata as file attributes: scalars and strings stay, the rest becomes JSON."""
    out: dict[str, str | int | float] = {}
    for key, value in metadata.items():
        out[key] = value if isinstance(value, (str, int, float)) and not isinstance(value, bool) else json.dumps(value)
    return out


def _unflatten(attrs: Mapping[str, Any]) -> dict[str, Any]:
    out = {}
    for key, value in attrs.items():
        if isinstance(value, bytes):
            value = value.decode()
        if isinstance(value, np.generic):
            value = value.item()
        if isinstance(value, str) and (value.startswith(("{", "[")) or value in ("null", "true", "false")):
            try:
                value = json.loads(value)
            except (TypeError, ValueError):
                pass
        out[key] = value
    return out


def _kind(path: pathlib.Path) -> str:
    suffix = path.suffix.lower()
    if suffix in HDF5_SUFFIXES:
        return "hdf5"
    if suffix == ".npz":
        return "npz"
    raise ValueError(f"atlas file {str(path)!r} must end in one of {SUFFIXES}")


def save(atlas: Grid, path: str | os.PathLike[str]) -> None:
    """Writes ``atlas`` to ``path`` (see :meth:`rotchain.Atlas.save`)."""
    path = pathlib.Path(path)
    kind = _kind(path)
    directory = path.parent if str(path.parent) else pathlib.Path(".")
    if not directory.is_dir():
        raise ValueError(f"cannot write {str(path)!r}: directory {str(directory)!r} does not exist")
    meta = {"format": FORMAT, "format_version": FORMAT_VERSION, **atlas.metadata}
    try:
        fd, tmp = tempfile.mkstemp(dir=directory, prefix=f".{path.name}.", suffix=".part")
    except OSError as e:
        raise ValueError(f"cannot write {str(path)!r}: {e.strerror}") from None
    os.close(fd)
    try:
        if kind == "hdf5":
            _write_hdf5(atlas, tmp, meta)
        else:
            _write_npz(atlas, tmp, meta)
        os.replace(tmp, path)
    except BaseException:
        os.unlink(tmp)
        raise


def _write_hdf5(atlas: Grid, tmp: str, meta: Mapping[str, Any]) -> None:
    import h5py

    with h5py.File(tmp, "w") as f:
        for axis, description in AXES.items():
            ds = f.create_dataset(axis, data=getattr(atlas, axis))
            ds.make_scale(axis)
            ds.attrs["units"] = "1"
            ds.attrs["long_name"] = description
        for name, arr in atlas.data.items():
            # netCDF has no booleans: flags are stored as 0/1 bytes.
            ds = f.create_dataset(name, data=arr.astype(np.int8) if arr.dtype == bool else arr, compression="gzip", shuffle=True)
            for dim, axis in enumerate(AXES):
                ds.dims[dim].attach_scale(f[axis])
            ds.attrs["units"], ds.attrs["long_name"] = described(name)
        for key, value in flat_metadata(meta).items():
            f.attrs[key] = value


def _write_npz(atlas: Grid, tmp: str, meta: Mapping[str, Any]) -> None:
    arrays = {axis: getattr(atlas, axis) for axis in AXES} | atlas.data
    with open(tmp, "wb") as fh:
        np.savez_compressed(fh, **arrays, __metadata__=np.array(json.dumps(meta)))  # type: ignore[arg-type]  # numpy's stubs read any keyword as allow_pickle


def _check(meta: Mapping[str, Any], path: str | os.PathLike[str], names: Iterable[str]) -> dict[str, Any]:
    """The atlas metadata of ``path``, whose arrays are ``names``; a ``ValueError`` for
    another format, version, or arrays this rotchain does not know."""
    if meta.get("format") != FORMAT:
        raise ValueError(f"{str(path)!r} is not a rotchain atlas")
    written = f"written by rotchain {meta.get('rotchain_version', '(unknown)')}"
    if meta.get("format_version") != FORMAT_VERSION:
        raise ValueError(
            f"{str(path)!r} is a rotchain atlas of format version {meta.get('format_version')} ({written}); "
            f"this rotchain ({__version__}) reads version {FORMAT_VERSION}"
        )
    unknown = sorted(set(names) - set(AXES) - set(ALL_VARIABLES) - {"__metadata__"})
    if unknown:
        raise ValueError(f"{str(path)!r} ({written}) has fields this rotchain ({__version__}) does not know: {unknown}")
    return {k: v for k, v in meta.items() if k not in ("format", "format_version")}


def load(path: str | os.PathLike[str]) -> Contents:
    """The axes, variables and metadata of the atlas file ``path`` (see
    :meth:`rotchain.Atlas.load`)."""
    path = pathlib.Path(path)
    kind = _kind(path)
    if not path.is_file():
        raise ValueError(f"no atlas file {str(path)!r}")
    try:
        if kind == "hdf5":
            import h5py

            with h5py.File(path, "r") as f:
                meta = _check(_unflatten(f.attrs), path, list(f.keys()))
                axes = [f[a][()] for a in AXES]
                data = {name: f[name][()] for name in ALL_VARIABLES if name in VARIABLES or name in f}
        else:
            with np.load(path, allow_pickle=False) as z:
                if "__metadata__" not in z.files:
                    raise ValueError(f"{str(path)!r} is not a rotchain atlas")
                meta = _check(json.loads(str(z["__metadata__"])), path, z.files)
                axes = [z[a] for a in AXES]
                data = {name: z[name] for name in ALL_VARIABLES if name in VARIABLES or name in z.files}
    except (OSError, KeyError, EOFError, zipfile.BadZipFile) as e:
        # A corrupted or truncated file: h5py raises OSError, numpy BadZipFile or EOFError,
        # and a file missing a variable KeyError.
        raise ValueError(f"{str(path)!r} is not a readable rotchain atlas: {e}") from None
    Lbar, Tbar, c = axes
    return Contents(Lbar, Tbar, c, data, meta)
