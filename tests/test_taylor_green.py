"""Taylor-Green vortex with the ISPH divergence-free scheme and Xu (2009) shifting, to t = 2.

Reference: max |v| = U exp(-8 pi^2 t / Re) in the periodic unit box (Re = 100, 50 x 50,
dt = 0.005, 400 steps).  Measured with this config: decay error 1.57 %, L1 velocity error 1.65 %
(PySPH 1.0b2's ISPH with shifting on the same case: 0.49-0.61 % and 4.6-4.8 %; docs/performance.md).
Bounds 3 % and 3 % leave margin for the run-to-run spread of the parallel reductions (1.55-1.70 %
seen); without shifting the decay error is 28 % at t = 0.5, so the test can fail.
"""

from pathlib import Path

from porescale.config import load_config
from porescale.engine import Simulation

CFG = Path(__file__).resolve().parents[1] / "configs" / "validation" / "taylor_green.yaml"


def test_taylor_green_to_t2(tmp_path):
    r = load_config(CFG, ["output.every=400"])
    summary = Simulation(r, out_dir=tmp_path).run()
    err = summary["reference_errors"]
    assert summary["steps"] == 400
    assert err["decay_error"] < 0.03
    assert err["velocity_l1_error"] < 0.03
