"""ParticleSet: capacity / count bookkeeping as open boundaries add and remove particles."""

import io

import numpy as np

from porescale.particles import ParticleSet, Phase
from porescale.progress import Progress


def test_add_remove_grow_keep_fields():
    ps = ParticleSet(4)
    ps.add(np.zeros((3, 2)), Phase.WETTING, 1e-12, {0: 1800.0, 1: 1000.0}, {0: 4.7e-3, 1: 1e-3})
    ps.add(np.ones((3, 2)), Phase.NONWETTING, 1e-12, {0: 1800.0, 1: 1000.0}, {0: 4.7e-3, 1: 1e-3})
    assert ps.count == 6 and ps.capacity >= 6
    np.testing.assert_array_equal(ps.density, [1800.0] * 3 + [1000.0] * 3)
    np.testing.assert_array_equal(ps.viscosity, [4.7e-3] * 3 + [1e-3] * 3)
    np.testing.assert_array_equal(ps.ident, np.arange(6))
    removed = ps.remove(ps.ident % 2 == 0)
    assert removed == 3 and ps.count == 3
    np.testing.assert_array_equal(ps.ident, [1, 3, 5])
    ps.add(np.full((1, 2), 5.0), Phase.SOLID, 1e-12)
    assert ps.ident[-1] == 6  # identifiers are never reused
    assert ps.phases_present() == {Phase.WETTING, Phase.NONWETTING, Phase.SOLID}
    ps.position[0] = (7.0, 8.0)  # views write the storage
    assert tuple(ps.field("position")[0]) == (7.0, 8.0)


def test_remove_keeps_order_of_the_rest():
    """remove() moves only the rows after the first removed one; the result is the stable
    compaction (every field, in order) for any mask: none, the tail, the head, scattered, all."""
    rng = np.random.default_rng(3)
    n = 50
    masks = [np.zeros(n, bool), np.arange(n) >= 40, np.arange(n) < 5, rng.random(n) < 0.3, np.ones(n, bool)]
    for mask in masks:
        ps = ParticleSet(8)
        ps.add(rng.random((n, 2)), Phase.WETTING, 1e-12)
        extra = ps.ensure_field("extra", (2,))
        extra[:] = rng.random((n, 2))
        before = {k: ps.field(k).copy() for k in ("position", "ident", "extra")}
        assert ps.remove(mask) == int(mask.sum())
        assert ps.count == n - int(mask.sum())
        for k, v in before.items():
            np.testing.assert_array_equal(ps.field(k), v[~mask])


def test_progress_silent_when_not_a_terminal():
    buf = io.StringIO()
    pr = Progress(1.0, "auto", stream=buf)
    assert not pr.enabled
    pr_on = Progress(1.0, "on", stream=buf, min_interval=0.0)

    class S:
        time, dt, step_count = 0.5, 1e-3, 10

    pr_on.update(S())
    pr_on.close()
    assert "t 0.5/1 s" in buf.getvalue() and "step 10" in buf.getvalue() and buf.getvalue().endswith("\n")
