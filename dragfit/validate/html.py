"""A report in Markdown as one self-contained HTML page: figures embedded, no network.

dragfit's reports (``report.md`` of the demo, ``validation.md``) use a small part of Markdown:
headings, paragraphs, pipe tables, images on a line of their own (a figure, with the caption
paragraph ``*Fig. N.* ...``, or another label in italics, that follows it), links, ``code``, ``**bold**``, ``*italic*`` and
``- `` lists. This module renders exactly that part, so that no Markdown package is needed;
images become ``data:`` URIs, links to a ``.md`` file that has an ``.html`` sibling point at it.
"""

from __future__ import annotations

import base64
import html
import re
from pathlib import Path

from dragfit.atomic import atomic_write
from dragfit.markdown import split_row

_IMAGE = re.compile(r"^!\[(?P<alt>[^\]]*)\]\((?P<src>[^)]+)\)$")
#: A figure's caption: the paragraph after its image that opens with its label in italics (``*Fig. 9a.* ...``).
_CAPTION = re.compile(r"^\*[^*\s][^*]*\.\* ")
_INLINE = re.compile(r"`(?P<code>[^`]+)`|\*\*(?P<bold>[^*]+)\*\*|\*(?P<em>[^*]+)\*|"
                     r"\[(?P<text>[^\]]+)\]\((?P<href>[^)]+)\)")
_MIME = {".png": "image/png", ".svg": "image/svg+xml", ".jpg": "image/jpeg", ".jpeg": "image/jpeg"}

STYLE = """body{font:15px/1.5 system-ui,sans-serif;max-width:60em;margin:2em auto;padding:0 1em;color:#222}
table{border-collapse:collapse;margin:1em 0;font-size:13px}th,td{border:1px solid #ccc;padding:.2em .5em}
th{background:#f3f3f3}figure{margin:1.5em 0}img{max-width:100%}figcaption{font-size:13px;color:#444}
code{background:#f3f3f3;padding:0 .2em}"""


def inline(text: str, base: Path) -> str:
    """Return one line of Markdown text as HTML (escaped; code, bold, italic, links)."""
    out, last = [], 0
    for m in _INLINE.finditer(text):
        out.append(html.escape(text[last:m.start()]))
        if m["code"] is not None:
            out.append(f"<code>{html.escape(m['code'])}</code>")
        elif m["bold"] is not None:
            out.append(f"<strong>{inline(m['bold'], base)}</strong>")
        elif m["em"] is not None:
            out.append(f"<em>{inline(m['em'], base)}</em>")
        else:
            out.append(f'<a href="{html.escape(_href(m["href"], base))}">{inline(m["text"], base)}</a>')
        last = m.end()
    out.append(html.escape(text[last:]))
    return "".join(out)


def _href(target: str, base: Path) -> str:
    path = Path(target)
    if path.suffix == ".md" and (base / path.with_suffix(".html")).is_file():
        return path.with_suffix(".html").as_posix()
    return target


def data_uri(path: Path) -> str:
    """Return the file ``path`` as a ``data:`` URI (base64)."""
    mime = _MIME.get(path.suffix.lower(), "application/octet-stream")
    return f"data:{mime};base64,{base64.b64encode(path.read_bytes()).decode('ascii')}"


def _table(rows: list[str], base: Path) -> str:
    head, body = split_row(rows[0]), [split_row(r) for r in rows[2:]]
    out = ["<table>", "<tr>" + "".join(f"<th>{inline(c, base)}</th>" for c in head) + "</tr>"]
    out += ["<tr>" + "".join(f"<td>{inline(c, base)}</td>" for c in row) + "</tr>" for row in body]
    return "\n".join(out + ["</table>"])


def _blocks(text: str) -> list[list[str]]:
    """Return the Markdown text split into blocks of lines (blank lines separate them)."""
    blocks, current = [], []
    for line in text.splitlines():
        if line.strip():
            current.append(line)
        elif current:
            blocks.append(current)
            current = []
    return blocks + ([current] if current else [])


def to_html(text: str, base: Path, title: str = "dragfit report") -> str:
    """Return the Markdown report ``text`` as a standalone HTML page; images are read from ``base``."""
    body, blocks, i = [], _blocks(text), 0
    while i < len(blocks):
        block = blocks[i]
        first = block[0]
        if m := re.match(r"^(#{1,6}) (.*)$", first):
            level = len(m.group(1))
            body.append(f"<h{level}>{inline(m.group(2), base)}</h{level}>")
            blocks[i:i + 1] = [block[1:]] if len(block) > 1 else []
            continue
        if (m := _IMAGE.match(first)) and len(block) == 1:
            caption = ""
            if i + 1 < len(blocks) and _CAPTION.match(blocks[i + 1][0]):
                caption = f"<figcaption>{inline(' '.join(blocks[i + 1]), base)}</figcaption>"
                i += 1
            body.append(f'<figure><img src="{data_uri(base / m["src"])}" alt="{html.escape(m["alt"])}">'
                        f"{caption}</figure>")
        elif first.startswith("|") and len(block) > 1 and set(block[1].replace("|", "").strip()) <= set("-: "):
            body.append(_table(block, base))
        elif first.startswith("- "):
            body.append("<ul>" + "".join(f"<li>{inline(line[2:], base)}</li>" for line in block) + "</ul>")
        else:
            body.append(f"<p>{inline(' '.join(block), base)}</p>")
        i += 1
    return (f'<!DOCTYPE html>\n<html lang="en">\n<head>\n<meta charset="utf-8">\n<title>{html.escape(title)}</title>\n'
            f"<style>{STYLE}</style>\n</head>\n<body>\n" + "\n".join(body) + "\n</body>\n</html>\n")


def write_html(markdown_path) -> Path:
    """Write ``X.html`` beside the Markdown report ``X.md`` (figures embedded); return its path."""
    source = Path(markdown_path)
    text = source.read_text(encoding="utf-8")
    title = next((line[2:] for line in text.splitlines() if line.startswith("# ")), source.stem)
    target = source.with_suffix(".html")
    with atomic_write(target) as handle:
        handle.write(to_html(text, source.parent, title))
    return target
