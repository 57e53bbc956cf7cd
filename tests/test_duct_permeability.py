"""Kunz et al. (2015) Table 1 check, coarse: the b = 160 um, a = 100 um duct with 20 particles across.

configs/kunz2015/duct_permeability.yaml (DF scheme, Morris walls with beta_max = 10, xu2009
shifting, implicit Hele-Shaw drag, Eq. 25) at half its resolution.  Measured (docs/models.md):
kappa_sim is +0.87 % above kappa_reduced at 20 across (+0.24 % at 40 across, the config's
resolution), and the explicit drag gives +0.90 %.  The tolerance 2 % is the target of the Table 1
runs; a missing or wrong drag (plates would give 4x the permeability, a factor 2 in 12 mu/a^2
-42 %) or the default wall clamp beta_max = 1.5 (+4.8 % at this resolution) fail it.
The result must also be far from the 3D duct value (5.09e-10, 5 % below): the simulation solves
the reduced model, not the duct.
"""

from pathlib import Path

import numpy as np
import pytest

from porescale.references import duct
from porescale.config import load_config
from porescale.engine import Simulation
from porescale.io import open_run

CFG = Path(__file__).resolve().parents[1] / "configs" / "kunz2015" / "duct_permeability.yaml"
COARSE = ["scene.params.particles_across=20"]


def _run(tmp_path, extra=()):
    r = load_config(CFG, COARSE + list(extra) + ["output.every=100000"])
    return Simulation(r, out_dir=tmp_path).run()


def test_duct_permeability_matches_reduced_model(tmp_path):
    s = _run(tmp_path)
    err = s["reference_errors"]
    k_red = duct.kappa_reduced(160e-6, 100e-6)
    assert err["kappa_reduced"] == pytest.approx(k_red)
    assert err["kappa_rel_error"] < 0.02
    assert abs(err["kappa_sim"] - k_red) / k_red == pytest.approx(err["kappa_rel_error"])
    assert (err["kappa_sim"] - err["kappa_duct"]) / err["kappa_duct"] > 0.03
    assert err["profile_rel_l2_error"] < 0.03
    # the start-up follows the analytic transient (Hele-Shaw drag + viscous diffusion from rest)
    with open_run(tmp_path / "run.h5") as run:
        d = run.diagnostics
        tau = 1.0 / float(duct.reduced_decay_rates(160e-6, 100e-6, 1e-6, 1)[0])
        k = int(np.searchsorted(d["time"], tau))
        assert d["transient_rel_error"][k] < 0.03


def test_explicit_drag_gives_the_same_steady_state(tmp_path):
    s = _run(tmp_path, ["models.params.hele_shaw.implicit=false"])
    err = s["reference_errors"]
    assert err["kappa_rel_error"] < 0.02
