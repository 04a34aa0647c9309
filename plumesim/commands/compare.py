"""Compare two Monte Carlo batches' results files: the same missions with the same rows, wall times apart.

    plumesim compare before/results.jsonl after/results.jsonl [--ignore traceback]

(in a checkout also ``python scripts/compare_batches.py``, the same options). Rows are matched by
mission key; the order of rows and of the keys within a row does not count, every other value
must be equal (floats bit for bit). This is how a change that must not change behaviour (issue
13's restructure) is checked: run the same batch before and after, compare. Exit code 0 when
identical, 1 when they differ (each difference printed, at most --max-lines), 2 on a bad
argument or a file that is not a results file.
"""

from plumesim import cli


def build_parser(prog: str | None = None) -> cli.ArgumentParser:
    parser = cli.ArgumentParser(prog=prog, description=__doc__)
    parser.add_argument("first", help="a results.jsonl (plumesim mc --out)")
    parser.add_argument("second", help="the results.jsonl to compare it with")
    parser.add_argument("--ignore", action="append", default=None, metavar="FIELD",
                        help="a row field left out of the comparison (repeatable; default wall_time_s)")  # fmt: skip
    parser.add_argument("--max-lines", type=cli.number(kind=int, ge=1), default=20, help="differences printed at most")
    return parser


def main(argv=None, prog: str | None = None) -> int:
    parser = build_parser(prog)
    args = parser.parse_args(argv)

    from plumesim.evaluation.results import ResultsFileError, compare_rows, read_rows

    ignore = ["wall_time_s"] + (args.ignore or [])
    try:
        first, second = read_rows(args.first), read_rows(args.second)
    except (OSError, ResultsFileError, UnicodeDecodeError) as exc:
        parser.fail(exc)
    diffs = compare_rows(first, second, ignore=ignore)
    if not diffs:
        print(f"identical: {len(first)} missions, every field but {', '.join(ignore)}")
        return 0
    for line in diffs[: args.max_lines]:
        print(line)
    print(f"{len(diffs)} difference(s) between {args.first} ({len(first)} rows) and {args.second} ({len(second)} rows)")
    return 1
