"""The one figure module of porescale: style, axis labels with units, log series, labels, saving.

Every figure of porescale (``porescale validate``, ``porescale compare``, the reports of
``porescale/analysis``) is made with these few functions, so that they look alike and share their
fixes::

    fig, axes = new_figure(1, 2)
    plot_series(axes[0, 0], t, err, log_y=True, label="decay_error")
    label_axis(axes[0, 0], x=("simulated time t", "s"), y=("decay_error", unit_of("decay_error")))
    save(fig, "out/figure.png")

* ``new_figure`` always uses the non-interactive Agg backend and returns a 2-D array of axes; the
  figure has the "tight" layout engine (``fig.get_layout_engine().set(rect=...)`` to leave room for
  a footnote).
* ``label_axis`` writes ``"name [unit]"``; a dimensionless quantity (unit ``""`` or ``"-"``) reads
  ``"name [-]"``.
* ``plot_series(..., log_y=True)`` masks non-positive values on a log axis (they are left out of the
  line, never floored to a tiny number that would stretch the axis down to 1e-300).
* ``annotate_points`` labels points with a greedy placement that keeps labels from overlapping.
* ``unit_of(name)`` gives the unit of a diagnostic or reference-error name (table ``UNITS``, then
  a few suffix rules such as ``*_deg`` -> deg, ``*_error`` -> relative [-]).
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

# units of the diagnostics and reference errors the scenes report (their ``diagnostic_names`` and
# ``reference_errors``; configs/validation/cases.yaml bounds a subset).  "-" = dimensionless.
UNITS: dict[str, str] = {
    # generic
    "time": "s", "dt": "s", "step": "-", "particles": "-", "max_speed": "m/s", "kinetic_energy": "J/m",
    "mean_velocity": "m/s", "inflow_velocity": "m/s", "volume_flux": "m^3/s", "v_y_max": "m/s", "t_star": "-",
    "density_error_max": "-", "correction_fallbacks": "-", "mixing_index": "-", "interface_particles": "-",
    "curvature_median": "1/m", "ppe_iterations": "-", "ppe_residual": "-", "ppe_setup_time": "s",
    "ppe_solve_time": "s", "di_ppe_iterations": "-", "di_ppe_residual": "-", "di_shift_over_advection": "-",
    "wall_time_s": "s", "compile_time_s": "s",
    # rotating disk (normalised by omega and dx)
    "vorticity_error_max": "-", "divergence_max": "-", "position_error_max": "-",
    # hydrostatic (relative to rho g H, sqrt(g H))
    "pressure_error": "-", "max_speed_ratio": "-",
    # poiseuille
    "velocity_error_mean": "-", "pressure_error_max": "-", "pressure_profile_error": "-",
    "pressure_profile_error_end_positions": "-",
    # taylor green
    "decay_error": "-", "velocity_l1_error": "-",
    # ducts (Kunz Table 1)
    "kappa_sim": "m^2", "kappa_duct": "m^2", "kappa_reduced": "m^2", "kappa_rel_error": "-",
    "transient_rel_error": "-", "profile_rel_l2_error": "-",
    # drops
    "pressure_jump": "Pa", "laplace_error": "-", "laplace_error_mean_late": "-", "capillary_number": "-",
    "drop_radius": "m", "pressure_jump_over_sigma_per_dx": "-",
    # contact line
    "contact_angle_fit_deg": "deg", "contact_angle_error_deg": "deg", "contact_angle_error_mean_late_deg": "deg",
    "apparent_angle_deg": "deg", "clf_angle_deg": "deg", "clf_particles": "-", "clf_delta_sum": "-",
    "surface_force_x": "N/m", "surface_force_y": "N/m", "contact_line_force_x": "N/m", "contact_line_force_y": "N/m",
    "drop_height": "m", "fit_radius": "m", "fit_residual_over_dx": "-", "fit_points": "-",
    # capillary rise, static meniscus, throat entry pressure
    "h_w": "m", "h_eq": "m", "h_w_reduced_model": "m", "h_w_error_over_rise": "-", "h_w_over_h_eq": "-",
    "contact_line_height": "m", "p_c_planes": "Pa", "p_c_mean": "Pa", "p_c_reference": "Pa",
    "p_c_rel_error": "-", "p_c_relaxed_rel_error_max": "-", "p_c_relaxed_spread": "-",
    "p_c_averaged_over_s": "s", "relaxed_states": "-",
    # drainage
    "S_w": "-", "S_w_region": "-", "p_in": "Pa", "p_out": "Pa", "p_c_interfaces": "Pa", "p_n_interfaces": "Pa",
    "p_w_interfaces": "Pa", "A_wn": "m^2", "A_ws": "m^2", "L_wn_h": "m", "L_wn_v": "m", "L_ws_h": "m",
    "a_wn": "1/m", "pore_volume": "m^3", "F": "J", "volume_balance_error": "-",
    "invaded_above_entry_pressure": "-", "nonwetting_gap_to_outlet": "m",
    "pi_dp": "Pa", "pi_p_in": "Pa", "pi_setpoint": "m/s", "pi_inflow_velocity": "m/s",
    "qs_S_w": "-", "qs_stage": "-", "qs_relaxing": "-",
}

_SUFFIX_UNITS = (  # (regular expression, unit) for names not in UNITS, first match wins
    (r"_deg$", "deg"), (r"^dt_", "s"), (r"_pa$|^p_c_|^p_", "Pa"), (r"_time_s$|_s$", "s"), (r"^kappa_(?!.*error)", "m^2"),
    (r"_volume$", "m^2"), (r"_velocity$", "m/s"), (r"^flux_", "m^2/s"),
    (r"error|ratio|_rel_|_over_|fraction|residual|iterations|^n_|fallback|count", "-"),
)


def unit_of(name: str) -> str:
    """The unit of a diagnostic / error name ("-" when dimensionless, "" when unknown)."""
    if name in UNITS:
        return UNITS[name]
    for pattern, unit in _SUFFIX_UNITS:
        if re.search(pattern, name, flags=re.IGNORECASE):
            return unit
    return ""


def axis_label(name: str, unit: str | None = "") -> str:
    """``"name [unit]"``; ``""`` / ``"-"`` / ``None`` -> ``"name [-]"``."""
    unit = (unit or "").strip()
    return f"{name} [{unit if unit and unit != '-' else '-'}]"


def _style(plt) -> None:
    plt.rcParams.update({
        "font.size": 9, "axes.titlesize": 9, "axes.labelsize": 9, "legend.fontsize": 7,
        "xtick.labelsize": 8, "ytick.labelsize": 8, "axes.grid": True, "grid.alpha": 0.3,
        "lines.linewidth": 1.4, "lines.markersize": 4, "figure.dpi": 100, "savefig.dpi": 150,
        "axes.spines.top": False, "axes.spines.right": False,
    })


def new_figure(nrows: int = 1, ncols: int = 1, width: float | None = None, height: float | None = None):
    """(fig, axes) with axes always a 2-D numpy array of shape (nrows, ncols); Agg backend."""
    import matplotlib

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    _style(plt)
    width = 5.5 * ncols if width is None else width
    height = 3.6 * nrows if height is None else height
    fig, axes = plt.subplots(nrows, ncols, figsize=(width, height), squeeze=False, layout="tight")
    return fig, axes


def label_axis(ax, x: tuple[str, str] | str | None = None, y: tuple[str, str] | str | None = None) -> None:
    """Label the axes "name [unit]" from (name, unit) tuples; a plain string is used verbatim."""
    for value, setter in ((x, ax.set_xlabel), (y, ax.set_ylabel)):
        if value is None:
            continue
        setter(value if isinstance(value, str) else axis_label(*value))


def plot_series(ax, x, y, log_y: bool = False, **kw):
    """Plot y(x) and return the line; with ``log_y`` the y axis is logarithmic and values <= 0 (or not
    finite) are masked: they leave a gap, never pull the axis down."""
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    if log_y:
        y = np.ma.masked_where(~np.isfinite(y) | (y <= 0.0), y)
        ax.set_yscale("log")
    else:
        y = np.ma.masked_invalid(y)
    (line,) = ax.plot(x, y, **kw)
    if log_y:
        ax.autoscale_view()
    return line


def _overlaps(a, b, pad: float = 1.0) -> bool:
    return not (a.x1 + pad < b.x0 or b.x1 + pad < a.x0 or a.y1 + pad < b.y0 or b.y1 + pad < a.y0)


def annotate_points(ax, xs, ys, texts, fontsize: float = 7, **kw) -> list:
    """Label each point (xs[i], ys[i]) with texts[i] so that no two labels overlap.

    Greedy: for each point in turn, the first candidate offset (around the point, at growing
    distances) whose label box neither overlaps an earlier label nor leaves the axes is taken; a
    label placed away from its point gets a thin leader line.  Call it after the data and the
    axis scales are final (it measures the labels in display coordinates)."""
    kw.setdefault("bbox", {"boxstyle": "square,pad=0.05", "fc": "white", "ec": "none", "alpha": 0.8})
    fig = ax.figure
    ax.autoscale_view()
    fig.canvas.draw()  # runs the figure's layout engine: the axes are where they will be saved
    renderer = fig.canvas.get_renderer()
    axes_box = ax.get_window_extent(renderer)
    gap = 3.0 * fig.dpi / 72.0  # at least 3 pt between two labels, and between a label and a point
    directions = [(1, 1), (1, -1), (-1, 1), (-1, -1), (1, 0), (-1, 0), (0, 1), (0, -1)]
    # earlier labels on these axes (an earlier call) and every plotted point stay uncovered
    placed_boxes = [t.get_window_extent(renderer) for t in ax.texts if t.get_visible() and t.get_text()]
    if ax.get_legend() is not None:  # nor the legend
        placed_boxes.append(ax.get_legend().get_window_extent(renderer))
    marks = []
    pts = [np.column_stack([np.ma.filled(np.ma.asarray(ln.get_xdata(), dtype=float), np.nan),
                            np.ma.filled(np.ma.asarray(ln.get_ydata(), dtype=float), np.nan)])
           for ln in ax.lines if len(ln.get_xdata())]
    pts.append(np.column_stack([np.asarray(xs, dtype=float), np.asarray(ys, dtype=float)]))
    for x, y in np.vstack(pts):
        if np.isfinite(x) and np.isfinite(y) and not (ax.get_yscale() == "log" and y <= 0) \
                and not (ax.get_xscale() == "log" and x <= 0):
            marks.append(tuple(ax.transData.transform((x, y))))
    out = []
    for x, y, text in zip(xs, ys, texts):
        if not (np.isfinite(x) and np.isfinite(y)) or (ax.get_yscale() == "log" and y <= 0) \
                or (ax.get_xscale() == "log" and x <= 0):
            continue
        best = None
        for dist in (5, 12, 20, 30, 42, 56):
            for dx, dy in directions:
                off = (dx * dist, dy * dist)
                ann = ax.annotate(str(text), (x, y), xytext=off, textcoords="offset points", fontsize=fontsize,
                                  ha="left" if dx > 0 else ("right" if dx < 0 else "center"),
                                  va="bottom" if dy > 0 else ("top" if dy < 0 else "center"), **kw)
                box = ann.get_window_extent(renderer)
                inside = (box.x0 >= axes_box.x0 and box.x1 <= axes_box.x1
                          and box.y0 >= axes_box.y0 and box.y1 <= axes_box.y1)
                clash = any(_overlaps(box, b, gap) for b in placed_boxes) or any(
                    box.x0 - gap <= mx <= box.x1 + gap and box.y0 - gap <= my <= box.y1 + gap for mx, my in marks)
                if inside and not clash:
                    best = (ann, box, dist)
                    break
                ann.remove()
            if best is not None:
                break
        if best is None:  # no free place: the nearest place that stays inside the axes
            ann = ax.annotate(str(text), (x, y), xytext=(5, 5), textcoords="offset points", fontsize=fontsize, **kw)
            best = (ann, ann.get_window_extent(renderer), 5)
        ann, box, dist = best
        if dist > 5:
            ann.remove()
            ann = ax.annotate(ann.get_text(), (x, y), xytext=ann.xyann, textcoords="offset points",
                              fontsize=fontsize, ha=ann.get_ha(), va=ann.get_va(),
                              arrowprops={"arrowstyle": "-", "lw": 0.5, "color": "0.5", "shrinkA": 0, "shrinkB": 2},
                              **kw)
        placed_boxes.append(box)
        out.append(ann)
    return out


def save(fig, path) -> Path:
    """Tight layout, 150 dpi PNG (or the suffix's format), the folder created; closes the figure."""
    import matplotlib.pyplot as plt

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    if fig.get_layout_engine() is None:  # new_figure's figures lay themselves out (tight) when drawn
        try:
            fig.tight_layout()
        except Exception:  # pragma: no cover - layout is best effort
            pass
    fig.savefig(path, dpi=150)
    plt.close(fig)
    return path
