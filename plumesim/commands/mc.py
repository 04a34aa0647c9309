"""Monte Carlo evaluation: many missions over tasks x strategies x seeds x parameter values.

    plumesim mc --tasks straight,meander,dynamic --strategies dual,flow --seeds 0-99 \\
        --out results/ [--backend local|ray|serial] [--address ADDR] [--workers N] \\
        [--set planner.theta_tr_deg=15,25,35] [--vehicle mujoco|kinematic] [--wait] [--mix-versions]

(in a checkout also ``python scripts/monte_carlo.py``, the same options). Every argument, every
--set value (against the real config classes) and the output folder are checked before the
first mission flies. Rows go to OUT/results.jsonl as missions finish (a rerun with the same OUT
skips the missions done there and retries the failed ones, so an interrupted batch resumes);
then OUT/summary.md, summary.json and the plots are written and the table is printed. A batch
holds at most 100000 missions. One batch at a time writes OUT/results.jsonl: a second is
refused, naming the first's process, or with --wait starts when it ends. Every row records the
versions that made it; a rerun under other versions (plumesim or its commit, MuJoCo,
dm_control, NumPy, numba) is refused unless --mix-versions. Exit code 0 when every mission ran,
1 when some failed (their errors are in the rows), 2 on bad arguments, an unwritable OUT, a
results file that is not one, in use by another batch or made under other versions, 3 when
MUJOCO_GL is unusable, 4 when an output could not be written during the batch (a full disk: the
results file keeps whole rows only, a rerun resumes), 130 when interrupted (Ctrl-C or SIGTERM:
the workers are stopped, a rerun resumes).
"""

import contextlib
import functools
import importlib.util
import signal
import sys
import time

from plumesim import cli  # imports no MuJoCo; the rest is imported once MUJOCO_GL is checked

MAX_WORKERS = 256
"""Each worker is a process with its own MuJoCo model and plume; more than this is a typo, not a machine."""

REPORT_FILES = ("results.jsonl", "summary.md", "summary.json", "success_rate.png", "distributions.png")


def _names(text, allowed, what):
    names = [n for n in text.split(",") if n]
    bad = [n for n in names if n not in allowed]
    if bad or not names:
        raise ValueError(f"--{what} {text!r}: each must be one of {', '.join(allowed)}")
    return names


def scenario_files(paths) -> dict[str, str]:
    """Each ``--scenario`` file's scenario, by its name, as the canonical JSON a mission spec carries."""
    from plumesim.mission.scenario_files import load_scenario, scenario_json
    from plumesim.validation import ConfigError

    out: dict[str, str] = {}
    for path in paths:
        try:
            scenario = load_scenario(path)
        except (ConfigError, OSError) as err:
            raise cli.UsageError("--scenario", str(path), f"holds no scenario: {err}") from None
        if scenario.name in out:
            raise cli.UsageError("--scenario", str(path), f"names {scenario.name!r}, as another --scenario does")
        out[scenario.name] = scenario_json(scenario)
    return out


def build_parser(prog: str | None = None) -> cli.ArgumentParser:
    import tasks
    from plumesim.evaluation.batch import BACKENDS
    from plumesim.planner import STRATEGIES

    parser = cli.ArgumentParser(prog=prog, description=__doc__)
    parser.add_argument("--tasks", default=None, help="comma-separated, from " + ", ".join(tasks.ALL_TASKS)
                        + " (default straight,meander,dynamic; none with --scenario)")  # fmt: skip
    parser.add_argument("--scenario", action="append", default=[], metavar="FILE", type=cli.input_path,
                        help="fly a scenario saved as a file (save_scenario's JSON or export_scenario's .nc/.zarr) as a task of its name (repeatable)")  # fmt: skip
    parser.add_argument("--strategies", default="dual,flow", help="comma-separated, from " + ", ".join(STRATEGIES))
    parser.add_argument("--seeds", default="0-9", help="e.g. 0-99 or 0,3,5-7 (each in [0, 2**32 - 1])")
    parser.add_argument("--set", action="append", default=[], metavar="PATH=V1,V2",
                        help="sweep a parameter, e.g. planner.theta_tr_deg=15,25,35 or sensor.separation_m=0.05,0.2,1 (repeatable, once per PATH)")  # fmt: skip
    parser.add_argument("--vehicle", choices=("mujoco", "kinematic"), default="mujoco",
                        help="mujoco: the REMUS 100 in the dm_control tasks; kinematic: the fast point vehicle")  # fmt: skip
    parser.add_argument("--out", type=cli.output_path, default="results", help="output folder (default results/)")
    parser.add_argument("--backend", choices=BACKENDS, default="local")
    parser.add_argument("--address", default=None, help="Ray cluster address (backend ray only); default: a local Ray")
    parser.add_argument("--workers", type=cli.number(kind=int, ge=1, le=MAX_WORKERS, why="each is a process with its own MuJoCo and plume"),
                        default=None, help="parallel missions (default: all cores; not with --backend serial)")  # fmt: skip
    parser.add_argument("--no-plots", action="store_true", help="only the table and the results file")
    parser.add_argument("--wait", action="store_true", help="if another batch is writing OUT/results.jsonl, wait for it to end")
    parser.add_argument("--mix-versions", action="store_true",
                        help="resume a results file whose rows other versions made (each row keeps its own record)")  # fmt: skip
    return parser


