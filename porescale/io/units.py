"""Units and descriptions of what a run file stores (the ``units`` / ``description`` attributes).

Unit strings are plain ASCII (``m``, ``m/s``, ``Pa``, ``kg/m^3``, ``1/m``, ``m^2/s``, ``deg``);
``"-"`` marks a dimensionless number (ratios, relative errors, counts, labels, ids, flags: the
convention of ``porescale.plotting``) and ``""`` a quantity whose unit is not known (a plugin's
field or diagnostic that no table names).
The runs are two-dimensional: quantities "per unit depth" keep the 2D unit (a particle volume is
an area [m^2], the kinetic energy an energy per unit depth [J/m]).

* :func:`field_units` / :func:`field_description`: per-particle fields (core and extras);
* :func:`diagnostic_units`: the scalar diagnostics: the table :data:`DIAGNOSTICS` (checked against
  the models' docstrings) and the rules :data:`DIAGNOSTIC_RULES`, then
  ``porescale.plotting.unit_of`` (the plots' table and rules).

A writer records each unit in the file when the name first appears, so a file keeps the units it
was written with; a reader of a file from before units were stored (format version 1) falls back
to these tables.
"""

from __future__ import annotations

import re

#: the datasets of the fixed layout: path -> (units, description)
DATASETS: dict[str, tuple[str, str]] = {
    "snapshots/time": ("s", "simulated time of each snapshot"),
    "snapshots/step": ("-", "time step number of each snapshot"),
    "snapshots/offset": ("-", "first row of each snapshot in the /particles datasets"),
    "snapshots/count": ("-", "number of particles in each snapshot (its rows in /particles)"),
    "snapshots/extra_present": ("-", "1 where extra field e (column e, named in attrs columns) is written in "
                                     "snapshot s"),
    "diagnostics/time": ("s", "simulated time of each diagnostics row"),
    "diagnostics/step": ("-", "time step number of each diagnostics row"),
    "diagnostics/values": ("", "one column per diagnostic (names in attrs columns, units in attrs units, "
                               "NaN where a row lacks it)"),
    "particles/extra_float": ("", "floating-point extra fields, one column per component (field names in "
                                  "attrs columns, units in attrs units)"),
    "particles/extra_int": ("", "integer and boolean extra fields, one column per component (field names in "
                                "attrs columns, units in attrs units, original dtype in attrs dtypes)"),
    "commit": ("-", "[n_snapshots, n_diagnostic_rows, schema_nbytes, closed]: what a reader may trust"),
    "schema": ("", "the writer's append-only log of extra fields and diagnostic columns (JSON lines)"),
    "config": ("", "the resolved run config (JSON)"),
    "metadata": ("", "run metadata: versions, models, plan, notes (JSON)"),
}

#: per-particle fields: name -> (units, description)
FIELDS: dict[str, tuple[str, str]] = {
    # core (every snapshot)
    "position": ("m", "particle position (x, y)"),
    "velocity": ("m/s", "particle velocity (v_x, v_y)"),
    "pressure": ("Pa", "physical pressure p"),
    "phase": ("-", "phase id: 0 wetting (w), 1 non-wetting (n), 2 solid"),
    "ident": ("-", "particle id, unique over the run (open boundaries remove and add particles)"),
    # selectable extras (porescale.io.fields)
    "pressure_reduced": ("Pa", "reduced pressure p' = p - offset[phase] that the projection solves for "
                               "(only in runs with per-phase pressure offsets)"),
    "ghost_of": ("-", "row (in the same snapshot) of the real particle a ghost mirrors; -1 for real particles"),
    "density": ("kg/m^3", "particle density rho"),
    "volume": ("m^2", "particle volume V (2D: an area per unit depth)"),
    "viscosity": ("Pa s", "dynamic viscosity mu"),
    "colour": ("-", "colour function c: 0 wetting, 1 non-wetting, NaN on walls"),
    "colour_normal": ("1/m", "interface normal n_wn = sum_j V_j (c_j - c_i) grad W_ij (Kunz Eq. 9), w -> n"),
    "wall_normal": ("-", "unit wall normal (solid -> fluid) at fluid particles next to a wall, else 0"),
    "curvature": ("1/m", "interface curvature kappa = -div n^ (the surface-tension model's, with its "
                         "curvature offsets; 0 off the interface)"),
    "contact_line": ("-", "1 where the contact-line force acts (delta_wns > 0), else 0"),
    # scene fields of the built-in scenes
    "vorticity": ("1/s", "vorticity dv_y/dx - dv_x/dy"),
    "divergence": ("1/s", "velocity divergence"),
    "u_exact": ("m/s", "exact velocity of the reference solution"),
    "x_solved": ("m", "x at which the particle's pressure was solved (NaN: not in the last solve)"),
    "u_reference": ("m/s", "reference (depth-averaged) velocity profile"),
}

