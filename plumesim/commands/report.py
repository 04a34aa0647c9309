"""The report of one or more finished batches, without flying a mission.

    plumesim report results/a/results.jsonl results/b/results.jsonl --out results/report

(in a checkout also ``python scripts/batch_report.py``, the same options). Reads the results
files that ``plumesim mc`` wrote (rows of different batches are merged; a mission present in
several files is counted once, the last file's row winning), then writes into OUT the same
report a batch writes (summary.md and summary.json, estimators.md: section III.E's two estimates
recomputed from every declaration's evidence, paired.md: every strategy against dual on the
same seeds, the plots unless --no-plots) and prints the tables. Every row is checked (a known
task and strategy, an integer seed, numbers that are numbers and finite); a file without one
mission is refused, and so are files whose rows other versions made (plumesim or its commit,
MuJoCo, dm_control, NumPy, numba: one line says which) unless --mix-versions. Exit code 0 when
written, 2 on bad arguments, a file that is not a results file, rows of other versions or an
unwritable OUT, 4 when an output could not be written. It never imports MuJoCo, so MUJOCO_GL
does not matter to it.
"""

import sys
from pathlib import Path

from plumesim import cli

REPORT_FILES = ("summary.md", "summary.json", "estimators.md", "paired.md", "success_rate.png", "distributions.png")


def build_parser(prog: str | None = None) -> cli.ArgumentParser:
    parser = cli.ArgumentParser(prog=prog, description=__doc__)
    parser.add_argument("results", nargs="+", type=Path, help="results.jsonl files of finished batches")
    parser.add_argument("--out", type=cli.output_path, required=True, help="folder for the report")
    parser.add_argument("--no-plots", action="store_true", help="only the tables")
    parser.add_argument("--mix-versions", action="store_true", help="merge rows that other versions made (said in one line)")
    return parser


def main(argv=None, prog: str | None = None) -> int:
    parser = build_parser(prog)
    args = parser.parse_args(argv)
    try:
        for path in args.results:
            cli.check_input_file("results", path)
        out = cli.check_output_dir("--out", args.out, REPORT_FILES)
    except cli.UsageError as err:
        parser.fail(err)

    from plumesim.evaluation.reports import paired_times_markdown, paper_estimators_markdown, summary_markdown, write_report
    from plumesim.evaluation.results import ResultsFile, ResultsFileError
    from plumesim.evaluation.statistics import paired_times, paper_estimators, summarize
    from plumesim.evaluation.versions import check_versions

    rows: dict[str, dict] = {}
    try:
        records = {}
        for path in args.results:
            results = ResultsFile(path, repair=False)  # a report reads; it never rewrites a batch's file
            if not results.rows:
                cut = " (only a cut-off line)" if results.repairs else ""
                raise ResultsFileError(f"{path}: holds no mission row{cut}: not the results of a batch that flew")
            for note in results.repairs:
                print(f"note: {note}", file=sys.stderr)
            records[str(path)] = [row.get("versions") for row in results.rows]
            for row in results.rows:
                rows[row["key"]] = row
        check_versions(records, mix=args.mix_versions, say=lambda note: print(note, file=sys.stderr))
    except ResultsFileError as err:
        return cli.fail(cli.EXIT_USAGE, str(err))
    merged = list(rows.values())
    print(summary_markdown(summarize(merged)))
    estimators, paired = paper_estimators(merged), paired_times(merged)
    if estimators:  # the tables' headers alone say nothing: printed only when there are rows
        print(paper_estimators_markdown(estimators))
    if paired:
        print(paired_times_markdown(paired))
    try:
        if args.no_plots:
            from plumesim.atomic import write_json, write_text

            summary = summarize(merged)
            written = [write_text(out / "summary.md", summary_markdown(summary)), write_json(out / "summary.json", summary)]
        else:
            written = write_report(merged, out)
    except OSError as err:
        return cli.fail(cli.EXIT_WRITE, cli.describe_write_error(err, out))
    for path in written:
        print(f"wrote {path}")
    print(f"{len(merged)} missions from {len(args.results)} results file(s)")
    return 0
