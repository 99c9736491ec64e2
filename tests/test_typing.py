"""The package type-checks: every function is annotated, mypy finds no error in it, and
the stubs of the compiled core say what the core has."""

import pathlib
import subprocess
import sys

import pytest

PACKAGE = pathlib.Path(__file__).resolve().parents[1] / "python" / "rotchain"

#: Libraries without type information (toppra, networkx, h5py, ...) count as untyped;
#: everything of rotchain must be annotated and check.
OPTIONS = [
    "--ignore-missing-imports",
    "--strict-optional",
    "--no-implicit-optional",
    "--disallow-untyped-defs",
    "--disallow-incomplete-defs",
    "--check-untyped-defs",
    "--no-implicit-reexport",
    "--strict-equality",
    "--extra-checks",
    "--warn-unreachable",
    "--warn-redundant-casts",
    "--warn-unused-ignores",
]


def test_the_package_type_checks(tmp_path):
    api = pytest.importorskip("mypy.api")
    assert (PACKAGE / "py.typed").is_file() and (PACKAGE / "_core.pyi").is_file()
    out, err, status = api.run([*OPTIONS, "--cache-dir", str(tmp_path / "cache"), "--no-error-summary", str(PACKAGE)])
    assert status == 0, out + err


def test_the_stubs_match_the_compiled_core(tmp_path):
    # Every name of the stubs is in the extension, with the stubs' signature; names the
    # extension has beyond them do not fail the check. (Run in tmp_path: it leaves a cache.)
    pytest.importorskip("mypy.stubtest")
    run = subprocess.run([sys.executable, "-m", "mypy.stubtest", "rotchain._core", "--ignore-missing-stub"], capture_output=True, text=True, cwd=tmp_path)
    assert run.returncode == 0, run.stdout + run.stderr
