"""porescale.plotting: the one figure module (labels with units, masked log axes, labels apart)."""

import numpy as np

from porescale import plotting
from porescale.plotting import annotate_points, axis_label, label_axis, new_figure, plot_series, save, unit_of


def test_log_series_masks_zeros_and_negatives(tmp_path):
    fig, axes = new_figure()
    ax = axes[0, 0]
    line = plot_series(ax, [0, 1, 2, 3, 4, 5], [0.0, -1.0, 1e-3, 1e-2, np.nan, 2e-1], log_y=True)
    assert ax.get_yscale() == "log"
    y = line.get_ydata()
    shown = np.ma.compressed(np.ma.masked_invalid(y))
    assert shown.min() == 1e-3 and list(np.ma.getmaskarray(y)) == [True, True, False, False, True, False]
    path = save(fig, tmp_path / "sub" / "f.png")  # the folder is created
    assert path.is_file()
    assert ax.get_ylim()[0] > 1e-5, "the log axis must not reach down to a floor value"


def test_labels_are_name_and_unit():
    assert axis_label("h_w", "m") == "h_w [m]"
    assert axis_label("laplace_error", "") == axis_label("laplace_error", "-") == "laplace_error [-]"
    fig, axes = new_figure(1, 2)
    assert axes.shape == (1, 2)
    label_axis(axes[0, 0], x=("simulated time t", "s"), y=("contact_angle_error_deg", "deg"))
    assert axes[0, 0].get_xlabel() == "simulated time t [s]"
    assert axes[0, 0].get_ylabel() == "contact_angle_error_deg [deg]"


def test_units_of_the_validation_errors():
    assert unit_of("contact_angle_error_deg") == "deg"
    assert unit_of("contact_angle_error_mean_late_deg") == "deg"
    for name in ("laplace_error", "laplace_error_mean_late", "capillary_number", "pressure_error",
                 "kappa_rel_error", "h_w_error_over_rise", "p_c_rel_error"):
        assert unit_of(name) == "-", name
    assert unit_of("kappa_sim") == unit_of("kappa_duct") == "m^2"
    assert unit_of("h_w") == "m" and unit_of("p_c_mean") == unit_of("p_c_reference") == "Pa"
    assert unit_of("some_new_angle_deg") == "deg" and unit_of("p_c_something") == "Pa"
    assert isinstance(plotting.UNITS, dict)


def test_point_labels_do_not_overlap():
    fig, axes = new_figure()
    ax = axes[0, 0]
    xs = np.array([1.0, 1.02, 1.04, 1.06, 5.0])
    ys = np.array([1e-2, 1.02e-2, 1.04e-2, 1.0e-2, 1e-3])
    plot_series(ax, xs, ys, log_y=True, marker="o", ls="none")
    ax.set_xscale("log")
    anns = annotate_points(ax, xs, ys, ["10", "14", "20", "28", "40"])
    from matplotlib.text import Text

    fig.canvas.draw()
    r = fig.canvas.get_renderer()
    boxes = [Text.get_window_extent(a, r) for a in anns]  # the label text (not its leader line)
    assert len(boxes) == 5
    for i in range(len(boxes)):
        for j in range(i):
            assert not boxes[i].overlaps(boxes[j]), (anns[i].get_text(), anns[j].get_text())
