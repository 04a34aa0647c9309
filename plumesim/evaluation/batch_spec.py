"""What a Monte Carlo batch holds: its missions (:class:`MissionSpec`) and how they are written.

A batch is the product tasks x strategies x seeds x parameter overrides (:func:`expand_batch`),
from the command line's seed list (:func:`parse_seeds`) and ``--set`` sweeps (:func:`parse_sweeps`).
:mod:`plumesim.evaluation.batch`, which runs them, re-exports these names.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
from typing import Any, Iterable, Mapping, Sequence

from plumesim.validation import SEED_MAX, ascii_number

__all__ = ["MissionSpec", "MAX_MISSIONS", "expand_batch", "hashable", "parse_seeds", "parse_sweep", "parse_sweeps"]

MAX_MISSIONS = 100_000
"""The most missions one batch may hold: its specs and rows are held in memory, and 100 000
missions are about 4 CPU-days (a mission of the paper's tasks takes a few core-seconds); a
larger study is several batches (each its own --out, or the same one: rows are
keyed by mission)."""
_WHY_MAX = "its missions are held in memory, and 100000 take about 4 CPU-days: split a larger study into batches"


@dataclasses.dataclass(frozen=True)
class MissionSpec:
    """One mission of a batch."""

    task: str
    """The task's name (a scenario of plumesim.mission.registry.SCENARIOS, or :attr:`scenario`'s)."""
    strategy: str
    """One of plumesim.planner.STRATEGIES."""
    seed: int
    """The mission's seed, in [0, 2**32 - 1]."""
    vehicle: str = "mujoco"
    """``mujoco`` (the full vehicle) or ``kinematic`` (the fast point-vehicle harness)."""
    overrides: tuple[tuple[str, Any], ...] = ()
    """Dotted-path parameter overrides, e.g. ``(("planner.theta_tr_deg", 15.0),)``, sorted by path; a
    vector is a tuple."""
    scenario: str | None = None
    """A scenario of its own, as the canonical JSON of plumesim.mission.scenario_files.scenario_json
    (``plumesim mc --scenario FILE``), named ``task``; None flies the registry's task."""

    def __post_init__(self):
        object.__setattr__(self, "overrides", tuple(sorted((str(k), hashable(v)) for k, v in self.overrides)))

    @property
    def key(self) -> str:
        """A canonical string naming this mission; equal specs have equal keys."""
        parts = [self.task, self.strategy, int(self.seed), self.vehicle, [list(o) for o in self.overrides]]
        if self.scenario is not None:
            parts.append(hashlib.sha256(self.scenario.encode()).hexdigest()[:16])
        return json.dumps(parts, separators=(",", ":"))

    def to_dict(self) -> dict:
        """The spec as a results row holds it.

        Returns:
            ``task``, ``strategy``, ``seed``, ``vehicle``, ``overrides`` (a dict) and, if set,
            ``scenario`` (as JSON data).
        """
        out = {
            "task": self.task,
            "strategy": self.strategy,
            "seed": int(self.seed),
            "vehicle": self.vehicle,
            "overrides": dict(self.overrides),
        }
        if self.scenario is not None:
            out["scenario"] = json.loads(self.scenario)
        return out

    @classmethod
    def from_dict(cls, row: Mapping[str, Any]) -> "MissionSpec":
        """The spec of a results row (:meth:`to_dict`'s fields).

        Args:
            row: a row, or :meth:`to_dict`'s dict.

        Returns:
            The spec.
        """
        scenario = row.get("scenario")
        return cls(
            task=row["task"],
            strategy=row["strategy"],
            seed=int(row["seed"]),
            vehicle=row.get("vehicle", "mujoco"),
            overrides=tuple(dict(row.get("overrides") or {}).items()),
            scenario=None if scenario is None else json.dumps(scenario, sort_keys=True, separators=(",", ":")),
        )


def hashable(value):
    """An override's value with its JSON lists as tuples (a vector: ``scenario.start_xy=[480,-200]``)."""
    if isinstance(value, list):
        return tuple(hashable(v) for v in value)
    return value


def parse_seeds(text: str, max_count: int = MAX_MISSIONS) -> list[int]:
    """Parse a list of seeds: ``"0-99"``, ``"3"`` or ``"0-9,20,30-32"`` (ranges inclusive).

    More than ``max_count`` seeds are refused before any list is built (``0-1000000000`` would
    not fit in memory).

    Args:
        text: the seeds, ranges ``N-M`` and single seeds separated by commas.
        max_count: the most seeds taken.

    Returns:
        The seeds in order, without repeats.

    Raises:
        ValueError: a part that is not ``N`` or ``N-M`` with ``0 <= N <= M``, a seed outside
            [0, SEED_MAX] (plumesim.validation.SEED_MAX), more than ``max_count`` seeds, or none.
    """
    ranges: list[tuple[int, int]] = []
    count = 0
    for part in str(text).split(","):
        part = part.strip()
        if not part:
            continue
        try:
            lo, sep, hi = part.partition("-")
            lo_i = ascii_number(lo.strip(), int)
            hi_i = ascii_number(hi.strip(), int) if sep else lo_i
            if hi_i < lo_i:
                raise ValueError
        except ValueError:
            raise ValueError(f"seeds = {text!r}: part {part!r} is not N or N-M with 0 <= N <= M") from None
        if lo_i < 0 or hi_i > SEED_MAX:
            raise ValueError(f"seeds = {text!r}: part {part!r}: each seed must be in [0, {SEED_MAX}]")
        count += hi_i - lo_i + 1
        if count > max_count:
            raise ValueError(
                f"seeds = {text!r}: more than {max_count} seeds (a batch holds at most {MAX_MISSIONS} missions: {_WHY_MAX})"
            )
        ranges.append((lo_i, hi_i))
    if not ranges:
        raise ValueError(f"seeds = {text!r}: no seeds given (expected e.g. 0-99 or 0,3,5)")
    return list(dict.fromkeys(seed for lo, hi in ranges for seed in range(lo, hi + 1)))


