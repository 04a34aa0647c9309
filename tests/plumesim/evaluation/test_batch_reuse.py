"""A batch spins each plume up once for all the strategies of a seed, and its rows are those of a batch that does not."""

import numpy as np
import pytest

from plumesim.evaluation.batch import MissionSpec, expand_batch, plan_jobs, run_batch
from plumesim.mission import registry, scenarios
from plumesim.mission.runners import kinematic_runner

TIMING = ("wall_time_s",)


def _comparable(rows):
    return sorted(({k: v for k, v in r.items() if k not in TIMING} for r in rows), key=lambda r: r["key"])


@pytest.fixture
def developments(monkeypatch):
    """Every spin-up the missions compute (the real one, counted)."""
    seen = []
    real = scenarios.Scenario._develop_plume

    def counted(self, seed, flow):
        seen.append((self.name, seed))
        return real(self, seed, flow)

    monkeypatch.setattr(scenarios.Scenario, "_develop_plume", counted)
    return seen


def test_reused_plumes_give_the_rows_of_plumes_built_per_mission(tmp_path, developments, monkeypatch):
    # Start 40 m off a plume spun up to x = 350 m: the missions detect it within their 150 s.
    short = (("scenario.spin_up_s", 600.0), ("scenario.start_xy", (250.0, -40.0)), ("scenario.time_limit_s", 150.0))
    specs = [
        MissionSpec(task=t, strategy=s, seed=0, vehicle="kinematic", overrides=short)
        for t in ("straight", "meander", "dynamic")
        for s in ("dual", "flow")
    ]
    # a sweep that leaves the plume alone reuses it too
    specs.append(
        MissionSpec(
            task="meander", strategy="dual", seed=0, vehicle="kinematic", overrides=short + (("sensor.separation_m", 0.5),)
        )
    )
    fresh = run_batch(specs, tmp_path / "fresh.jsonl", kinematic_runner, backend="serial", progress=False, reuse_plumes=False)
    assert len(developments) == len(specs)
    developments.clear()
    from plumesim.fields.plume import LagrangianPlume

    moves = []
    real = LagrangianPlume._advance
    monkeypatch.setattr(LagrangianPlume, "_advance", lambda self, dt, near=None: (moves.append(dt), real(self, dt, near))[1])
    reused = run_batch(specs, tmp_path / "reused.jsonl", kinematic_runner, backend="serial", progress=False)
    assert sorted(developments) == [("dynamic", 0), ("meander", 0), ("straight", 0)]  # once each
    # flown together (kinematic_runner.flight): each plume's 150 s of moves once, not once per mission
    # (straight's spin-up is drawn, dynamic's and meander's 600 moves once; meander's plume is frozen)
    assert len(moves) <= 300 + (600 + 300) + 600
    assert all(r["status"] == "ok" for r in fresh + reused)
    assert _comparable(reused) == _comparable(fresh)
    assert all(r["t_first_detection_s"] is not None for r in fresh)  # the plume mattered
    assert len({(r["distance_m"], r["t_first_detection_s"]) for r in fresh}) == len(fresh)  # missions, not copies


def test_a_reused_plume_is_a_copy_the_mission_cannot_spoil():
    scn = registry.get_scenario("dynamic")
    short = scenarios.dataclasses.replace(scn, spin_up_s=100.0, allow_short_spin_up=True)
    with scenarios.reusing_plumes():
        a = short.build_plume(4)
        a.step(5.0)
        b = short.build_plume(4)
        other = short.build_plume(5)
    c = short.build_plume(4)  # outside: computed
    assert b.time == c.time == 100.0 and a.time == 105.0
    np.testing.assert_array_equal(b.positions, c.positions)
    np.testing.assert_array_equal(b.flow.grid().velocity, c.flow.grid().velocity)
    b.step(5.0), c.step(5.0)  # and they go on alike: the flow's random stream was copied too
    np.testing.assert_array_equal(b.positions, c.positions)
    assert not np.array_equal(np.sort(other.positions[:, 1]), np.sort(c.positions[:, 1])[: other.n_particles])
    assert registry.SCENARIOS["straight"].plume_key(np.random.SeedSequence(1)) is None  # not a cacheable seed


