"""The entry pressure of a throat (Kunz Eq. 27-30): CSF + CLF + the vertical curvature, held at
rest by the PI control of the wetting-side pressure (configs/kunz2015/throat_entry_pressure.yaml)."""

import math
from pathlib import Path

import pytest

from porescale.config import load_config
from porescale.engine import Simulation

ROOT = Path(__file__).resolve().parents[1]
CFG = ROOT / "configs" / "kunz2015" / "throat_entry_pressure.yaml"


def test_meniscus_at_rest_carries_the_eq29_capillary_pressure(tmp_path):
    """A water/FC-43 meniscus in a 160 um throat, a = 100 um, theta0 = 45 deg, 10 across.

    Reference (Eq. 29-30): p_c = sigma cos(theta0) (2/b + 2/a) = 1263.95 Pa, 777.8 Pa of it the
    vertical term.  Measured: 1271 Pa (+0.5 %) at 10 across averaged over 3-5 ms, 1281-1282 Pa
    (+1.4 to +1.5 %, apparent in-plane angle 42.8-42.9 deg) at 16 across; the windowed means scatter
    by +-12 Pa (1 %) because the controller and the contact line keep the meniscus moving by
    ~1e-4 m/s.  Bound: 3 % (38 Pa), i.e. an apparent angle within ~4.5 deg of 45 deg on the
    in-plane part; a meniscus without its contact-line force or at 90 deg (778 Pa) is far
    outside.  The flow through the wetting plane must be held near rest: |v| < 2e-3 m/s, 20 % of
    the 1e-2 m/s set point of Kunz's quasistatic protocol (the start-up overshoot is 2e-2 m/s,
    measured 1e-4 to 7e-4 m/s after 2 ms).  The spurious speed at rest (exact: 0) as the capillary
    number max(mu) <max |v|> / sigma over the window: measured 0.018 (0.2 m/s at the contact lines,
    a median speed of 2.5 mm/s); bound 0.05, a guard against a contact-line runaway, not a claim
    that the currents are small.
    """
    ov = ["scene.params.particles_across=10", "time.t_end=4.0e-3", "scene.params.average_after=2.0e-3",
          "output.every=100000"]
    sim = Simulation(load_config(CFG, ov), out_dir=tmp_path)
    s = sim.run()
    err = s["reference_errors"]
    ref = 0.055 * math.cos(math.radians(45.0)) * (2 / 160e-6 + 2 / 100e-6)
    assert err["p_c_reference"] == pytest.approx(ref, rel=1e-12)
    assert ref == pytest.approx(1263.95, abs=0.01)
    assert err["p_c_rel_error"] < 0.03
    assert 0.0 < err["capillary_number"] < 0.05
    assert abs(s["final_diagnostics"]["pi_inflow_velocity"]) < 2e-3
