"""``report.html``: one self-contained page per ``dfgym eval`` or ``dfgym sweep`` output folder,
with the tables (and their column legend), the plots and the videos embedded (data: URLs), the
command line and the versions of what ran. It loads nothing from elsewhere and runs no script."""

from __future__ import annotations

import base64
import html
import platform
from collections.abc import Sequence
from dataclasses import dataclass, field
from importlib import metadata
from pathlib import Path

VERSIONED = ("dfgym", "gymnasium", "pybullet", "numpy", "numba", "pin", "stable-baselines3", "torch", "minari", "ray")
"""Packages whose installed version the page lists (those installed)."""
_MEDIA = {".png": "image/png", ".gif": "image/gif", ".mp4": "video/mp4"}

STYLE = """
body { font-family: system-ui, sans-serif; margin: 2em; color: #222; max-width: 110em; }
.table { overflow-x: auto; }
table { border-collapse: collapse; margin: 0.5em 0 1em; font-size: 0.9em; }
th, td { border: 1px solid #ccc; padding: 0.2em 0.5em; text-align: right; }
th:first-child, td:first-child { text-align: left; }
th { background: #f0f0f0; }
img, video { max-width: 100%; border: 1px solid #ddd; margin: 0.3em 0; }
.media { display: flex; flex-wrap: wrap; gap: 1em; }
.media figure { margin: 0; }
dl { font-size: 0.85em; } dt { font-weight: bold; float: left; clear: left; width: 9em; } dd { margin-left: 10em; }
code, pre { background: #f6f6f6; padding: 0.1em 0.3em; }
"""


@dataclass
class Section:
    """A heading with its notes, one table (header, rows of cells), the legend of its columns
    ((name, meaning) pairs) and media files (PNG, GIF, MP4)."""

    heading: str
    header: Sequence[str] = ()
    rows: Sequence[Sequence[str]] = ()
    legend: Sequence[tuple[str, str]] = ()
    media: Sequence[Path] = ()
    notes: Sequence[str] = field(default_factory=list)


def versions() -> dict[str, str]:
    """Installed version of each of :data:`VERSIONED`, and Python's."""
    found = {"python": platform.python_version()}
    for name in VERSIONED:
        try:
            found[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            pass
    return found


def _data_url(path: Path) -> str:
    kind = _MEDIA.get(path.suffix.lower())
    if kind is None:
        raise ValueError(f"media {path}: not one of {', '.join(_MEDIA)}")
    return f"data:{kind};base64,{base64.b64encode(path.read_bytes()).decode('ascii')}"


def _media(path: Path) -> str:
    caption = f"<figcaption>{html.escape(path.name)}</figcaption>"
    if path.suffix.lower() == ".mp4":
        element = f'<video controls muted preload="auto" src="{_data_url(path)}"></video>'
    else:
        element = f'<img alt="{html.escape(path.stem)}" src="{_data_url(path)}">'
    return f"<figure>{element}{caption}</figure>"


def _table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    head = "".join(f"<th>{html.escape(h)}</th>" for h in header)
    body = "".join("<tr>" + "".join(f"<td>{html.escape(c)}</td>" for c in row) + "</tr>" for row in rows)
    return f'<div class="table"><table><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table></div>'


def write_report(path: Path, title: str, command: str, sections: Sequence[Section], notes: Sequence[str] = ()) -> Path:
    """Write the page to ``path``; return it."""
    parts = [f"<h1>{html.escape(title)}</h1>",
             f"<p>Command: <code>{html.escape(command)}</code></p>",
             "<p>Versions: " + ", ".join(f"{html.escape(k)} {html.escape(v)}" for k, v in versions().items()) + "</p>",
             *(f"<p>{html.escape(n)}</p>" for n in notes)]
    for section in sections:
        parts.append(f"<section><h2>{html.escape(section.heading)}</h2>")
        parts += [f"<p>{html.escape(n)}</p>" for n in section.notes]
        if section.rows:
            parts.append(_table(section.header, section.rows))
        if section.legend:
            parts.append("<dl>" + "".join(f"<dt>{html.escape(k)}</dt><dd>{html.escape(v)}</dd>"
                                          for k, v in section.legend) + "</dl>")
        if section.media:
            parts.append('<div class="media">' + "".join(_media(Path(m)) for m in section.media) + "</div>")
        parts.append("</section>")
    page = (f'<!DOCTYPE html>\n<html lang="en"><head><meta charset="utf-8"><title>{html.escape(title)}</title>'
            f"<style>{STYLE}</style></head><body>\n" + "\n".join(parts) + "\n</body></html>\n")
    path = Path(path)
    path.write_text(page, encoding="utf-8")
    return path
