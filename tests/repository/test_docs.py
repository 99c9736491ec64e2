"""The documentation holds: the docs site builds without a warning, and every example in
the docstrings, the README and the docs pages runs and gives what it shows.

Fenced blocks in README.md and docs/*.md are run by their info string:

- ```python: run, each file's blocks in order in one namespace, in a temporary working
  directory. A block with ``>>>`` prompts runs as a doctest (its shown output is
  checked), any other as a script.
- ```console in README.md: each ``$ `` line is a command, run in a temporary directory
  (they must be quick: the tour's commands).
- anything else (```sh, ```text, ```python-norun, ...) is shown and not run.
"""

import doctest
import importlib
import importlib.util
import os
import pathlib
import pkgutil
import re
import shlex
import subprocess
import sys

import pytest

import rotchain

ROOT = pathlib.Path(__file__).resolve().parents[2]
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
FLAGS = doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE

# Every module of the package and its subpackages but the private ones and the entry point.
MODULES = ["rotchain"] + [
    m.name for m in pkgutil.walk_packages(rotchain.__path__, "rotchain.") if not any(part.startswith("_") for part in m.name.split("."))
]


def blocks(path: pathlib.Path, info: str) -> list[tuple[int, str]]:
    """The fenced blocks of ``path`` whose info string is exactly ``info``, with the line
    number of their first line."""
    out, lines = [], path.read_text().splitlines()
    i = 0
    while i < len(lines):
        fence = re.match(r"^(`{3,})\s*(\S*)\s*$", lines[i])
        if fence:
            end = next((j for j in range(i + 1, len(lines)) if lines[j].strip() == fence.group(1)), len(lines))
            if fence.group(2) == info:
                out.append((i + 2, "\n".join(lines[i + 1 : end]) + "\n"))
            i = end
        i += 1
    return out


#: What the examples of a module (by its name's start) or a page need beyond the test extra's core.
NEEDS = {"rotchain.robot.arm": "pinocchio", "docs/arm.md": "pinocchio", "docs/view.md": "plotly"}


def _needs(name: str) -> None:
    """Skips where the examples of ``name`` need a library that is not installed."""
    for start, library in NEEDS.items():
        if name.startswith(start):
            pytest.importorskip(library)


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples(name):
    _needs(name)
    # The installed package's modules (not the source tree, which lacks the compiled core).
    result = doctest.testmod(importlib.import_module(name), optionflags=FLAGS)
    assert result.failed == 0


def test_site_builds(tmp_path):
    pytest.importorskip("mkdocs")
    pytest.importorskip("mkdocstrings")
    run = subprocess.run(
        [sys.executable, "-m", "mkdocs", "build", "--strict", "-d", str(tmp_path / "site")],
        cwd=ROOT, capture_output=True, text=True, timeout=300,
    )
    assert run.returncode == 0, f"mkdocs build --strict failed:\n{run.stdout}\n{run.stderr}"
    assert (tmp_path / "site" / "reference" / "index.html").exists()


def test_readme_has_examples():
    assert blocks(ROOT / "README.md", "python"), "README has runnable examples"
    assert blocks(ROOT / "README.md", "console"), "README has a quick tour of the command line"


@pytest.mark.parametrize("page", [p for p in PAGES if blocks(p, "python")], ids=lambda p: str(p.relative_to(ROOT)))
def test_page_examples(page, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("MPLBACKEND", "Agg")
    namespace: dict = {"__name__": "__docs__"}
    parser = doctest.DocTestParser()
    name = str(page.relative_to(ROOT))
    _needs(name)
    for line, code in blocks(page, "python"):
        where = f"{name}, the block at line {line}"
        if re.search(r"^\s*>>>", code, re.M):
            test = parser.get_doctest(code, namespace, where, str(page), line - 1)
            report: list[str] = []
            runner = doctest.DocTestRunner(optionflags=FLAGS)
            runner.run(test, out=report.append, clear_globs=False)
            namespace.update(test.globs)  # a doctest runs in a copy of its globals
            assert runner.failures == 0, f"{where}:\n" + "".join(report)
        else:
            exec(compile(code, where, "exec"), namespace)


def test_readme_commands(tmp_path):
    commands = [line[2:] for _, code in blocks(ROOT / "README.md", "console") for line in code.splitlines() if line.startswith("$ ")]
    assert commands
    env = {**os.environ, "MPLBACKEND": "Agg"}
    for command in commands:
        argv = shlex.split(command)
        assert argv[0] == "rotchain", f"the README's console blocks run rotchain only: {command!r}"
        run = subprocess.run([sys.executable, "-m", "rotchain", *argv[1:]], cwd=tmp_path, capture_output=True, text=True, timeout=120, env=env)
        assert run.returncode == 0, f"{command}:\n{run.stdout}\n{run.stderr}"


def test_the_architecture_drawing_is_the_scripts_and_names_the_repositorys_folders():
    spec = importlib.util.spec_from_file_location("architecture", ROOT / "docs" / "figures" / "architecture.py")
    assert spec is not None and spec.loader is not None
    drawing = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(drawing)
    assert (ROOT / "docs" / "figures" / "architecture.svg").read_text() == drawing.svg()
    assert [p for p in drawing.folders() if not (ROOT / p).exists()] == []
    # Every stage folder on either side is in the drawing.
    stages = {f"src/{p.name}/" for p in (ROOT / "src").iterdir() if p.is_dir()}
    stages |= {f"python/rotchain/{p.name}/" for p in (ROOT / "python" / "rotchain").iterdir() if (p / "__init__.py").exists()}
    assert stages <= set(drawing.folders())
