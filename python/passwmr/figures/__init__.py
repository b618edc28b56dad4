"""Paper-style figures of the presets (matplotlib, Agg backend): `render(name, out_dir)`.

- "fig4", "fig5", "rotating": the (x, y) path with M_1, M_2, their strips, the level set and the
  numbered switching points (Figs. 2-3), and the time series of theta, phi_v, kappa_v and sigma;
  "rotating" adds its comparison with Fig. 5.
- "fig6": the team of Sec. V (figures/team.py).
- "cm_bound": the geometry of Fig. 3 and the bound (15) on c_m against delta_m/(alpha delta_o) and psi_o.
"""

from __future__ import annotations

from pathlib import Path

from . import _style  # noqa: F401  (selects the Agg backend before anything imports pyplot)

NAMES = ("fig4", "fig5", "rotating", "cm_bound", "fig6")


def render(name: str, out) -> list[Path]:
    """Write the PNGs of figure `name` into the directory `out`; returns their paths."""
    out = Path(out)
    if name in ("fig4", "fig5"):
        from .render import render_preset

        return render_preset(name, out)
    if name == "rotating":
        from .compare import render_comparison
        from .render import render_preset

        return render_preset(name, out) + render_comparison(out)
    if name == "cm_bound":
        from .bound import render_cm_bound

        return render_cm_bound(out)
    if name == "fig6":
        from .team import fig6

        return fig6(out)
    raise ValueError(f"no figure {name!r}; the figures are {', '.join(NAMES)}")
