"""Generated blocks inside hand-written documents, between two HTML comments.

A document marks a generated part with ``<!-- NAME:begin -->`` and ``<!-- NAME:end -->``;
:func:`splice` replaces what lies between them, :func:`block` reads it back, so a test can check
that a document holds exactly the text the code generates.

>>> text = "intro\\n<!-- t:begin -->\\nold\\n<!-- t:end -->\\nrest\\n"
>>> splice(text, "t", "new")
'intro\\n<!-- t:begin -->\\nnew\\n<!-- t:end -->\\nrest\\n'
>>> block(splice(text, "t", "new"), "t")
'new'
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path


def markers(name: str) -> tuple[str, str]:
    """The begin and end comments of block ``name``."""
    return f"<!-- {name}:begin -->", f"<!-- {name}:end -->"


def splice(text: str, name: str, content: str, where: str = "document") -> str:
    """``text`` with block ``name`` replaced by ``content``; a missing, repeated or reversed pair of
    markers is one :class:`~sprayavoid.errors.ConfigError` naming ``where``."""
    from ..errors import ConfigError

    begin, end = markers(name)
    if text.count(begin) != 1 or text.count(end) != 1 or text.index(begin) > text.index(end):
        raise ConfigError(f"needs one {begin} line followed by one {end} line", file=where)
    head, rest = text.split(begin, 1)
    _, tail = rest.split(end, 1)
    return f"{head}{begin}\n{content.strip()}\n{end}{tail}"


def block(text: str, name: str) -> str:
    """What lies between the markers of block ``name`` (stripped), or "" when there are none."""
    begin, end = markers(name)
    if begin not in text or end not in text:
        return ""
    return text.split(begin, 1)[1].split(end, 1)[0].strip()


def rewrite_blocks(path: str | Path, blocks: Mapping[str, str]) -> bool:
    """Replace the named blocks of the document at ``path`` (atomically); True when its text changed.
    A missing document or bad markers are one :class:`~sprayavoid.errors.ConfigError`."""
    from ..errors import ConfigError
    from .files import write_bytes_atomic

    p = Path(path)
    if not p.is_file():
        raise ConfigError("document not found", file=p)
    old = p.read_text(encoding="utf-8")
    new = old
    for name, content in blocks.items():
        new = splice(new, name, content, str(p))
    if new == old:
        return False
    write_bytes_atomic(p, new)
    return True
