"""Figures that show themselves in Jupyter: :class:`InlineFigure` (a matplotlib Figure with a
PNG representation) and :class:`FigureSet` (the ``{name: Figure}`` of
:func:`armdyn.experiments.plots.run_figures`, shown as its figures one below the other).

armdyn draws with matplotlib's object API and the Agg canvas, never pyplot, so IPython's
inline backend may not know its figures: these representations make the last expression of
a cell (``figs`` or ``figs["fig_5_5_position_abs_error"]``) display as images anyway. Imported
only where figures are made (matplotlib is needed then).
"""

from __future__ import annotations

import base64
import html
import io

from matplotlib.figure import Figure

__all__ = ["FigureSet", "InlineFigure", "figure_png"]

#: resolution of the inline images [dots per inch]
INLINE_DPI = 100


def figure_png(fig: Figure, dpi: int = INLINE_DPI) -> bytes:
    """The figure as PNG bytes."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi)
    return buf.getvalue()


class InlineFigure(Figure):
    """A :class:`matplotlib.figure.Figure` that Jupyter shows as a PNG (``_repr_png_``)."""

    def _repr_png_(self) -> bytes:
        return figure_png(self)


class FigureSet(dict):  # type: ignore[type-arg]
    """``{name: Figure}`` in the figures' order; in Jupyter, its figures with their names."""

    def __repr__(self) -> str:
        names = ", ".join(self)
        return f"FigureSet({len(self)} figures: {names})"

    def _repr_html_(self) -> str:
        parts = []
        for name, fig in self.items():
            data = base64.b64encode(figure_png(fig)).decode("ascii")
            parts.append(f'<figure style="margin:0 0 1em 0"><img src="data:image/png;base64,'
                         f'{data}" alt="{html.escape(name)}"/><figcaption><code>'
                         f'{html.escape(name)}</code></figcaption></figure>')
        return "<div>" + "".join(parts) + "</div>"
