"""Benchmark of ``infotaxis`` with its legs scored by the space-aware value (``InfotaxisConfig.score="space_aware"``):
the figures of :mod:`plumesim.benchmarks.infotaxis`, on the same tasks and seeds."""

from __future__ import annotations

from plumesim.benchmarks import infotaxis

__all__ = ["run"]


def run(quick: bool = False, make_env=None) -> dict:
    return infotaxis.run(quick=quick, make_env=make_env, score="space_aware")
