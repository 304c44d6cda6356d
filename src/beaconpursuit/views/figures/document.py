"""A small document model for the reports, rendered to Markdown and to self-contained HTML.

Private: used by :mod:`beaconpursuit.views.report`. A :class:`Document` is a list of blocks
(headings, paragraphs, bullet lists, tables, figures, preformatted text). Inline text may hold
``code`` spans in backticks and **bold** spans; nothing else is interpreted, and everything is
escaped for HTML. The HTML page embeds each figure as a base64 PNG, carries its own CSS and a
few lines of script that report a figure which fails to decode on the console and count the
decoded ones in ``document.body.dataset.figuresLoaded`` (what the headless-browser test reads).
"""

from __future__ import annotations

import base64
import dataclasses
import html
import re
from typing import Any

__all__ = ["DocFigure", "Document", "render_html", "render_markdown"]

_INLINE = re.compile(r"`([^`]+)`|\*\*([^*]+)\*\*")


@dataclasses.dataclass(frozen=True)
class DocFigure:
    """A figure of a document: the PNG bytes, its file (relative to the Markdown page)."""

    href: str
    png: bytes
    alt: str
    caption: str


@dataclasses.dataclass
class Document:
    """Blocks in order; add them with the methods, then render."""

    title: str
    blocks: list[tuple[str, Any]] = dataclasses.field(default_factory=list)

    def heading(self, text: str, level: int = 2) -> None:
        self.blocks.append(("heading", (level, text)))

    def paragraph(self, text: str) -> None:
        self.blocks.append(("paragraph", text))

    def bullets(self, items: list[str]) -> None:
        self.blocks.append(("bullets", list(items)))

    def table(self, header: list[str], rows: list[list[str]]) -> None:
        self.blocks.append(("table", (list(header), [list(r) for r in rows])))

    def figure(self, figure: DocFigure) -> None:
        self.blocks.append(("figure", figure))

    def preformatted(self, text: str) -> None:
        self.blocks.append(("pre", text))


def _md_cell(text: str) -> str:
    return str(text).replace("|", "\\|").replace("\n", " ")


def render_markdown(doc: Document) -> str:
    """The document as GitHub-flavoured Markdown; figures link to their files."""
    out = [f"# {doc.title}", ""]
    for kind, value in doc.blocks:
        if kind == "heading":
            level, text = value
            out += ["#" * level + " " + text, ""]
        elif kind == "paragraph":
            out += [value, ""]
        elif kind == "bullets":
            out += [f"* {item}" for item in value] + [""]
        elif kind == "table":
            header, rows = value
            out.append("| " + " | ".join(_md_cell(h) for h in header) + " |")
            out.append("|" + "|".join("---" for _ in header) + "|")
            out += ["| " + " | ".join(_md_cell(c) for c in row) + " |" for row in rows]
            out.append("")
        elif kind == "figure":
            out += [f"![{value.alt}]({value.href})", "", f"*{value.caption}*", ""]
        elif kind == "pre":
            out += ["```", value, "```", ""]
    return "\n".join(out).rstrip() + "\n"


def _inline(text: str) -> str:
    parts = []
    pos = 0
    for match in _INLINE.finditer(text):
        parts.append(html.escape(text[pos : match.start()]))
        code, bold = match.groups()
        if code is not None:
            parts.append(f"<code>{html.escape(code)}</code>")
        else:
            parts.append(f"<strong>{html.escape(bold)}</strong>")
        pos = match.end()
    parts.append(html.escape(text[pos:]))
    return "".join(parts)


def _slug(text: str, used: set[str]) -> str:
    base = re.sub(r"[^a-z0-9]+", "-", text.lower()).strip("-") or "section"
    slug, i = base, 2
    while slug in used:
        slug, i = f"{base}-{i}", i + 1
    used.add(slug)
    return slug


