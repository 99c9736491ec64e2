"""The examples in the docstrings and the README run and give what they show."""

import doctest
import importlib
import pathlib
import pkgutil

import pytest

import rotchain

MODULES = ["rotchain"] + [
    m.name for m in pkgutil.iter_modules(rotchain.__path__, "rotchain.") if not m.name.split(".")[-1].startswith("_")
]


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples(name):
    # The installed package's modules (not the source tree, which lacks the compiled core).
    result = doctest.testmod(importlib.import_module(name), optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    assert result.failed == 0


def test_readme_examples(tmp_path, monkeypatch):
    readme = pathlib.Path(__file__).resolve().parents[1] / "README.md"
    monkeypatch.chdir(tmp_path)
    parser = doctest.DocTestParser()
    test = parser.get_doctest(readme.read_text(), {}, "README.md", str(readme), 0)
    assert test.examples, "README has runnable examples"
    runner = doctest.DocTestRunner(optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    runner.run(test)
    assert runner.summarize().failed == 0
