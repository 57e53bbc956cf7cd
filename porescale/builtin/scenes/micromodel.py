"""Scene ``micromodel_drainage``: drainage of a random-pillar micro-model, Kunz et al. (2015) Sect. 4.2.

Kunz Sect. 4.2 simulate the PDMS micro-model of Sect. 2.1 (Fig. 1; 2.5 mm x 1 mm, mean pore diameter
160 um, depth a = 100 um) in 2D: the domain is l = 3.48 mm long including an inflow channel, 1200 x 362
particles at dx = 2.9 um.  The model is initially filled with the wetting phase (Fluorinert FC-43,
1800 kg/m^3, 4.7e-3 Pa s), the inflow channel with the non-wetting phase (water, 1000 kg/m^3,
1.0e-3 Pa s), sigma = 0.055 N/m, theta0 = 45 deg; water is pushed in by a fixed pressure
difference dp between inlet and outlet (Sect. 4.2.2: 1.678 ... 5.778 kPa, compared with the
experiment at 1.86 kPa).  No gravity: the micro-model lies flat.  The third dimension enters
through the dimension-reduction terms of Sect. 4.2.1 (``hele_shaw``, Eq. 25; ``vertical_curvature``,
Eq. 29-30), selected in the config.

Layout along x (y across, walls at y = 0 and y = width):

* ``0 <= x < inflow_length``: the inflow channel (default 0.98 mm = 3.48 - 2.5 mm), water;
* ``inflow_length <= x <= L``: the micro-model (``porescale.micromodel``: random pillars from
  ``seed``/``porosity``/..., a list of pillars or a pillar layout file, e.g. the shipped
  ``kunz2015_reference``, or an image), FC-43; L = inflow_length + length rounded to whole
  spacings;
* inlet plane x = 0 (open, normal (-1, 0), p_in = p_out + dp) and outlet plane x = L
  (open, normal (+1, 0), p_out), both reservoirs that may take in fluid, by mirrored ghosts
  (``mirrored_dirichlet``, Eq. 22-23);
* wall particles (Morris no-slip, Sect. 3.4.1): ``wall_layers`` rows above and below (covering the
  kernel support, continued one support plus a spacing beyond both open planes, as in
  ``capillary_rise``) and, in the pillars, only the solid lattice points less than one kernel
  support plus one spacing deep (the pillar cores are empty: no fluid particle can see them).

Every particle sits on the cell-centred lattice of spacing dx; the width must be a whole number of
spacings (dx = width / particles_across by default: 86 across, dx = 11.6 um, 4x the paper's).
Initial state: at rest, pressure linear from p_in to p_out.

Diagnostics: ``S_w`` (wetting area / fluid area of the real particles in the porous part, by
particle volume; Kunz Fig. 9, 15), ``inflow_velocity`` (mean x-velocity of the real fluid particles
in the inflow channel), ``volume_flux`` (with a dimension-reduction term that has a depth a:
inflow_velocity x width x a [m^3/s], the 2D velocity being the depth average), ``p_in``, ``p_out``
(the plane pressures in force: a controller may change ``p_in``).

``single_phase: true`` fills the inflow channel and the micro-model with water: the single-phase
flux of Kunz Sect. 5 (0.88 ml/min simulated, 0.32 ml/min measured at dp = 1.86 kPa), from which
the permeability ratio of the RSP rescaling (Eq. 37) follows; the config then selects no surface
tension or contact-line model.

There is no analytic reference for the whole drainage.  ``reference_errors`` are two checks that
must hold whatever the layout (volume balance, invaded throats) and the breakthrough measures:

* ``volume_balance_error``: |net volume in at the inlet - net volume out at the outlet| over the
  pore volume of the porous part (incompressible flow: what enters must leave);
* ``breakthrough_time``, ``breakthrough_saturation`` (a run that ended at breakthrough), and with
  the scene parameter ``reference_breakthrough`` (t, S_w) of a reference run (the reference models
  at a finer resolution) ``breakthrough_time_error`` |t - t_ref| / t_ref and
  ``breakthrough_saturation_error`` |S_w - S_w,ref|: the model comparison's measures on the drainage
  (configs/compare/mini_drainage_models.yaml);
* ``invaded_above_entry_pressure`` (pillar models only): the number of throats invaded at the end
  (non-wetting fraction > 1/2 within one spacing of the throat segment,
  ``porescale.analysis.throat_occupancy``) whose Eq. 29-30 entry pressure
  sigma cos(theta0) (2/b + 2/a) exceeds the largest p_in - p_out of the run: no such throat can be
  invaded (a = the ``cell_depth()`` of the selected dimension-reduction term that adds a capillary
  pressure jump, ``vertical_curvature``; without one the in-plane term alone).
"""