#: per-particle fields in which NaN marks "not defined here" (their description says where): a
#: snapshot may hold those NaN; any other non-finite value stops the run (porescale.io.fields.check_finite)
NAN_MARKED_FIELDS: frozenset[str] = frozenset({"colour", "x_solved"})

#: scalar diagnostics by exact name -> units
DIAGNOSTICS: dict[str, str] = {
    "time": "s", "step": "-", "dt": "s", "particles": "-", "correction_fallbacks": "-",
    "kinetic_energy": "J/m", "max_speed": "m/s", "mean_velocity": "m/s", "v_y_max": "m/s",
    "inflow_velocity": "m/s", "volume_flux": "m^3/s", "max_speed_ratio": "-",
    # errors against references (relative unless named otherwise)
    "decay_error": "-", "velocity_l1_error": "-", "laplace_error": "-", "laplace_error_mean_late": "-",
    "velocity_error_mean": "-", "pressure_error": "-", "pressure_error_max": "-", "pressure_profile_error": "-",
    "pressure_profile_error_end_positions": "-", "vorticity_error_max": "-", "position_error_max": "-",
    "divergence_max": "-", "t_star": "-", "density_error_max": "-", "di_shift_over_advection": "-",
    "transient_rel_error": "-", "kappa_rel_error": "-", "profile_rel_l2_error": "-",
    "kappa_sim": "m^2", "kappa_reduced": "m^2", "kappa_duct": "m^2",
    # two-phase
    "pressure_jump": "Pa", "capillary_number": "-", "drop_radius": "m", "drop_height": "m",
    "interface_particles": "-", "curvature_median": "1/m", "mixing_index": "-", "fit_radius": "m",
    "fit_points": "-", "fit_residual_over_dx": "-", "h_w": "m", "h_eq": "m", "h_w_reduced_model": "m",
    "h_w_over_h_eq": "-", "h_w_error_over_rise": "-", "contact_line_height": "m",
    "clf_particles": "-", "clf_delta_sum": "-",
    "surface_force_x": "N/m", "surface_force_y": "N/m", "contact_line_force_x": "N/m", "contact_line_force_y": "N/m",
    # drainage
    "S_w": "-", "S_w_region": "-", "p_in": "Pa", "p_out": "Pa", "p_c_interfaces": "Pa", "p_n_interfaces": "Pa",
    "p_w_interfaces": "Pa", "p_c_planes": "Pa", "p_c_mean": "Pa", "p_c_reference": "Pa",
    "L_wn_h": "m", "L_wn_v": "m", "A_wn": "m^2", "L_ws_h": "m", "A_ws": "m^2", "F": "J", "a_wn": "1/m",
    "pore_volume": "m^3",
    "pi_inflow_velocity": "m/s", "pi_setpoint": "m/s", "pi_p_in": "Pa", "pi_dp": "Pa",
    "qs_relaxing": "-", "qs_stage": "-", "qs_S_w": "-", "nonwetting_gap_to_outlet": "m",
    "shift_max": "-", "shift_mean": "-", "shift_capped": "-",
}

#: (regular expression, units) tried in order for names the table does not hold
DIAGNOSTIC_RULES: tuple[tuple[str, str], ...] = (
    (r".*_deg$", "deg"),
    (r"^dt_.*", "s"),
    (r".*_(setup|solve)_time$", "s"),
    (r".*_(iterations|residual|fallback)$", "-"),
    (r"^n_.*", "-"),
    (r".*(_rel_error|_error_over_.*|_over_dx|_ratio)$", "-"),
    (r"^flux_.*", "m^2/s"),
    (r".*_(inserted|removed)_volume$", "m^2"),
)


def field_units(name: str) -> str:
    """The units of the per-particle field ``name`` ("" when not known)."""
    return FIELDS.get(name, ("", ""))[0]


def field_description(name: str) -> str:
    return FIELDS.get(name, ("", ""))[1]


def _plotting_unit(name: str) -> str:
    try:
        from porescale.plotting import unit_of
    except ImportError:
        return ""
    try:
        unit = unit_of(name)
    except Exception:  # noqa: BLE001 - the plots' table is a convenience, never a failure of the output
        return ""
    return unit if isinstance(unit, str) else ""


def diagnostic_units(name: str) -> str:
    """The units of the diagnostic ``name``: :data:`DIAGNOSTICS`, else :data:`DIAGNOSTIC_RULES`,
    else the plots' ``porescale.plotting.unit_of``, else ""."""
    if name in DIAGNOSTICS:
        return DIAGNOSTICS[name]
    for pattern, unit in DIAGNOSTIC_RULES:
        if re.match(pattern, name):
            return unit
    return _plotting_unit(name)


def with_units(name: str, units: str) -> str:
    """A column header ``name [units]`` (just ``name`` when the units are not known)."""
    return f"{name} [{units}]" if units else name
