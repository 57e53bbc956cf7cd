"""Drainage diagnostics of Kunz et al. (2015) Sect. 4.2.2, Eq. 31-36, and the interface capillary
pressure: the diagnostic plugin ``interfacial_areas`` (docs/models.md, "Drainage diagnostics").

All sums run over the real fluid particles (ghosts of open boundaries excluded) whose x lies in
``region`` = [x_lo, x_hi] (default: all of them); V_i is the particle volume (Kunz: V_0 = dx^2,
an area per unit depth in 2D).

* ``S_w_region`` = sum_w V_i / sum_fluid V_i (named apart from a scene's own ``S_w``).
* Eq. 32, ``L_wn_h`` = sum_i |n_wn,i| V_i over the fluid particles of **both** phases, n_wn the
  field ``colour_normal`` (Eq. 9 with |c| = 1).  The SPH colour c~ = sum_j V_j c_j W_ij rises by
  one across the interface, so |grad c~| integrates to one along any path across it and its
  integral over the plane is the interface length; Eq. 9 is grad c~ on both sides (on the n side
  minus c_i grad sum_j V_j W_ij, which vanishes on a full support), each side carrying about half.
* Eq. 33, ``L_wn_v`` = a (pi - 2 theta0) / (2 cos theta0): the arc of the vertical meniscus between
  the top and bottom plates (radius a / (2 cos theta0), opening angle pi - 2 theta0); its limit a
  at theta0 = 90 deg.  a = 100 um, theta0 = 45 deg: 111.07 um (the paper's 111 um, rounded).
* Eq. 34, ``A_wn`` = L_wn_h L_wn_v.
* Eq. 35, ``A_ws`` = L_ws_h a + 2 sum_w V_i: the side walls (wetted contact length times the depth)
  plus the wetted top and bottom plates.  ``L_ws_h`` = sum_{i in w} |n_ws,i| V_i with |n_ws| twice
  the field ``solid_gradient``, the SPH gradient of the solid indicator s (1 on solid particles),
  grad s~_i = sum_{j solid} V_j grad_i W_ij with the configured (corrected) gradient.  It is
  evaluated on fluid particles only (a solid particle has no phase to tell whether w or n touches
  it), and on the fluid side s~ falls from 1/2 at the wall surface to 0 (a symmetric support, the
  wall at least one support thick), so the fluid particles carry half of the delta: hence the 2.
  On a lattice mirror-symmetric about the wall surface the corrected sum is exactly one half per
  unit length (the plain kernel gradient: 0.4997; tests/test_interfacial_areas.py).
* Eq. 31, ``F`` = A_wn sigma_wn - A_ws (sigma_ns - sigma_ws) with Young's law
  sigma_ns - sigma_ws = sigma_wn cos theta0 (the constant of Eq. 31 left out); sigma_wn is the
  scene's ``sim.setup.sigma`` in N/m, so F is in J.
* ``a_wn`` = A_wn / (sum_fluid V_i a): the specific interfacial area [1/m] of the pc-Sw-awn curves;
  ``pore_volume`` = sum_fluid V_i a [m^3] (the fluid volume of the region).
* ``p_c_interfaces``: the capillary pressure from the pressure difference at the interfaces
  between the continuous phases (Kunz Sect. 4.2.2, end); see :func:`interface_capillary_pressure`.

Counts: ``n_interface_particles`` (|n_wn| > 0 in the region), ``n_wetted_wall_particles``
(wetting particles with |n_ws| > 0), ``n_components_w`` / ``n_components_n`` (connected pieces of
each phase over the whole domain), ``n_continuous_w`` / ``n_continuous_n`` (particles in the
continuous phases), ``n_pc_band_w`` / ``n_pc_band_n`` (particles in the pressure bands).  A phase
that is absent gives zeros, never NaN (the engine stops on a non-finite diagnostic).

The plugin needs two fluid phases (``capabilities.scene_needs``): in a one-phase scene the engine leaves it out
with a note, so neither the colour gradient nor the solid gradient is computed.
"""