from __future__ import annotations

import math
from typing import Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, field_validator, model_validator

from porescale.errors import ConfigError
from porescale.geometry import check_wall_layers, spacings_across
from porescale.hooks import hookimpl
from porescale.interfaces import OpenBoundary, SceneBase, SceneSetup
from porescale.particles import ParticleSet, Phase

#: the paper's spacing (Kunz Sect. 4.2: 1200 x 362 particles, 2.9 x 2.9 um each)
KUNZ_DX = 2.9e-6


class MicromodelDrainageParams(BaseModel):
    model_config = ConfigDict(extra="forbid")
    geometry: Literal["random_pillars", "pillars", "image"] = Field(
        "random_pillars", description="random_pillars (seed, porosity, radii, min_throat), pillars (a list of "
                                      "circles) or image (a PNG)")
    pillars: list[tuple[float, float, float]] | None = Field(
        None, description="geometry: pillars: [x, y, r] per pillar [m]; x from the porous part's start, y from the "
                          "bottom wall")
    pillars_file: str | None = Field(
        None, description="geometry: pillars: a pillar layout file (JSON, porescale.micromodel.layout) or the name of "
                          "a shipped one (kunz2015_reference); its length and width replace the defaults")
    length: float = Field(2.5e-3, gt=0.0, description="length of the micro-model (porous part) [m] (random_pillars, "
                                                      "pillars; a pillars_file has its own)")
    width: float = Field(1.0e-3, gt=0.0, description="width between the top and bottom walls [m] (random_pillars, "
                                                     "pillars; a pillars_file has its own)")
    inflow_length: float = Field(0.98e-3, gt=0.0, description="length of the inflow channel before the porous part "
                                                              "[m]")
    seed: int = Field(3, ge=0, description="random seed of the pillar layout")
    porosity: float = Field(0.6, gt=0.0, lt=1.0, description="porosity of the porous part (random_pillars)")
    radius_min: float = Field(80e-6, gt=0.0, description="smallest pillar radius [m]")
    radius_max: float = Field(160e-6, gt=0.0, description="largest pillar radius [m]")
    min_throat: float = Field(60e-6, gt=0.0, description="smallest gap between pillars and to the walls [m]")
    image: str | None = Field(None, description="PNG of the porous part (geometry: image): solid dark, its top and "
                                                "bottom edges are the walls")
    pixel_size: float | None = Field(None, gt=0.0, description="pixel size of the image [m]")
    dp: float = Field(1.86e3, ge=0.0, description="p_in - p_out [Pa]; >= 0: the inlet only inserts particles")
    p_out: float = Field(1.0e3, description="pressure at the outlet plane [Pa]")
    sigma: float = Field(0.055, gt=0.0, description="surface tension sigma_wn [N/m]")
    theta0: float = Field(45.0, gt=0.0, lt=180.0, description="static contact angle through w [deg]")
    rho_w: float = Field(1800.0, gt=0.0, description="density of the wetting phase (Fluorinert FC-43) [kg/m^3]")
    mu_w: float = Field(4.7e-3, gt=0.0, description="viscosity of the wetting phase [Pa s]")
    rho_n: float = Field(1000.0, gt=0.0, description="density of the non-wetting phase (water) [kg/m^3]")
    mu_n: float = Field(1.0e-3, gt=0.0, description="viscosity of the non-wetting phase [Pa s]")
    particles_across: int = Field(86, ge=8, description="spacings across the width when resolution.dx is not given")
    wall_layers: int | None = Field(None, ge=1, description="rows of wall particles above and below; null: enough "
                                                            "for the kernel support plus one spacing")
    initial_pressure: Literal["linear", "uniform"] = Field(
        "linear", description="initial pressure: linear from p_in to p_out, or p_out everywhere")
    reference_breakthrough: tuple[float, float] | None = Field(
        None, description="(t [s], S_w) at breakthrough of a reference run: adds breakthrough_time_error and "
                          "breakthrough_saturation_error")
    single_phase: bool = Field(False, description="fill the whole domain with the non-wetting phase (water): the "
                                                  "single-phase flux of Kunz Sect. 5; no surface tension")

    @model_validator(mode="after")
    def _consistent(self):
        if self.radius_max < self.radius_min:
            raise ValueError(f"radius_max: {self.radius_max:g} m is below radius_min {self.radius_min:g} m")
        if self.geometry == "image" and (self.image is None or self.pixel_size is None):
            raise ValueError("image, pixel_size: both are required with geometry: image")
        if self.geometry == "pillars" and self.pillars_file is not None and self.pillars is not None:
            raise ValueError("pillars, pillars_file: give one of them, not both")
        if self.geometry == "pillars" and not self.pillars and self.pillars_file is None:
            raise ValueError("pillars: geometry: pillars needs a non-empty list of [x, y, r] or a pillars_file")
        if self.pillars_file is not None and self.geometry != "pillars":
            raise ValueError(f"pillars_file: is read with geometry: pillars only, not {self.geometry}")
        return self

    @field_validator("pillars")
    @classmethod
    def _positive_radii(cls, v):
        for k, (_, _, r) in enumerate(v or ()):
            if r <= 0.0:
                raise ValueError(f"pillar {k}: radius {r:g} m must be positive")
        return v


