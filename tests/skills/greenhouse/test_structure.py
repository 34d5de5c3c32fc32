"""Truss-level structure: the pieces of one truss are joined, two trusses are not."""

from __future__ import annotations

import math

from skills.greenhouse.structure import ChainLimits, join_fragments, split_chains


def chain(azimuth: float, z: float, radii: list[float], axis: tuple[float, float] = (0.0, 0.0)) -> list[tuple]:
    return [(axis[0] + r * math.cos(azimuth), axis[1] + r * math.sin(azimuth), z) for r in radii]


def test_the_two_ends_of_one_truss_are_one_truss() -> None:
    # a truss hanging at azimuth 2.8 rad whose middle is hidden: its first two and its last two tomatoes
    points = chain(2.8, 0.45, [0.06, 0.08]) + chain(2.82, 0.46, [0.17, 0.19])
    assert join_fragments(points, [[0, 1], [2, 3]], (0.0, 0.0), ChainLimits()) == [[0, 1, 2, 3]]


def test_trusses_at_other_heights_sides_or_counts_stay_apart() -> None:
    limits = ChainLimits(tomatoes=9)
    low_high = chain(2.8, 0.45, [0.06, 0.08]) + chain(2.8, 0.62, [0.06, 0.08])  # one above the other
    assert join_fragments(low_high, [[0, 1], [2, 3]], (0.0, 0.0), limits) == [[0, 1], [2, 3]]
    # a neighbour's truss at our truss's height, hanging off its own stem 0.3 m away, towards us
    ours = chain(2.6, 0.45, [0.07, 0.1, 0.12])
    theirs = chain(-math.pi / 2, 0.46, [0.07, 0.1, 0.12], axis=(0.0, 0.3))
    assert join_fragments(ours + theirs, [[0, 1, 2], [3, 4, 5]], (0.0, 0.0), limits) == [[0, 1, 2], [3, 4, 5]]
    # two full trusses side by side are more tomatoes than one truss carries
    full = chain(2.8, 0.45, [0.06, 0.08, 0.1, 0.12, 0.14]) + chain(2.85, 0.46, [0.07, 0.09, 0.11, 0.13, 0.15])
    groups = [[0, 1, 2, 3, 4], [5, 6, 7, 8, 9]]
    assert join_fragments(full, groups, (0.0, 0.0), limits) == groups


def test_a_neighbours_truss_hanging_into_ours_is_cut_off_and_one_truss_stays_whole() -> None:
    limits = ChainLimits(tomatoes=9)
    ours = chain(2.6, 0.75, [0.06, 0.08, 0.1])  # hangs towards the robot's left
    theirs = chain(-math.pi / 2 - 0.3, 0.77, [0.07, 0.09, 0.11], axis=(0.0, 0.3))  # off a stem 0.3 m away
    both = ours + theirs
    assert sorted(map(sorted, split_chains(both, [list(range(6))], (0.0, 0.0), limits))) == [[0, 1, 2], [3, 4, 5]]
    # one truss spreads over one direction only: split and joined again, it is one truss
    one = chain(2.8, 0.45, [0.06, 0.08, 0.1, 0.12, 0.14, 0.16])
    groups = split_chains(one, [list(range(6))], (0.0, 0.0), limits)
    assert [sorted(g) for g in join_fragments(one, groups, (0.0, 0.0), limits)] == [list(range(6))]
