"""The plume benchmark's spin-up step figures: a coarser stepped spin-up of the meandering plumes stays at
the noise floor of a second particle realisation, near the source for steps up to 10 s (docs/guide/scenario_values.md, "The spin-up")."""

import pytest

from plumesim.benchmarks.plume import SPIN_UP_STEPS_S, _spin_up_step_figures


@pytest.mark.slow
def test_a_coarser_stepped_spin_up_stays_at_the_particle_noise_floor():
    figures = _spin_up_step_figures((0,))
    assert figures["seeds"] == [0] and figures["reference_step_s"] == 0.5
    for name in ("meander", "dynamic"):
        rows = figures[name]
        assert list(rows) == ["floor"] + [f"{dt:g} s" for dt in SPIN_UP_STEPS_S]
        (floor,) = rows["floor"]["relative_l1"]
        (flips,) = rows["floor"]["threshold_flips"]
        (floor_near,) = rows["floor"]["relative_l1_near_source"]
        (flips_near,) = rows["floor"]["threshold_flips_near_source"]
        # another realisation of 1e5 (dynamic 5e4) particles differs, point by point, by about half the field;
        # near the source, where the plume is young and dense, by about a seventh (dynamic: a fifth)
        assert 0.3 < floor < 0.7 and 0.1 < flips < 0.4
        assert 0.08 < floor_near < 0.3 and 0.03 < flips_near < 0.25
        for dt in SPIN_UP_STEPS_S:
            row = rows[f"{dt:g} s"]
            assert row["relative_l1"][0] < 1.1 * floor, (name, dt, row)
            assert row["threshold_flips"][0] < 1.15 * flips, (name, dt, row)
            assert abs(row["particles_relative"][0]) < 0.005, (name, dt, row)
            if dt <= 10.0:
                assert row["relative_l1_near_source"][0] < 1.15 * floor_near, (name, dt, row)
                assert row["threshold_flips_near_source"][0] < 1.5 * flips_near, (name, dt, row)
        # but near the source a 30 s step shows: it moves a particle 15 m on the current where it starts (a new
        # one on the source's), across the plume's first 60 m (meander 1.35, dynamic 1.19 times the floor on seed 0)
        assert rows["30 s"]["relative_l1_near_source"][0] > 1.15 * floor_near, (name, rows["30 s"])