from __future__ import annotations

import math
from typing import Literal

import numba as nb
import numpy as np
from pydantic import BaseModel, ConfigDict, Field, model_validator

from porescale.fields import FieldDef, register_field
from porescale.hooks import hookimpl
from porescale.interfaces import DiagnosticBase
from porescale.particles import Phase


# ---------------------------------------------------------------------------------------------
# the solid-indicator gradient (a shared field)
# ---------------------------------------------------------------------------------------------
@nb.njit(cache=True, parallel=True)
def solid_indicator_gradient(ptr, idx, grad, volume, is_solid, rows, out):
    """``out[i] = sum_{j solid} V_j grad[k]`` for ``rows[i]`` (s_j = 1 on solid j, s_i = 0 on the
    fluid row i, so this is sum_j V_j (s_j - s_i) grad_i W_ij), else 0."""
    n = ptr.shape[0] - 1
    for i in nb.prange(n):
        gx = 0.0
        gy = 0.0
        if rows[i]:
            for k in range(ptr[i], ptr[i + 1]):
                j = idx[k]
                if is_solid[j]:
                    gx += volume[j] * grad[k, 0]
                    gy += volume[j] * grad[k, 1]
        out[i, 0] = gx
        out[i, 1] = gy


def _solid_gradient(sim) -> np.ndarray:
    p = sim.particles
    out = np.zeros((p.count, 2))
    solid = p.phase == Phase.SOLID
    if solid.any():
        solid_indicator_gradient(sim.pairs.ptr, sim.pairs.idx, sim.pairs.grad_corr, p.volume, solid,
                                 p.real_fluid_mask, out)
    return out


register_field(FieldDef("solid_gradient", compute=_solid_gradient,
                        description="grad s = sum_{j solid} V_j grad W_ij (the configured corrected gradient) at "
                                    "real fluid particles, pointing into the solid (zeros without walls)"))


# ---------------------------------------------------------------------------------------------
# connected components of one phase and the distance levels from the interface
# ---------------------------------------------------------------------------------------------
@nb.njit(cache=True)
def _find(parent, i):
    root = i
    while parent[root] != root:
        root = parent[root]
    while parent[i] != root:  # path compression
        nxt = parent[i]
        parent[i] = root
        i = nxt
    return root


@nb.njit(cache=True)
def phase_components(ptr, idx, r, phase, active, link, labels):
    """Connected components of the ``active`` particles, linked by the pairs with ``r < link``
    between particles of the same phase (union-find over the CSR list).  ``labels[i]`` = component
    number 0..m-1 (in the order of the first particle), -1 for inactive rows; returns m."""
    n = ptr.shape[0] - 1
    parent = np.arange(n)
    for i in range(n):
        if not active[i]:
            continue
        for k in range(ptr[i], ptr[i + 1]):
            j = idx[k]
            if j > i and active[j] and phase[j] == phase[i] and r[k] < link:
                a = _find(parent, i)
                b = _find(parent, j)
                if a != b:
                    if a < b:
                        parent[b] = a
                    else:
                        parent[a] = b
    m = 0
    root_label = np.full(n, -1, dtype=np.int64)
    for i in range(n):
        if not active[i]:
            labels[i] = -1
            continue
        root = _find(parent, i)
        if root_label[root] < 0:
            root_label[root] = m
            m += 1
        labels[i] = root_label[root]
    return m


