"""Documents that quote the reproduction: their tables are generated, never copied by hand.

A document (the README, ``docs/reproduction.md``) marks the place of the tables with two
HTML comments, :data:`BEGIN` and :data:`END`; :func:`sync_docs` replaces what lies between them
with :func:`~sprayavoid.experiments.reproduce.summary_markdown` of a reproduction's output, and a
test checks that the shipped documents hold exactly that text. After a change to the model run
``sprayavoid reproduce --update-docs README.md --update-docs docs/reproduction.md``.

>>> splice("intro\\n" + BEGIN + "\\nold\\n" + END + "\\nrest\\n", "new\\n", "doc.md")
'intro\\n<!-- reproduction:begin -->\\nnew\\n<!-- reproduction:end -->\\nrest\\n'
"""

from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path

from ..io.markers import block, markers, rewrite_blocks
from ..io.markers import splice as splice_block
from .reproduce import summary_markdown

#: the block name of the reproduction tables in a document
BLOCK = "reproduction"
BEGIN, END = markers(BLOCK)


def splice(text: str, block_text: str, name: str = "document") -> str:
    """``text`` with the part between :data:`BEGIN` and :data:`END` replaced by ``block_text``
    (:func:`sprayavoid.io.markers.splice`); bad markers are one ConfigError naming ``name``."""
    return splice_block(text, BLOCK, block_text, name)


def quoted_block(text: str) -> str:
    """What lies between the markers of ``text`` (stripped), or "" when it has none."""
    return block(text, BLOCK)


def sync_docs(out_dir: Path, paths: Iterable[Path]) -> list[Path]:
    """Rewrite (atomically) the marked block of every document in ``paths`` with the tables of
    the reproduction in ``out_dir``; return the documents whose text changed."""
    paths = [Path(p) for p in paths]
    if not paths:
        return []
    tables = summary_markdown(out_dir)
    return [p for p in paths if rewrite_blocks(p, {BLOCK: tables})]
