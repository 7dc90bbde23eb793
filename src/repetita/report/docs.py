"""The sections of ``docs/`` a report cites, carried inside the page.

A report names the docs section where a reason is measured. Linking into the
installed package would break as soon as the folder is copied elsewhere, and
would open raw Markdown; so the section itself is rendered to HTML
(markdown-it-py, a dependency of rich) and embedded, collapsed, in the page.
Links and images inside the section become their text: the page refers to
nothing outside itself.
"""

from __future__ import annotations

import html
import re
from functools import cache
from pathlib import Path

__all__ = ["docs_root", "docs_section", "section_html"]

_HEADING = re.compile(r"^(#{1,6})\s+(.*?)\s*#*\s*$")


def docs_root() -> Path | None:
    """The project's ``docs/`` folder: the checkout's, else the installed copy.

    A checkout (an editable install, a clone) has ``docs/`` beside ``src/``;
    an installed package carries the same pages in ``PREFIX/share/repetita/docs``.

    Returns
    -------
    Path or None
        None when neither is there (a cited section is then named, not shown).
    """
    import sys

    here = Path(__file__).resolve()
    candidates = [parent / "docs" for parent in here.parents[:5]]
    candidates.append(Path(sys.prefix) / "share" / "repetita" / "docs")
    for cand in candidates:
        if (cand / "architecture.md").is_file():
            return cand
    return None


@cache
def docs_section(page: str, section: str) -> str | None:
    """The Markdown of one section of a docs page, up to the next heading of its level.

    Parameters
    ----------
    page : str
        File name under ``docs/``.
    section : str
        The heading's text without ``#`` and backticks, or its start up to a
        parenthesis.

    Returns
    -------
    str or None
        None when the page or the section is not there.
    """
    root = docs_root()
    if root is None or not (root / page).is_file():
        return None
    lines = (root / page).read_text(encoding="utf-8").splitlines()
    start = level = None
    fenced = False
    for k, line in enumerate(lines):
        if line.startswith("```"):
            fenced = not fenced
        m = None if fenced else _HEADING.match(line)
        if m is None:
            continue
        heading = m.group(2).replace("`", "")
        # A citation names a heading, or its start before a parenthesis ("Results" for
        # "Results (measured; ...)").
        if start is None and (heading == section or heading.startswith(section + " (")):
            start, level = k + 1, len(m.group(1))
        elif start is not None and len(m.group(1)) <= level:
            return "\n".join(lines[start:k]).strip()
    return None if start is None else "\n".join(lines[start:]).strip()


_LINK = re.compile(r"<a\b[^>]*>(.*?)</a>", re.S)
_IMG = re.compile(r"<img\b[^>]*\balt=\"([^\"]*)\"[^>]*>", re.S)


@cache
def section_html(page: str, section: str) -> str:
    """A cited docs section as a collapsed ``<details>`` block, or its name if absent.

    Parameters
    ----------
    page : str
        File name under ``docs/``.
    section : str
        Heading text.

    Returns
    -------
    str
        HTML with no link and no image: links keep their text, images their
        alternative text.
    """
    from markdown_it import MarkdownIt

    e = html.escape
    label = f"docs/{page}, “{section}”"
    text = docs_section(page, section)
    if text is None:
        return f"<span>{e(label)}</span>"
    md = MarkdownIt("commonmark", {"html": False}).enable("table")
    body = _IMG.sub(lambda m: m.group(1), _LINK.sub(r"\1", md.render(text)))
    return f'<details class="docs"><summary>{e(label)}</summary>{body}</details>'