def main(argv=None, prog: str | None = None) -> int:
    cli.exit_on_bad_backend(renders=False)  # MUJOCO_GL=egl unless set; checked before MuJoCo is imported (workers inherit it)
    parser = build_parser(prog)
    args = parser.parse_args(argv)

    import tasks
    from plumesim.evaluation.batch import expand_batch, parse_seeds, parse_sweeps
    from plumesim.evaluation.results import ResultsFileError, results_lock
    from plumesim.mission.runners import check_specs
    from plumesim.planner import STRATEGIES
    from plumesim.validation import ConfigError

    try:
        sweeps = parse_sweeps(args.set)
        files = scenario_files(args.scenario)
        default = "" if files and args.tasks is None else "straight,meander,dynamic"
        names = _names(args.tasks or default, tasks.ALL_TASKS, "tasks") if (args.tasks or default) else []
        for name in files:
            if name in names:
                raise cli.UsageError("--scenario", name, "names a task of the batch already: give each scenario its own name")
        specs = expand_batch(
            names + list(files),
            _names(args.strategies, STRATEGIES, "strategies"),
            parse_seeds(args.seeds),
            sweeps,
            vehicle=args.vehicle,
            scenarios=files,
        )
        if args.backend == "ray" and importlib.util.find_spec("ray") is None:
            raise cli.UsageError("--backend", "ray", "needs Ray, which is not installed: pip install 'plumesim[cluster]'")
        if args.address is not None and args.backend != "ray":
            raise cli.UsageError("--address", args.address, f"is used by --backend ray only (this batch runs on {args.backend})")
        if args.workers is not None and args.backend == "serial":
            raise cli.UsageError("--workers", args.workers, "is not used by --backend serial (one mission after another)")
        files = REPORT_FILES[:1] if args.no_plots else REPORT_FILES + tuple(f"sweep_{p.replace('.', '_')}.png" for p in sweeps)
        cli.check_output_dir("--out", args.out, files=files)
    except ValueError as err:  # UsageError and ValueErrors naming the option
        parser.fail(err)
    try:
        check_specs(specs)  # every override against the real config classes, once, before the batch
    except ConfigError as err:
        parser.fail(f"--set: {err}")
    results_path = args.out / "results.jsonl"
    say = lambda note: print(note, file=sys.stderr)  # noqa: E731
    try:
        with results_lock(results_path, wait=args.wait, say=say), _sigterm_interrupts():
            return _run(args, specs, sweeps, results_path, say)
    except ResultsFileError as err:  # not a results file, in use by another batch, made under other versions
        return cli.fail(cli.EXIT_USAGE, str(err))
    except KeyboardInterrupt:  # while waiting for the lock: nothing ran
        return cli.fail(cli.EXIT_INTERRUPTED, f"interrupted while waiting for {results_path}; nothing ran")


@contextlib.contextmanager
def _sigterm_interrupts():
    """SIGTERM (``kill PID``) ends the batch as Ctrl-C does: the workers, or the Ray tasks and the
    local Ray this batch started, are stopped before it exits (else Ray's agents outlive it)."""

    def interrupt(signum, frame):
        raise KeyboardInterrupt

    try:
        previous = signal.signal(signal.SIGTERM, interrupt)
    except ValueError:  # not the main thread: leave the signal alone
        yield
        return
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def _run(args, specs, sweeps, results_path, say) -> int:
    """The batch, with its results file locked."""
    import tasks
    from plumesim.evaluation.batch import run_batch
    from plumesim.evaluation.reports import summary_markdown, write_report
    from plumesim.evaluation.results import ResultsFile
    from plumesim.evaluation.statistics import summarize
    from plumesim.mission.runners import kinematic_runner, mujoco_runner

    results = ResultsFile(results_path)  # refuse a file that is not ours before anything runs
    for note in results.repairs:  # a cut-off last line dropped, repeated rows counted once
        say(note)

    runner = kinematic_runner if args.vehicle == "kinematic" else functools.partial(mujoco_runner, make_env=tasks.load)
    t0 = time.perf_counter()
    try:
        rows = run_batch(specs, results_path, runner, backend=args.backend, workers=args.workers, address=args.address,
                         progress=sys.stderr.isatty(), say=say, mix_versions=args.mix_versions)  # fmt: skip
        wall = time.perf_counter() - t0
        print(summary_markdown(summarize(rows)))
        if not args.no_plots:
            for path in write_report(rows, args.out, sweeps=list(sweeps)):
                print(f"wrote {path}")
    except OSError as err:  # a full disk: results.jsonl keeps whole rows (ResultsWriteError), the reports are atomic
        return cli.fail(cli.EXIT_WRITE, cli.describe_write_error(err, args.out))
    except KeyboardInterrupt:  # the workers were stopped (run_batch); the rows written so far stay
        return cli.fail(cli.EXIT_INTERRUPTED, f"interrupted: {results_path} keeps the missions that finished; a rerun resumes")
    failed = [r for r in rows if r.get("status") != "ok"]
    for row in failed:
        print(f"failed: {row['key']}: {row['error']}", file=sys.stderr)
    print(f"{len(rows)} missions ({len(failed)} failed) in {results_path}; this run took {wall:.0f} s of wall time")
    return cli.EXIT_FAILED_RUNS if failed else cli.EXIT_OK