@nb.njit(cache=True, parallel=True)
def _seeds_and_taint(ptr, idx, phase, is_fluid, main, seed_rows, level, tainted):
    """Per real fluid row i: ``tainted[i]`` when a fluid neighbour (any component) has the other
    phase, i.e. i is inside some smeared interface; ``level[i] = 0`` when i is in a continuous
    phase (``main``), in ``seed_rows``, and has a neighbour of the other continuous phase."""
    n = ptr.shape[0] - 1
    for i in nb.prange(n):
        level[i] = -1
        tainted[i] = False
        if not is_fluid[i]:
            continue
        other = False
        seed = False
        for k in range(ptr[i], ptr[i + 1]):
            j = idx[k]
            if is_fluid[j] and phase[j] != phase[i]:
                other = True
                if main[i] and main[j]:
                    seed = True
        tainted[i] = other
        if seed and seed_rows[i]:
            level[i] = 0


@nb.njit(cache=True)
def _grow_levels(ptr, idx, phase, main, level, n_levels):
    """Level L = 1..n_levels: particles of a continuous phase, not yet levelled, with a neighbour
    (within the kernel support) of the same phase at level L - 1."""
    n = ptr.shape[0] - 1
    for lev in range(1, n_levels + 1):
        for i in range(n):
            if level[i] >= 0 or not main[i]:
                continue
            for k in range(ptr[i], ptr[i + 1]):
                j = idx[k]
                if level[j] == lev - 1 and phase[j] == phase[i]:
                    level[i] = lev
                    break


def _component_stats(labels, m, active, weights, x, lo_edge, hi_edge):
    lab = labels[active]
    size = np.bincount(lab, weights=weights[active], minlength=m)
    touch_lo = np.bincount(lab, weights=(x[active] <= lo_edge).astype(np.float64), minlength=m) > 0
    touch_hi = np.bincount(lab, weights=(x[active] >= hi_edge).astype(np.float64), minlength=m) > 0
    return size, touch_lo, touch_hi


