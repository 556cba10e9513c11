"""The HTML pieces every report is made of: one page, inline styles and images, escaped text.

Everything a model wrote (stage analyses, plans, programs) is untrusted and goes through
:func:`text` or :func:`pre`, never into the page as markup.
"""

from __future__ import annotations

import base64
import html
from collections.abc import Iterable, Sequence

_STYLE = """
body { font-family: system-ui, sans-serif; margin: 2rem auto; max-width: 72rem; color: #222; }
h1 { font-size: 1.6rem; } h2 { font-size: 1.25rem; margin-top: 2rem; border-bottom: 1px solid #ccc; }
pre { background: #f6f6f4; padding: 0.8rem; overflow-x: auto; white-space: pre-wrap; }
table { border-collapse: collapse; } td, th { padding: 0.25rem 0.6rem; border: 1px solid #ddd; }
.matched { background: #e8f5e9; } .substituted { background: #fff8e1; }
.missing, .extra { background: #ffebee; } .ok { color: #1b5e20; } .fail { color: #b71c1c; }
img { max-width: 100%; } .strip img { width: 16%; margin-right: 0.5%; }
"""


def text(value: object) -> str:
    """``value`` as escaped HTML text."""
    return html.escape(str(value), quote=True)


def pre(value: object) -> str:
    """A preformatted, escaped block."""
    return f"<pre>{text(value)}</pre>"


def image(png: bytes, alt: str) -> str:
    """An inline PNG."""
    return f'<img alt="{text(alt)}" src="data:image/png;base64,{base64.b64encode(png).decode()}">'


def video(mp4: bytes) -> str:
    """An inline H.264 video with controls."""
    return f'<video controls muted src="data:video/mp4;base64,{base64.b64encode(mp4).decode()}"></video>'


def table(header: Sequence[str], rows: Iterable[tuple[Sequence[object], str]]) -> str:
    """A table; each row is (cells, CSS class of the row)."""
    head = "".join(f"<th>{text(cell)}</th>" for cell in header)
    body = "".join(
        f'<tr class="{text(css)}">' + "".join(f"<td>{text(cell)}</td>" for cell in cells) + "</tr>"
        for cells, css in rows
    )
    return f"<table><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>"


def page(title: str, sections: Iterable[str]) -> str:
    """The whole document."""
    return (
        '<!DOCTYPE html>\n<html lang="en"><head><meta charset="utf-8">'
        f"<title>{text(title)}</title><style>{_STYLE}</style></head>"
        f"<body><h1>{text(title)}</h1>{''.join(sections)}</body></html>\n"
    )