_CSS = """
body { font-family: system-ui, -apple-system, "Segoe UI", sans-serif; max-width: 72rem;
       margin: 2rem auto; padding: 0 1.5rem; line-height: 1.5; color: #1b1f24; }
h1 { border-bottom: 2px solid #d0d7de; padding-bottom: .3rem; }
h2 { border-bottom: 1px solid #d0d7de; padding-bottom: .2rem; margin-top: 2.2rem; }
code, pre { font-family: ui-monospace, SFMono-Regular, Menlo, monospace; font-size: .9em;
            background: #f3f4f6; border-radius: 4px; }
code { padding: .05rem .3rem; }
pre { padding: .8rem; overflow-x: auto; }
table { border-collapse: collapse; margin: 1rem 0; font-size: .92em; }
th, td { border: 1px solid #d0d7de; padding: .3rem .6rem; text-align: left;
         vertical-align: top; }
th { background: #f6f8fa; }
figure { margin: 1.5rem 0; }
figure img { max-width: 100%; height: auto; border: 1px solid #e5e7eb; }
figcaption { font-size: .9em; color: #57606a; margin-top: .4rem; }
nav ul { columns: 2; }
.ok { color: #1a7f37; font-weight: 600; }
.bad { color: #cf222e; font-weight: 600; }
"""

# Counts the figures that decoded (naturalWidth > 0) once the page has loaded, and reports any
# that did not on the console, so a headless browser can check the page.
_SCRIPT = """
window.addEventListener("load", function () {
  var images = document.querySelectorAll("figure img");
  var loaded = 0;
  images.forEach(function (img) {
    if (img.complete && img.naturalWidth > 0) { loaded += 1; }
    else { console.error("figure failed to decode: " + img.alt); }
  });
  document.body.dataset.figuresLoaded = String(loaded);
});
"""


def _cell_html(text: str) -> str:
    s = str(text)
    if s in ("agrees", "yes"):
        return f'<span class="ok">{html.escape(s)}</span>'
    if s in ("disagrees", "no"):
        return f'<span class="bad">{html.escape(s)}</span>'
    return _inline(s)


def render_html(doc: Document) -> str:
    """The document as one self-contained HTML page (figures embedded as base64 PNG)."""
    used: set[str] = set()
    body: list[str] = []
    toc: list[str] = []
    for kind, value in doc.blocks:
        if kind == "heading":
            level, text = value
            slug = _slug(text, used)
            body.append(f'<h{level} id="{slug}">{_inline(text)}</h{level}>')
            if level == 2:
                toc.append(f'<li><a href="#{slug}">{_inline(text)}</a></li>')
        elif kind == "paragraph":
            body.append(f"<p>{_inline(value)}</p>")
        elif kind == "bullets":
            items = "".join(f"<li>{_inline(item)}</li>" for item in value)
            body.append(f"<ul>{items}</ul>")
        elif kind == "table":
            header, rows = value
            head = "".join(f"<th>{_inline(h)}</th>" for h in header)
            lines = "".join(
                "<tr>" + "".join(f"<td>{_cell_html(c)}</td>" for c in row) + "</tr>" for row in rows
            )
            body.append(f"<table><thead><tr>{head}</tr></thead><tbody>{lines}</tbody></table>")
        elif kind == "figure":
            data = base64.b64encode(value.png).decode("ascii")
            body.append(
                f'<figure><img src="data:image/png;base64,{data}" alt="{html.escape(value.alt)}">'
                f"<figcaption>{_inline(value.caption)}</figcaption></figure>"
            )
        elif kind == "pre":
            body.append(f"<pre>{html.escape(value)}</pre>")
    nav = f"<nav><ul>{''.join(toc)}</ul></nav>" if toc else ""
    return (
        "<!DOCTYPE html>\n"
        '<html lang="en">\n<head>\n<meta charset="utf-8">\n'
        '<meta name="viewport" content="width=device-width, initial-scale=1">\n'
        f"<title>{html.escape(doc.title)}</title>\n<style>{_CSS}</style>\n</head>\n<body>\n"
        f"<h1>{_inline(doc.title)}</h1>\n{nav}\n" + "\n".join(body) + "\n"
        f"<script>{_SCRIPT}</script>\n</body>\n</html>\n"
    )