def _parse_value(text: str) -> Any:
    try:
        return json.loads(text)
    except (ValueError, RecursionError):  # not JSON (a word), an integer of thousands of digits, brackets nested deep
        return text


def _split_values(text: str, values: str) -> list[str]:
    """The sweep's values: ``values`` split at the commas outside brackets (``[480,-200],[400,0]`` is two)."""
    parts, depth, start = [], 0, 0
    for i, ch in enumerate(values):
        if ch in "[{":
            depth += 1
        elif ch in "]}":
            depth -= 1
            if depth < 0:
                raise ValueError(f"--set {text!r}: a {ch!r} closes nothing")
        elif ch == "," and depth == 0:
            parts.append(values[start:i])
            start = i + 1
    if depth != 0:
        raise ValueError(f"--set {text!r}: a bracket is not closed")
    parts.append(values[start:])
    return [p.strip() for p in parts if p.strip()]


def parse_sweep(text: str) -> tuple[str, list[Any]]:
    """Parse one ``--set`` argument: ``"planner.theta_tr_deg=15,25,35"``.

    A vector is written in brackets, ``scenario.start_xy=[480,-200]`` (and ``[480,-200],[400,0]``
    sweeps two). A value that is not JSON stays a string (``sensor.kind=gaussian``).

    Args:
        text: ``PATH=V1[,V2...]``, the path ``section.field``.

    Returns:
        ``(path, values)``: ``("planner.theta_tr_deg", [15, 25, 35])``.

    Raises:
        ValueError: no ``=``, a path that is not ``section.field``, no values, a value given
            twice, or a bracket that is not closed.
    """
    if "=" not in text:
        raise ValueError(f"--set {text!r}: expected PATH=V1[,V2...], e.g. planner.theta_tr_deg=15,25,35")
    path, values = text.split("=", 1)
    path = path.strip()
    if not path or "." not in path:
        raise ValueError(f"--set {text!r}: PATH must be section.field, e.g. planner.theta_tr_deg")
    parsed = [hashable(_parse_value(v)) for v in _split_values(text, values)]
    if not parsed:
        raise ValueError(f"--set {text!r}: no values after '='")
    seen = set()
    for value in parsed:
        tag = json.dumps(value, sort_keys=True)
        if tag in seen:
            raise ValueError(f"--set {text!r}: the value {value!r} is given twice")
        seen.add(tag)
    return path, parsed


def parse_sweeps(texts: Iterable[str]) -> dict[str, list[Any]]:
    """Parse every ``--set`` of a batch.

    Args:
        texts: the ``--set`` arguments (:func:`parse_sweep`).

    Returns:
        ``{path: values}``.

    Raises:
        ValueError: a bad argument, or the same path given twice.
    """
    sweeps: dict[str, list[Any]] = {}
    for text in texts:
        path, values = parse_sweep(text)
        if path in sweeps:
            raise ValueError(f"--set {text!r}: {path} is already set (give all its values in one --set {path}=V1,V2,...)")
        sweeps[path] = values
    return sweeps


def expand_batch(
    tasks: Sequence[str],
    strategies: Sequence[str],
    seeds: Sequence[int],
    sweeps: Mapping[str, Sequence[Any]] | None = None,
    vehicle: str = "mujoco",
    scenarios: Mapping[str, str] | None = None,
) -> list[MissionSpec]:
    """Every combination of tasks, strategies, sweep values and seeds, as mission specs.

    Args:
        tasks: the tasks' names.
        strategies: the strategies' names.
        seeds: the seeds (:func:`parse_seeds`).
        sweeps: ``{path: values}`` (:func:`parse_sweeps`); each combination of values is a
            mission's overrides.
        vehicle: ``"mujoco"`` or ``"kinematic"``.
        scenarios: maps a task of ``tasks`` to its own scenario's JSON (:attr:`MissionSpec.scenario`).

    Returns:
        The specs: by task, strategy, sweep values, then seed.

    Raises:
        ValueError: more than :data:`MAX_MISSIONS` missions.
    """
    scenarios = dict(scenarios or {})
    total = len(tasks) * len(strategies) * len(seeds) * math.prod(len(v) for v in (sweeps or {}).values())
    if total > MAX_MISSIONS:
        raise ValueError(
            f"the batch holds {total} missions (tasks x strategies x seeds x --set values): at most {MAX_MISSIONS} ({_WHY_MAX})"
        )
    combos: list[tuple[tuple[str, Any], ...]] = [()]
    for path, values in (sweeps or {}).items():
        combos = [c + ((path, v),) for c in combos for v in values]
    return [
        MissionSpec(task=t, strategy=s, seed=int(seed), vehicle=vehicle, overrides=combo, scenario=scenarios.get(t))
        for t in tasks
        for s in strategies
        for combo in combos
        for seed in seeds
    ]
