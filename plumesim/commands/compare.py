"""Compare two Monte Carlo batches' results files: the same missions with the same rows, wall times apart.

    plumesim compare before/results.jsonl after/results.jsonl [--ignore traceback] [--mix-versions]

(in a checkout also ``python scripts/compare_batches.py``, the same options). Rows are matched by
mission key; the order of rows and of the keys within a row does not count, every other value
must be equal (floats bit for bit, NaN equal to NaN: a file equals itself). This is how a change
that must not change behaviour (a restructure) is checked: run the same batch before and after,
compare. The rows' version records are compared apart, in one line: files made under other
versions (plumesim or its commit, MuJoCo, dm_control, NumPy, numba; a batch before and after a
commit is such a pair) are refused unless --mix-versions, and then the rows are compared
without their records. Exit code 0 when identical, 1 when they differ (each difference printed,
at most --max-lines), 2 on a bad argument, a file that is not a results file, or files of other
versions without --mix-versions.
"""

import sys

from plumesim import cli


def build_parser(prog: str | None = None) -> cli.ArgumentParser:
    parser = cli.ArgumentParser(prog=prog, description=__doc__)
    parser.add_argument("first", help="a results.jsonl (plumesim mc --out)")
    parser.add_argument("second", help="the results.jsonl to compare it with")
    parser.add_argument("--ignore", action="append", default=None, metavar="FIELD",
                        help="a row field left out of the comparison (repeatable; default wall_time_s)")  # fmt: skip
    parser.add_argument("--max-lines", type=cli.number(kind=int, ge=1), default=20, help="differences printed at most")
    parser.add_argument("--mix-versions", action="store_true", help="compare files that other versions made (said in one line)")
    return parser


def main(argv=None, prog: str | None = None) -> int:
    parser = build_parser(prog)
    args = parser.parse_args(argv)

    from plumesim.evaluation.results import ResultsFileError, compare_rows, read_rows
    from plumesim.evaluation.versions import check_versions

    ignore = ["wall_time_s"] + (args.ignore or []) + ["versions"]  # the records are compared apart, below
    try:
        cli.check_input_file("first", args.first)
        cli.check_input_file("second", args.second)
        first, second = read_rows(args.first), read_rows(args.second)
        sources = {args.first: [r.get("versions") for r in first.values()]}
        sources[args.second if args.second != args.first else f"{args.second} (again)"] = [
            r.get("versions") for r in second.values()
        ]
        check_versions(sources, mix=args.mix_versions, say=lambda note: print(note, file=sys.stderr))
    except (cli.UsageError, ResultsFileError) as exc:
        parser.fail(exc)
    diffs = compare_rows(first, second, ignore=ignore)
    if not diffs:
        print(f"identical: {len(first)} missions, every field but {', '.join(ignore)}")
        return 0
    for line in diffs[: args.max_lines]:
        print(line)
    print(f"{len(diffs)} difference(s) between {args.first} ({len(first)} rows) and {args.second} ({len(second)} rows)")
    return 1