def interface_capillary_pressure(sim, region=None, continuous: str = "auto", link: float = 1.5,
                                 band: tuple[int, int] = (1, 1)) -> dict[str, float]:
    """p_c = <p>_n - <p>_w over pressure bands next to the interfaces between the continuous
    wetting and non-wetting phase (Kunz Sect. 4.2.2: intrusions of the wetting phase do not count).

    1. Components: the real fluid particles of each phase are split into connected pieces, two
       particles of one phase being linked when closer than ``link`` dx (1.5: the lattice's axis
       and diagonal neighbours; a film of the other phase one particle thick separates two pieces).
    2. The continuous phases: ``"sides"``: the n pieces reaching the inflow edge x_lo and the w
       pieces reaching the outflow edge x_hi (a particle within ``link`` dx of the edge or beyond
       it; the region's edges, else the box's); ``"largest"``: the largest piece (by volume) of
       each phase, for closed or periodic scenes; ``"all"``: every piece (no filtering, for
       comparison); ``"auto"``: ``"sides"`` when a region is given, else ``"largest"``.
    3. Levels: level 0 are the particles of a continuous phase inside the region with a neighbour
       (within the kernel support) of the other continuous phase: the smeared CSF jump; level L
       the same-phase particles within one support of level L - 1, so level L lies between L and
       L + 1 supports from the interface.
    4. The bands are the levels ``band[0]..band[1]`` (default 1: one to two supports away) without
       any other-phase neighbour (so a particle inside the smear of an intrusion is left out);
       the means are volume-weighted over the physical pressure ``sim.physical_pressure()``.

    The pressure is whatever the scheme leaves in ``pressure``; with the constant vertical
    curvature of Eq. 30 in the surface force it includes that part.  Empty bands give 0 (and
    their count 0)."""
    p = sim.particles
    pairs = sim.pairs
    n = p.count
    real = p.real_fluid_mask
    fluid = p.fluid_mask
    x = p.position[:, 0]
    dx = float(sim.dx)
    phase = p.phase
    if region is None:
        lo, hi = float(sim.setup.box_lo[0]), float(sim.setup.box_hi[0])
        in_region = real
    else:
        lo, hi = float(region[0]), float(region[1])
        in_region = real & (x >= lo) & (x <= hi)
    if continuous == "auto":
        continuous = "sides" if region is not None else "largest"
    labels = np.empty(n, dtype=np.int64)
    out: dict[str, float] = {}
    main = np.zeros(n, dtype=bool)
    for ph, tag in ((Phase.WETTING, "w"), (Phase.NONWETTING, "n")):
        active = real & (phase == ph)
        m = phase_components(pairs.ptr, pairs.idx, pairs.r, phase, active, link * dx, labels)
        out[f"n_components_{tag}"] = float(m)
        if m == 0:
            out[f"n_continuous_{tag}"] = 0.0
            continue
        size, touch_lo, touch_hi = _component_stats(labels, m, active, p.volume, x, lo + link * dx,
                                                    hi - link * dx)
        if continuous == "all":
            keep = np.ones(m, dtype=bool)
        elif continuous == "largest":
            keep = np.zeros(m, dtype=bool)
            keep[int(np.argmax(size))] = True
        elif continuous == "sides":
            keep = touch_lo if ph == Phase.NONWETTING else touch_hi
        else:
            raise ValueError(f"continuous: {continuous!r} is not one of auto, sides, largest, all")
        sel = active.copy()
        sel[active] = keep[labels[active]]
        main |= sel
        out[f"n_continuous_{tag}"] = float(np.count_nonzero(sel))
    level = np.empty(n, dtype=np.int64)
    tainted = np.empty(n, dtype=np.bool_)
    _seeds_and_taint(pairs.ptr, pairs.idx, phase, fluid, main, in_region, level, tainted)
    _grow_levels(pairs.ptr, pairs.idx, phase, main, level, int(band[1]))
    in_band = main & ~tainted & (level >= band[0]) & (level <= band[1])
    means = {}
    # the physical pressure: the reduced one plus the phase offsets (vertical curvature as a
    # pressure offset), so p_c includes the vertical term either way
    pressure = sim.physical_pressure()
    for ph, tag in ((Phase.WETTING, "w"), (Phase.NONWETTING, "n")):
        b = in_band & (phase == ph)
        vol = float(np.sum(p.volume[b]))
        out[f"n_pc_band_{tag}"] = float(np.count_nonzero(b))
        means[tag] = float(np.sum(p.volume[b] * pressure[b]) / vol) if vol > 0.0 else None
    ok = means["w"] is not None and means["n"] is not None
    out["p_c_interfaces"] = means["n"] - means["w"] if ok else 0.0
    out["p_n_interfaces"] = means["n"] if means["n"] is not None else 0.0
    out["p_w_interfaces"] = means["w"] if means["w"] is not None else 0.0
    return out


# ---------------------------------------------------------------------------------------------
# the plugin
# ---------------------------------------------------------------------------------------------
def vertical_interface_length(depth: float, theta0_deg: float) -> float:
    """Kunz Eq. 33: L_wn,v = a (pi - 2 theta0) / (2 cos theta0), the arc of the meniscus across the
    depth a with contact angle theta0 on both plates (limit a at 90 deg)."""
    th = math.radians(theta0_deg)
    c = math.cos(th)
    if abs(c) < 1e-12:
        return float(depth)
    return float(depth * (math.pi - 2.0 * th) / (2.0 * c))


class InterfacialAreasParams(BaseModel):
    model_config = ConfigDict(extra="forbid")
    depth: float = Field(100e-6, gt=0.0, description="depth a of the micro-model [m] (Eq. 33, 35)")
    theta0: float = Field(45.0, gt=0.0, lt=180.0, description="static contact angle through w on the top and bottom "
                                                              "plates [deg] (Eq. 31, 33)")
    region: tuple[float, float] | Literal["porous"] | None = Field(
        None, description="x-range [x_lo, x_hi] of the sums [m]; 'porous': the scene's porous_region(); null: all "
                          "particles")
    continuous: Literal["auto", "sides", "largest", "all"] = Field(
        "auto", description="how p_c finds the continuous phases: sides, largest, all; auto: sides with a region, "
                            "else largest")
    link: float = Field(1.5, gt=0.0, description="particles of one phase closer than this many dx are connected")
    band: tuple[int, int] = Field((1, 1), description="levels (in kernel supports from the interface) of the "
                                                      "pressure bands of p_c, first and last")

    @model_validator(mode="after")
    def _check(self):
        if isinstance(self.region, tuple) and not self.region[0] < self.region[1]:
            raise ValueError("region: x_lo must be below x_hi")
        if not 1 <= self.band[0] <= self.band[1]:
            raise ValueError("band: need 1 <= first <= last (level 0 is the smeared jump itself)")
        return self


