"""A batch's workers share the cores out: numba's threads per worker, so that two workers on two cores do
not run four threads (plumesim.evaluation._workers)."""

import numba
import pytest

from plumesim.evaluation import batch
from plumesim.evaluation._workers import numba_threads_per_worker, pin_numba_threads
from plumesim.evaluation.batch import MissionSpec, run_batch


def test_the_cores_are_shared_out_among_the_workers_at_least_one_thread_each():
    assert numba_threads_per_worker(2, cores=2) == 1
    assert numba_threads_per_worker(1, cores=2) == 2
    assert numba_threads_per_worker(3, cores=2) == 1
    assert numba_threads_per_worker(2, cores=8) == 4
    assert numba_threads_per_worker(0, cores=4) == 4


@pytest.fixture
def restored_threads():
    before = numba.get_num_threads()
    yield before
    numba.set_num_threads(before)


def test_a_job_runs_its_missions_on_the_threads_it_is_given(restored_threads):
    seen = []

    def runner(spec):
        seen.append(numba.get_num_threads())
        return {"declared": False}

    spec = MissionSpec(task="straight", strategy="dual", seed=0).to_dict()
    batch._run_job(runner, [spec], reuse=False, threads=1)
    assert seen == [1]
    numba.set_num_threads(restored_threads)
    batch._run_job(runner, [spec], reuse=False, threads=None)  # None: as they are
    assert seen == [1, restored_threads]
    pin_numba_threads(10**6)  # more than numba has: all it has
    assert numba.get_num_threads() == numba.config.NUMBA_NUM_THREADS


def test_local_workers_get_the_cores_shared_out_and_ray_tasks_one_thread(tmp_path, monkeypatch):
    given = {}
    monkeypatch.setattr(batch, "_run_local", lambda jobs, runner, workers, record, reuse, threads: given.update(local=threads))
    monkeypatch.setattr(batch, "_run_ray", lambda jobs, r, w, address, record, reuse, threads: given.update(ray=threads))
    specs = [MissionSpec(task="straight", strategy="dual", seed=0)]
    run_batch(specs, tmp_path / "a.jsonl", print, backend="local", workers=2, progress=False)
    run_batch(specs, tmp_path / "b.jsonl", print, backend="ray", workers=2, progress=False)
    assert given == {"local": numba_threads_per_worker(2), "ray": 1}
    run_batch(specs, tmp_path / "c.jsonl", print, backend="local", workers=2, progress=False, numba_threads=3)
    assert given["local"] == 3