def test_jobs_group_the_missions_of_one_plume_longest_first():
    specs = expand_batch(["straight", "meander"], ["dual", "flow"], [0, 1], {"planner.theta_tr_deg": [15, 25]})
    specs += [MissionSpec(task="straight", strategy="dual", seed=0, overrides=(("plume.release_rate", 50.0),))]
    jobs = plan_jobs(specs)
    assert sorted(len(j) for j in jobs) == [1, 4, 4, 4, 4]
    assert all(len({(s.task, s.seed) for s in job}) == 1 for job in jobs)
    assert [len(j) for j in jobs] == [4, 4, 4, 4, 1]  # no history: the largest jobs first
    rows = [
        {"status": "ok", "task": "meander", "strategy": "flow", "wall_time_s": 9.0},
        {"status": "ok", "task": "straight", "strategy": "dual", "wall_time_s": 1.0},
        {"status": "ok", "task": "straight", "strategy": "flow", "wall_time_s": 2.0},
        {"status": "error", "task": "straight", "strategy": "dual", "wall_time_s": 99.0},
    ]
    ordered = plan_jobs(specs, rows)
    assert [j[0].task for j in ordered][:2] == ["meander", "meander"] and len(ordered[-1]) == 1


def test_missions_of_one_plume_fly_in_lockstep_with_the_rows_of_their_own(tmp_path, monkeypatch):
    """The MuJoCo missions of a task and seed fly one plume together (plumesim.fields.shared), each
    move made once, and their rows are those of missions flown one by one, each in a plume of its own."""
    import functools

    import tasks
    from plumesim.fields.plume import LagrangianPlume
    from plumesim.mission.runners import mujoco_runner

    moves = []
    real = LagrangianPlume._advance
    monkeypatch.setattr(LagrangianPlume, "_advance", lambda self, dt, near=None: (moves.append(dt), real(self, dt, near))[1])
    short = (("scenario.spin_up_s", 300.0), ("scenario.start_xy", (120.0, -30.0)), ("scenario.time_limit_s", 100.0))
    specs = [MissionSpec(task=t, strategy=s, seed=1, overrides=short) for t in ("straight", "dynamic") for s in ("dual", "flow")]
    runner = functools.partial(mujoco_runner, make_env=tasks.load)
    fresh = run_batch(specs, tmp_path / "fresh.jsonl", runner, backend="serial", progress=False, reuse_plumes=False)
    fresh_moves, moves[:] = len(moves), []
    together = run_batch(specs, tmp_path / "together.jsonl", runner, backend="serial", progress=False)
    assert all(r["status"] == "ok" for r in fresh + together)
    assert _comparable(together) == _comparable(fresh)
    assert all(r["t_first_detection_s"] is not None for r in fresh)  # the plume mattered
    # fresh: each mission its spin-up (straight's is drawn, dynamic's 300 moves) and its 200 moves; together: one each
    assert (fresh_moves, len(moves)) == (2 * 200 + 2 * (300 + 200), 200 + 300 + 200)


def test_flights_in_turn_each_go_to_their_end_whatever_the_others_do():
    from plumesim.mission.missions import drive, fly_together

    log = []

    def flight(name, steps, fail_at=None):
        for k in range(steps):
            if k == fail_at:
                raise ValueError(f"{name} failed")
            log.append((name, k))
            yield
        return f"{name} done"

    results = fly_together([flight("a", 3), flight("b", 1), flight("c", 3, fail_at=1)])
    assert results[:2] == ["a done", "b done"] and isinstance(results[2], ValueError)
    assert log == [("a", 0), ("b", 0), ("c", 0), ("a", 1), ("a", 2)]  # one step of each per round
    assert drive(flight("d", 2)) == "d done"
