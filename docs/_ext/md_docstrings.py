"""Sphinx extension: render the Markdown that our docstrings use, before napoleon reads them.

The house style writes docstrings as Gymnasium does: the env classes have Markdown sections
(``## Description``, ``## Action Space``, ...), observation tables in Markdown pipe syntax and
fenced code examples (```` ```python ````), beside Google-style ``Args:``/``Returns:``
sections. reStructuredText reads a ``## `` line as text, a pipe table as a line block and a
fence as broken inline literals, so this extension rewrites those three constructs into
their reST equivalents (``.. rubric::``, ``.. list-table::``, ``.. code-block::``) on
``autodoc-process-docstring``; everything else is left to napoleon and docutils, so a
docstring that is broken for another reason still fails the ``-W`` build.
"""

from __future__ import annotations

import re
from typing import Any

from sphinx.application import Sphinx

_FENCE = re.compile(r"^(\s*)```+\s*([\w+-]*)\s*$")
_HEADING = re.compile(r"^(\s*)#{1,6}\s+(\S.*?)\s*#*\s*$")
_TABLE_RULE = re.compile(r"^\s*\|?\s*:?-{2,}:?\s*(\|\s*:?-{2,}:?\s*)*\|?\s*$")


def _cells(line: str) -> list[str]:
    """The cells of one Markdown table row (``| a | b |``), stripped."""
    body = line.strip()
    body = body.removeprefix("|").removesuffix("|")
    return [cell.strip() for cell in body.split("|")]


def _table(rows: list[str], indent: str) -> list[str]:
    """A Markdown pipe table (header, rule, body rows) as a reST ``list-table``."""
    header, body = _cells(rows[0]), [_cells(r) for r in rows[2:]]
    out = [f"{indent}.. list-table::", f"{indent}   :header-rows: 1", ""]
    for cells in [header, *body]:
        cells = cells + [""] * (len(header) - len(cells))
        for k, cell in enumerate(cells[: len(header)]):
            bullet = "* -" if k == 0 else "  -"
            out.append(f"{indent}   {bullet} {cell}".rstrip())
    out.append("")
    return out


def markdown_to_rst(lines: list[str]) -> list[str]:
    """``lines`` of a docstring with Markdown headings, pipe tables and code fences
    rewritten as reST; lines outside those constructs are returned unchanged."""
    out: list[str] = []
    k = 0
    while k < len(lines):
        line = lines[k]
        fence = _FENCE.match(line)
        if fence:
            indent, lang = fence.group(1), fence.group(2) or "text"
            end = k + 1
            while end < len(lines) and not _FENCE.match(lines[end]):
                end += 1
            out += ["", f"{indent}.. code-block:: {lang}", ""]
            for body in lines[k + 1 : end]:
                text = body[len(indent) :] if body.startswith(indent) else body.lstrip()
                out.append(f"{indent}   {text}".rstrip())
            out.append("")
            k = end + 1
            continue
        heading = _HEADING.match(line)
        if heading:
            out += ["", f"{heading.group(1)}.. rubric:: {heading.group(2)}", ""]
            k += 1
            continue
        if line.lstrip().startswith("|") and k + 1 < len(lines) and _TABLE_RULE.match(lines[k + 1]):
            end = k + 2
            while end < len(lines) and lines[end].lstrip().startswith("|"):
                end += 1
            indent = line[: len(line) - len(line.lstrip())]
            out += ["", *_table(lines[k:end], indent)]
            k = end
            continue
        out.append(line)
        k += 1
    return out


def _process(app: Sphinx, what: str, name: str, obj: Any, options: Any, lines: list[str]) -> None:
    """``autodoc-process-docstring``: rewrite ``lines`` in place."""
    if any("```" in line or line.lstrip().startswith(("#", "|")) for line in lines):
        lines[:] = markdown_to_rst(lines)


def setup(app: Sphinx) -> dict[str, Any]:
    """Connect the rewrite ahead of napoleon (a lower priority runs first)."""
    app.connect("autodoc-process-docstring", _process, priority=400)
    return {"version": "1", "parallel_read_safe": True, "parallel_write_safe": True}
