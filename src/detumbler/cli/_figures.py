"""The commands' figures as PNG bytes: matplotlib ``Figure`` objects, no pyplot state."""

from __future__ import annotations

import io
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure


def figure(**options: Any) -> Figure:
    """A new figure (``matplotlib.figure.Figure(**options)``), drawn by Agg when saved."""
    from matplotlib.figure import Figure

    return Figure(**options)


def panels(rows: int) -> tuple[Figure, list[Axes]]:
    """A figure of ``rows`` panels stacked over one time axis."""
    fig = figure(figsize=(6.4, 7.0))
    return fig, list(fig.subplots(rows, 1, sharex=True))


def png(fig: Figure, software: str | None = None) -> bytes:
    """The figure as PNG bytes at 110 dpi; ``software`` fills the PNG's Software chunk."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110, metadata={"Software": software} if software else None)
    return buf.getvalue()
