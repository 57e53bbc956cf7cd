"""Taylor-Green vortex with the ISPH divergence-free scheme: short-time check only.

Reference: max |v| = U exp(-8 pi^2 t / Re) in the periodic unit box (Re = 100, 50 x 50).
Over t in [0, 0.2] (40 steps of dt = 0.005) the decay error measured 3.3e-3 and the L1 velocity
error 3.3e-2 (2e-2 of it is present after the first steps: the lattice discretisation of the
initial field, Morris viscous error ~1.5 % at h/dx = 2.1).  Bounds 1e-2 and 5e-2 leave margin; a
wrong viscosity sign or a missing projection fails them by orders of magnitude.

Known weakness (not hidden by this test): without particle shifting the DF scheme clusters
particles along streamlines and loses accuracy after t ~ 0.25 (Xu et al. 2009); the full
t = 2 case waits for the shifting plugins.
"""

from pathlib import Path

from porescale.config import load_config
from porescale.engine import Simulation

CFG = Path(__file__).resolve().parents[1] / "configs" / "validation" / "taylor_green.yaml"


def test_taylor_green_short_time_decay(tmp_path):
    r = load_config(CFG, ["time.t_end=0.2", "models.correction=none"])
    summary = Simulation(r, out_dir=tmp_path).run()
    err = summary["reference_errors"]
    assert err["decay_error"] < 1e-2
    assert err["velocity_l1_error"] < 5e-2
    assert summary["final_diagnostics"]["ppe_residual"] <= 1e-6