class InterfacialAreas(DiagnosticBase):
    """Kunz Eq. 31-36 (S_w, L_wn, A_wn, A_ws, F, a_wn) and the capillary pressure at the continuous interfaces."""

    name = "interfacial_areas"
    Params = InterfacialAreasParams
    requires = ("colour_normal", "solid_gradient")
    capabilities = DiagnosticBase.capabilities.replace(scene_needs=("two_phase",))

    def region(self, sim) -> tuple[float, float] | None:
        """The x-range of the sums: the configured one, or the scene's porous part for 'porous'."""
        if self.params.region != "porous":
            return self.params.region
        if not sim.scene.provides("porous_region"):
            from porescale.errors import ConfigError

            raise ConfigError([f"models.params.interfacial_areas.region: 'porous' needs a scene with a porous "
                               f"region; scene {sim.scene.name!r} has none (give [x_lo, x_hi])"])
        lo, hi = sim.scene.porous_region()
        return float(lo), float(hi)

    def compute(self, sim) -> dict[str, float]:
        P = self.params
        region = self.region(sim)
        p = sim.particles
        if sim.pairs is None or sim.pairs.ptr.shape[0] - 1 != p.count:
            raise RuntimeError("interfacial_areas: the pair cache does not match the particles "
                               "(compute after sim.update_pairs())")
        real = p.real_fluid_mask
        if region is None:
            rows = real
        else:
            x = p.position[:, 0]
            rows = real & (x >= region[0]) & (x <= region[1])
        vol = p.volume
        wet = rows & (p.phase == Phase.WETTING)
        v_fluid = float(np.sum(vol[rows]))
        v_w = float(np.sum(vol[wet]))
        cn = sim.fields["colour_normal"]
        sg = sim.fields["solid_gradient"]
        mag_wn = np.hypot(cn[:, 0], cn[:, 1])
        mag_ws = 2.0 * np.hypot(sg[:, 0], sg[:, 1])
        L_wn_h = float(np.sum(mag_wn[rows] * vol[rows]))
        L_ws_h = float(np.sum(mag_ws[wet] * vol[wet]))
        L_wn_v = vertical_interface_length(P.depth, P.theta0)
        A_wn = L_wn_h * L_wn_v
        A_ws = L_ws_h * P.depth + 2.0 * v_w
        sigma = float(sim.setup.sigma or 0.0)
        F = A_wn * sigma - A_ws * sigma * math.cos(math.radians(P.theta0))
        out = {
            "S_w_region": v_w / v_fluid if v_fluid > 0.0 else 0.0,
            "L_wn_h": L_wn_h,
            "L_wn_v": L_wn_v,
            "A_wn": A_wn,
            "L_ws_h": L_ws_h,
            "A_ws": A_ws,
            "F": F,
            "a_wn": A_wn / (v_fluid * P.depth) if v_fluid > 0.0 else 0.0,
            "pore_volume": v_fluid * P.depth,
            "n_interface_particles": float(np.count_nonzero(mag_wn[rows] > 0.0)),
            "n_wetted_wall_particles": float(np.count_nonzero(mag_ws[wet] > 0.0)),
        }
        out.update(interface_capillary_pressure(sim, region, P.continuous, P.link, P.band))
        return out


@hookimpl
def porescale_diagnostics():
    return [InterfacialAreas]
