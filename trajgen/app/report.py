"""The HTML report of ``trajgen demo``: one self-describing page, figures as PNG files beside it.

Every link in the page is relative (``report.html`` and its figures move together) and refers only to files
that exist when the page is written: :func:`write_report` drops a figure whose file is missing and says so
in its place instead of leaving a broken link.
"""

from __future__ import annotations

import html
from pathlib import Path

from trajgen.io import write_atomic

CSS = """
body { font-family: -apple-system, 'Segoe UI', Helvetica, Arial, sans-serif; max-width: 1100px; margin: 24px auto;
       padding: 0 16px; color: #222; line-height: 1.45; }
h1 { font-size: 1.6em; margin-bottom: 0.2em; } h2 { font-size: 1.25em; margin-top: 1.6em; border-bottom: 1px solid #ddd; }
.verdict { display: inline-block; padding: 4px 12px; border-radius: 4px; font-weight: bold; color: #fff; }
.pass { background: #2e7d32; } .fail { background: #c62828; } .info { background: #607d8b; }
table { border-collapse: collapse; margin: 8px 0 16px; font-size: 0.92em; }
td, th { border: 1px solid #ccc; padding: 4px 8px; text-align: left; vertical-align: top; }
th { background: #f3f3f3; } td.num { text-align: right; font-variant-numeric: tabular-nums; }
figure { margin: 12px 0 20px; } figure img, figure video { max-width: 100%; border: 1px solid #ddd; }
figcaption { font-size: 0.9em; color: #555; margin-top: 4px; }
.why { background: #f6f9ff; border-left: 4px solid #1565c0; padding: 8px 14px; }
.missing { background: #fff3e0; border-left: 4px solid #ef6c00; padding: 8px 14px; }
code, pre { font-family: ui-monospace, Menlo, Consolas, monospace; font-size: 0.9em; }
pre { background: #f7f7f7; padding: 8px; overflow-x: auto; }
.grid { display: grid; grid-template-columns: repeat(auto-fit, minmax(320px, 1fr)); gap: 12px; }
"""


def esc(x) -> str:
    return html.escape(str(x), quote=True)


def table(headers, rows, numeric=()) -> str:
    out = ["<table>", "<tr>" + "".join(f"<th>{esc(h)}</th>" for h in headers) + "</tr>"]
    for row in rows:
        cells = []
        for k, cell in enumerate(row):
            cls = ' class="num"' if k in numeric else ""
            cells.append(f"<td{cls}>{cell if isinstance(cell, Raw) else esc(cell)}</td>")
        out.append("<tr>" + "".join(cells) + "</tr>")
    out.append("</table>")
    return "\n".join(out)


class Raw(str):
    """HTML that :func:`table` and :func:`write_report` insert as is (already escaped)."""


def verdict(passed: bool | None, text: str | None = None) -> Raw:
    if passed is None:
        return Raw(f'<span class="verdict info">{esc(text or "info")}</span>')
    return Raw(f'<span class="verdict {"pass" if passed else "fail"}">{esc(text or ("PASS" if passed else "FAIL"))}</span>')


def figure(folder: Path, name: str | None, caption: str, missing: str | None = None) -> str:
    """An <img> of ``folder/name`` with its caption, or a note when the file does not exist."""
    if name and (folder / name).is_file():
        return (f'<figure><a href="{esc(name)}"><img src="{esc(name)}" alt="{esc(caption)}"></a>'
                f"<figcaption>{esc(caption)}</figcaption></figure>")
    why = missing or f"figure {name} was not produced"
    return f'<div class="missing">{esc(caption)} — not available: {esc(why)}</div>'


def video(folder: Path, name: str | None, poster: str | None, caption: str, missing: str | None = None) -> str:
    if name and (folder / name).is_file():
        poster_attr = f' poster="{esc(poster)}"' if poster and (folder / poster).is_file() else ""
        return (f'<figure><video controls loop muted playsinline width="640"{poster_attr} src="{esc(name)}">'
                f'<a href="{esc(name)}">{esc(name)}</a></video><figcaption>{esc(caption)} '
                f'(<a href="{esc(name)}">{esc(name)}</a>)</figcaption></figure>')
    return f'<div class="missing">Wrist video — not rendered: {esc(missing or "no video file")}</div>'


def write_report(path, title: str, sections: list[tuple[str, str]], header_html: str = "") -> Path:
    """Write the page: ``sections`` are (heading, HTML body) pairs, in order."""
    path = Path(path)
    body = [f"<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>{esc(title)}</title>",
            f"<style>{CSS}</style></head><body>", f"<h1>{esc(title)}</h1>", header_html]
    for heading, content in sections:
        body.append(f"<h2>{esc(heading)}</h2>\n{content}")
    body.append("</body></html>\n")
    write_atomic(path, "\n".join(body))
    return path


def local_links(html_text: str) -> list[str]:
    """The src/href/poster targets of a page that are not URLs or anchors (for checking the report)."""
    import re

    out = []
    for m in re.finditer(r'\b(?:src|href|poster)="([^"]*)"', html_text):
        target = html.unescape(m.group(1))
        if target and not target.startswith(("#", "http:", "https:", "mailto:", "data:")):
            out.append(target)
    return out