class MicromodelDrainage(SceneBase):
    """Drainage of a random-pillar micro-model at a fixed pressure difference (Kunz Sect. 4.2.2)."""

    name = "micromodel_drainage"
    Params = MicromodelDrainageParams
    capabilities = SceneBase.capabilities.replace(scene_provides=("wall_distance", "open_boundaries", "porous_region",
                                                                  "throats"))
    diagnostic_names = ("S_w", "inflow_velocity", "volume_flux", "p_in", "p_out")

    def __init__(self, params=None):
        super().__init__(params)
        self._mm = None  # the porous part, built on first use (micromodel())
        self._L: float | None = None  # x of the outlet plane once built
        self._dp_max = -math.inf  # the largest p_in - p_out seen by the diagnostics
        self._model_notes: list[str] = []

    # ---- geometry -----------------------------------------------------------------------
    def micromodel(self):
        """The porous part (``porescale.micromodel.MicroModel``, its own x from 0), built once."""
        if self._mm is None:
            from porescale.micromodel import GeometryError, MicroModel, random_micromodel

            P = self.params
            try:
                if P.geometry == "image":
                    self._mm = MicroModel.from_png(P.image, P.pixel_size)
                elif P.geometry == "pillars" and P.pillars_file is not None:
                    from porescale.micromodel import load_layout, resolve_layout

                    mm = load_layout(resolve_layout(P.pillars_file))
                    for name in ("length", "width"):
                        given, own = getattr(P, name), getattr(mm, name)
                        if name in P.model_fields_set and not math.isclose(given, own, rel_tol=1e-9):
                            raise GeometryError(name, f"{given:g} m differs from the {own:g} m of pillars_file "
                                                      f"{P.pillars_file} (leave it out to use the file's)")
                    self._mm = mm
                elif P.geometry == "pillars":
                    c = np.array([(x, y) for x, y, _ in P.pillars], dtype=float)
                    r = np.array([r for _, _, r in P.pillars], dtype=float)
                    mm = MicroModel(length=P.length, width=P.width, centres=c, radii=r)
                    gap = mm.min_gap()
                    if gap <= 0.0:
                        raise GeometryError("pillars", f"pillars overlap each other, a wall or an end of the porous "
                                                       f"part (smallest gap {gap:g} m)")
                    self._mm = MicroModel(length=P.length, width=P.width, centres=c, radii=r, min_throat=gap)
                else:
                    self._mm = random_micromodel(seed=P.seed, length=P.length, width=P.width, porosity=P.porosity,
                                                 radius_min=P.radius_min, radius_max=P.radius_max,
                                                 min_throat=P.min_throat)
            except GeometryError as exc:
                raise ConfigError([f"scene.params.{exc.field}: {exc.message}"]) from None
        return self._mm

    @property
    def width(self) -> float:
        return self.micromodel().width

    def total_length(self) -> float:
        """x of the outlet plane: inflow_length + length, rounded to whole spacings once built."""
        L = self._L
        return L if L is not None else self.params.inflow_length + self.micromodel().length

    def porous_region(self) -> tuple[float, float]:
        """(x_lo, x_hi) of the porous part, where S_w is measured."""
        return self.params.inflow_length, self.total_length()

    def inflow_channel(self) -> tuple[float, float]:
        return 0.0, self.params.inflow_length

    def p_in(self) -> float:
        return self.params.p_out + self.params.dp

    def wall_distance(self, position: np.ndarray):
        """Signed distance to the solid (positive in the fluid) and the unit normal into the fluid:
        the pillars of the porous part (shifted by inflow_length) and the walls y = 0, y = width,
        which run through the inflow channel too (``MicroModel.wall_distance``)."""
        pos = np.asarray(position, dtype=np.float64).reshape(-1, 2)
        local = pos - np.array([self.params.inflow_length, 0.0])
        return self.micromodel().wall_distance(local)

    def default_dx(self) -> float:
        return self.width / self.params.particles_across

    # ---- build --------------------------------------------------------------------------
    def _check(self, sim, dx: float, R: float) -> int:
        P = self.params
        spacings_across(self.width, dx, min_count=4, hint=" or scene.params.particles_across")
        mm = self.micromodel()
        if mm.is_image:
            t = mm.throat_widths()
            if t.size and float(t.min()) < 2.0 * dx:
                raise ConfigError([f"resolution.dx: {dx:g} m resolves the narrowest throat of the image "
                                   f"({float(t.min()):g} m) with fewer than 2 spacings"])
        elif P.geometry == "pillars" and mm.min_throat < 2.0 * dx:
            raise ConfigError([f"scene.params.pillars: the narrowest gap ({mm.min_throat:g} m) is less than "
                               f"2 dx = {2 * dx:g} m: a throat needs at least two particles across"])
        elif P.geometry == "random_pillars" and P.min_throat < 2.0 * dx:
            raise ConfigError([f"scene.params.min_throat: {P.min_throat:g} m is less than 2 dx = {2 * dx:g} m: "
                               f"a throat needs at least two particles across"])
        if P.inflow_length < 2.0 * R:
            raise ConfigError([f"scene.params.inflow_length: {P.inflow_length:g} m is shorter than two kernel "
                               f"supports ({2 * R:g} m): the inlet would act on the interface directly"])
        if P.single_phase:
            two_phase = [f"models.{kind}: {m.name}" for kind in ("surface_tension", "contact_line")
                         for m in sim.selected(kind)]
            if two_phase:
                raise ConfigError([f"scene.params.single_phase: the domain holds one phase; remove "
                                   f"{', '.join(two_phase)}"])
        layers = P.wall_layers if P.wall_layers is not None else int(math.ceil(R / dx + 0.5))
        check_wall_layers(layers, dx, R)
        self._notes_models(sim)
        return layers

    def _notes_models(self, sim) -> None:
        """Notes (not errors) where the dimension-reduction terms disagree with the scene."""
        self._model_notes = []
        for m in sim.selected("dimension_reduction"):
            th = m.plate_contact_angle()
            if th is not None and not math.isclose(th, self.params.theta0, abs_tol=1e-9):
                self._model_notes.append(f"{m.name}: the contact angle {th:g} deg on the top/bottom plates differs "
                                         f"from scene.params.theta0 = {self.params.theta0:g} deg on the pillars")

    def build(self, sim) -> SceneSetup:
        from porescale.builtin.scenes.wetting_common import _materials
        from porescale.geometry import square_lattice

        P = self.params
        dx = sim.dx
        R = sim.support_radius
        layers = self._check(sim, dx, R)
        W = self.width
        nx = max(int(round((P.inflow_length + self.micromodel().length) / dx)), 1)
        L = nx * dx
        self._L = L
        ext = int(math.ceil(R / dx)) + 1
        # the domain's lattice: fluid where the distance is positive, pillar walls up to R + dx deep
        grid = square_lattice((0.0, 0.0), (L, W), dx)
        d, _ = self.wall_distance(grid)
        fluid = grid[d > 0.0]
        pillar_wall = grid[(d <= 0.0) & (d > -(R + dx))]
        t = layers * dx
        xs = (-ext * dx, L + ext * dx)
        bottom = square_lattice((xs[0], -t), (xs[1], 0.0), dx)
        top = square_lattice((xs[0], W), (xs[1], W + t), dx)
        phase = np.where(fluid[:, 0] < P.inflow_length, int(Phase.NONWETTING), int(Phase.WETTING)).astype(np.int8)
        if P.single_phase:
            phase[:] = int(Phase.NONWETTING)
        rho, mu = _materials(P)
        walls = np.vstack([bottom, top, pillar_wall])
        ps = ParticleSet.from_arrays(fluid, phase, dx * dx, rho, mu, capacity=int(1.3 * (len(fluid) + len(walls))))
        ps.add(walls, Phase.SOLID, dx * dx, rho, mu)
        if P.initial_pressure == "linear":
            x = np.clip(ps.position[:, 0], 0.0, L)
            ps.pressure[:] = self.p_in() + (P.p_out - self.p_in()) * x / L
        else:
            ps.pressure[:] = P.p_out
        mm = self.micromodel()
        n_w = int(np.sum(phase == Phase.WETTING))
        if mm.is_image:
            geo = f"image {P.image} ({mm.mask.shape[1]} x {mm.mask.shape[0]} px of {P.pixel_size:g} m)"
        elif P.geometry == "pillars":
            widths = self.throat_segments()
            narrowest = (f", narrowest throat {float(np.min(widths[:, 4])) * 1e6:.0f} um"
                         if widths.ndim == 2 and widths.shape[0] and widths.shape[1] > 4 else "")
            src = f"pillars_file {P.pillars_file}" if P.pillars_file is not None else "the config"
            geo = f"{mm.n_pillars} pillars of {src}, porosity {mm.porosity():.4f}{narrowest}"
        else:
            geo = (f"{mm.n_pillars} random pillars (seed {P.seed}), porosity {mm.porosity():.4f}, "
                   f"min throat {P.min_throat * 1e6:.0f} um")
        kind = "single-phase flow (water everywhere)" if P.single_phase else "drainage"
        notes = [f"micro-model {kind}: {geo}; domain {L * 1e3:.4g} x {W * 1e3:.4g} mm (inflow channel "
                 f"{P.inflow_length * 1e3:.4g} mm), {int(round(W / dx))} spacings across (dx = {dx * 1e6:.3g} um, "
                 f"{dx / KUNZ_DX:.2f} x Kunz's)",
                 (f"particles: {len(fluid)} water" if P.single_phase else
                  f"particles: {len(fluid) - n_w} non-wetting (inflow channel), {n_w} wetting (porous part)") +
                 f", {len(bottom) + len(top)} wall rows ({layers} layers), {len(pillar_wall)} pillar wall; "
                 f"p_in = {self.p_in():.6g} Pa, p_out = {P.p_out:.6g} Pa (dp = {P.dp:.6g} Pa)"]
        if abs(L - (P.inflow_length + mm.length)) > 1e-9 * L:
            notes.append(f"outlet at x = {L:.6g} m: inflow_length + length = {P.inflow_length + mm.length:.6g} m "
                         f"rounded to whole spacings")
        notes += self._model_notes
        pad_x = 2.0 * R + 2.0 * dx
        pad_y = t + dx
        return SceneSetup(ps, (xs[0] - pad_x, -pad_y), (xs[1] + pad_x, W + pad_y),
                          sigma=0.0 if P.single_phase else P.sigma,
                          contact_angle=None if P.single_phase else P.theta0, notes=notes)

    def open_boundaries(self, sim):
        """Inlet x = 0 (normal (-1, 0), p_in) and outlet x = L (normal (+1, 0), p_out); both are
        reservoirs that may take in fluid (the controllers of the quasistatic run can reverse the
        flow for a while).  The extent is the range of (r - point) . t with t = (-n_y, n_x): -y at
        the inlet, y at the outlet."""
        W = self.width
        L = self.total_length()
        return [OpenBoundary("inlet", (0.0, 0.0), (-1.0, 0.0), (-W, 0.0), self.p_in(), inflow=True),
                OpenBoundary("outlet", (L, 0.0), (1.0, 0.0), (0.0, W), self.params.p_out, inflow=True)]

    # ---- diagnostics --------------------------------------------------------------------
    def _measure(self, sim) -> dict[str, float]:
        p = sim.particles
        f = p.real_fluid_mask
        x = p.position[:, 0]
        lo, hi = self.porous_region()
        porous = f & (x >= lo) & (x <= hi)
        vol = p.volume
        v_all = float(np.sum(vol[porous]))
        v_w = float(np.sum(vol[porous & (p.phase == Phase.WETTING)]))
        inflow = f & (x >= 0.0) & (x < self.params.inflow_length)
        u_in = float(np.mean(p.velocity[inflow, 0])) if inflow.any() else 0.0
        p_in, p_out = self.p_in(), float(self.params.p_out)
        handler = sim.open_boundary_handler  # the pressures in force (a controller may set them)
        if handler is not None and handler.open_planes():
            p_in, p_out = float(handler.plane("inlet").pressure), float(handler.plane("outlet").pressure)
        out = {"inflow_velocity": u_in, "p_in": p_in, "p_out": p_out}
        if not self.params.single_phase:
            out = {"S_w": v_w / v_all if v_all > 0 else 0.0, **out}
        depth = next((m.cell_depth() for m in sim.selected("dimension_reduction") if m.cell_depth()), None)
        if depth:  # the 2D velocity is the depth average: Q = u_in W a
            out["volume_flux"] = u_in * self.width * float(depth)
        return out

    def diagnostics(self, sim) -> dict[str, float]:
        m = self._measure(sim)
        self._dp_max = max(self._dp_max, m["p_in"] - m["p_out"])
        return m

    # ---- checks (the module docstring) --------------------------------------------------
    def entry_pressures(self, widths: np.ndarray, depth: float | None) -> np.ndarray:
        """Eq. 29-30 entry pressure sigma cos(theta0) (2/b + 2/a) of throats of width ``widths``;
        ``depth`` a of the vertical-curvature term (None: the in-plane term alone)."""
        c = self.params.sigma * math.cos(math.radians(self.params.theta0))
        return c * (2.0 / np.asarray(widths) + (2.0 / depth if depth else 0.0))

    def vertical_depth(self, terms) -> float | None:
        """The depth a of Eq. 29-30: the ``cell_depth()`` of the first dimension-reduction term among
        ``terms`` that adds a capillary pressure jump (``pressure_jump(sigma) != 0``, e.g.
        ``vertical_curvature``), or None."""
        for m in terms:
            depth = m.cell_depth()
            if depth and m.pressure_jump(float(self.params.sigma)) != 0.0:
                return float(depth)
        return None

    def throat_segments(self) -> np.ndarray:
        """The pillar model's throat segments (``MicroModel.throat_segments``) in domain coordinates."""
        seg = self.micromodel().throat_segments().copy()
        seg[:, [0, 2]] += self.params.inflow_length
        return seg

    def invaded_throats(self, positions: np.ndarray, phase: np.ndarray, dx: float) -> tuple[np.ndarray, np.ndarray]:
        """(widths, invaded) of the pillar model's throats for a particle state."""
        from porescale.analysis.throat_occupancy import throat_state

        seg = self.throat_segments()
        frac, _ = throat_state(positions, phase, seg, dx)
        return seg[:, 4], frac > 0.5

    def throats(self, sim) -> dict | None:
        """The throats of a pillar model in the current state: ``width`` [m], ``entry_pressure``
        (Eq. 29-30 with the selected vertical term) [Pa] and ``nonwetting_fraction`` (of the fluid
        particles within one spacing of each throat segment); None for an image model."""
        if self.micromodel().is_image:
            return None
        from porescale.analysis.throat_occupancy import throat_state

        p = sim.particles
        real = ~p.is_ghost
        seg = self.throat_segments()
        frac, _ = throat_state(p.position[real], p.phase[real], seg, sim.dx)
        pe = self.entry_pressures(seg[:, 4], self.vertical_depth(sim.selected("dimension_reduction")))
        return {"width": seg[:, 4], "entry_pressure": pe, "nonwetting_fraction": frac}

    def _breakthrough_errors(self, sim) -> dict[str, float]:
        """t and S_w at breakthrough (where a controller reports one), and against the
        ``reference_breakthrough`` of a reference run: |t - t_ref| / t_ref and |S_w - S_w,ref|.  A
        run that has not broken through gets neither (its status and stop reason say why)."""
        if not any(c.summary(sim).get("breakthrough") for c in sim.selected("controller")):
            return {}
        t, s_w = float(sim.time), self._measure(sim).get("S_w", float("nan"))
        out = {"breakthrough_time": t, "breakthrough_saturation": s_w}
        if self.params.reference_breakthrough is not None:
            t_ref, s_ref = self.params.reference_breakthrough
            out.update({"breakthrough_time_error": abs(t - t_ref) / t_ref,
                        "breakthrough_saturation_error": abs(s_w - s_ref)})
        return out

    def reference_errors(self, sim) -> dict[str, float]:
        p = sim.particles
        mm = self.micromodel()
        pore = mm.porosity() * mm.length * self.width
        out = {}
        handler = sim.open_boundary_handler
        volumes = handler.open_plane_volumes() if handler is not None else {}
        if "inlet" in volumes and "outlet" in volumes:
            (in_ins, in_rem), (out_ins, out_rem) = volumes["inlet"], volumes["outlet"]
            out["volume_balance_error"] = abs((in_ins - in_rem) - (out_rem - out_ins)) / pore
        out.update(self._breakthrough_errors(sim))
        if not mm.is_image and not self.params.single_phase:
            real = ~p.is_ghost
            widths, invaded = self.invaded_throats(p.position[real], p.phase[real], sim.dx)
            dp = self._dp_max if self._dp_max > -math.inf else self.p_in() - self.params.p_out
            pe = self.entry_pressures(widths, self.vertical_depth(sim.selected("dimension_reduction")))
            out["invaded_above_entry_pressure"] = float(np.sum(invaded & (pe > dp)))
        return out


@hookimpl
def porescale_scenes():
    return [MicromodelDrainage]
