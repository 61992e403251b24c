"""A two-column HTML table, the summaries Jupyter shows (`Result`, `System`)."""

from __future__ import annotations

from html import escape


def html_table(caption: str, rows) -> str:
    """``rows``: ``(label, value)`` pairs."""
    body = "".join(f"<tr><th style='text-align:left'>{escape(k)}</th>"
                   f"<td style='text-align:left'>{escape(str(v))}</td></tr>" for k, v in rows)
    return f"<table><caption>{escape(caption)}</caption>{body}</table>"
