"""A Griffe extension, loaded by mkdocs.yml, that lets the API reference read rotchain's
docstrings as Markdown.

The docstrings are written for people reading them in a terminal and for doctest: numpy
style sections, reST roles (``:func:`~rotchain.follow```) and doctest sessions that are
not always under an ``Examples`` heading. Markdown would read a bare ``>>>`` session as
nested block quotes and an index such as ``x[0][-1]`` as a link, and show the roles
verbatim. So, before the docstrings are parsed:

- every doctest session at the docstring's own indentation (from a ``>>>`` line to the
  next blank line) is fenced as code;
- every reST role becomes a plain code span (``~`` keeps the last name only), so that no
  cross-reference can break the build while the docstrings change;
- prose that follows a list of parameters or attributes, after a blank line and not
  indented, is put under a ``Notes`` heading: numpy style would otherwise read its first
  word as one more parameter.
"""

from __future__ import annotations

import re

import griffe

#: numpy sections whose body is a list of ``name : type`` items.
_ITEM_SECTIONS = {"parameters", "other parameters", "attributes", "returns", "yields", "receives", "raises", "warns"}

_ROLE = re.compile(r":(?:py:)?(?:func|meth|class|mod|attr|data|exc|obj|const):`(~?)([^`]+)`")


def _role(match: re.Match) -> str:
    short, target = match.group(1), match.group(2)
    return f"`{target.rsplit('.', 1)[-1] if short else target}`"


def _fence_doctests(text: str) -> str:
    out: list[str] = []
    in_session = in_fence = False
    for line in text.split("\n"):
        if in_session and not line.strip():
            out.append("```")
            in_session = False
        if line.startswith("```"):
            in_fence = not in_fence
        elif not in_fence and not in_session and line.startswith(">>>"):
            out.append("```pycon")
            in_session = True
        out.append(line)
    if in_session:
        out.append("```")
    return "\n".join(out)


def _is_heading(lines: list[str], i: int) -> bool:
    return i + 1 < len(lines) and bool(lines[i].strip()) and bool(re.fullmatch(r"-{3,}", lines[i + 1].strip()))


def _is_prose(line: str) -> bool:
    """Whether an unindented line in a list of items starts a sentence rather than an item
    (``name : type``, or a bare type in ``Returns``)."""
    return " : " not in line and len(line.split()) >= 3 and line.rstrip().endswith((".", ":"))


def _end_item_sections(text: str) -> str:
    lines = text.split("\n")
    out: list[str] = []
    section = None
    for i, line in enumerate(lines):
        if _is_heading(lines, i):
            section = line.strip().lower()
        elif (
            section in _ITEM_SECTIONS
            and line.strip()
            and not line[0].isspace()
            and i > 0
            and not lines[i - 1].strip()
            and _is_prose(line)
        ):
            out += ["Notes", "-----"]
            section = "notes"
        out.append(line)
    return "\n".join(out)


def markdown(text: str) -> str:
    """A docstring's text, readable as Markdown."""
    return _fence_doctests(_end_item_sections(_ROLE.sub(_role, text)))


class MarkdownDocstrings(griffe.Extension):
    """Rewrites each docstring with :func:`markdown` once the object tree is built."""

    def on_object(self, *, obj, loader, **kwargs) -> None:  # noqa: ARG002
        if obj.docstring is not None:
            obj.docstring.value = markdown(obj.docstring.value)
