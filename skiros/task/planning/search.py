"""Which search Fast Downward runs: a task's ``planning: search:`` (or ``optimal: true``).

==============  ==========================================  ==========================================
name            Fast Downward                                what it costs
==============  ==========================================  ==========================================
``first``       greedy best-first search (lazy) with the     the default: the first plan found, usually
                FF heuristic and its preferred operators     a few steps longer than the shortest; the
                (LAMA's first search without landmarks)      problem is cut to what can matter first
                                                             (:mod:`~skiros.task.planning.relevance`)
``lama-first``  ``lama-first``: the same with the landmark   better guided on puzzle-like problems, but
                heuristic beside FF                          finding the landmarks grows with their
                                                             square: 3.4 s of CPU at 1000 parts where
                                                             ``first`` takes 0.7 s; cut as ``first``
``anytime``     ``seq-sat-lama-2011``: LAMA, then weighted   uses the whole timeout improving the plan
                A* with falling weights while time is left   (the best one found is kept); the whole
                                                             problem, so that no shorter plan is cut
``optimal``     ``seq-opt-lmcut``: A* with the LM-cut        a shortest plan (each step costs 1),
                heuristic                                    proved; exponential in the problem's size:
                                                             seconds for a dozen parts, beyond any
                                                             timeout for hundreds; the whole problem
==============  ==========================================  ==========================================

Anything else with a parenthesis is a Fast Downward search configuration
(``astar(blind())``) run on the full problem.
"""

from __future__ import annotations

from dataclasses import dataclass

DEFAULT_SEARCH = "first"


@dataclass(frozen=True)
class Search:
    """A search: its name, the arguments of Fast Downward's search component, whether it
    improves plans until the timeout (``anytime``), whether a sub-problem may stand for the
    problem (``restrict``: only when any plan will do) and whether its heuristics take axioms
    (``axioms``: else quantified conditions are expanded first, see
    :mod:`~skiros.task.planning.pddl_text`)."""

    name: str
    arguments: tuple[str, ...]
    anytime: bool = False
    restrict: bool = False
    axioms: bool = True


def _lama(pref: str) -> tuple[str, ...]:
    """LAMA 2011, as Fast Downward's driver writes it (``seq-sat-lama-2011``: ``pref=true``)."""
    lm = f"landmark_sum(lm_reasonable_orders_hps(lm_rhw()),pref={pref})"
    return (
        "--search",
        "--if-unit-cost",
        f"let(hlm, {lm},let(hff, ff(),iterated([lazy_greedy([hff,hlm],preferred=[hff,hlm]),"
        "lazy_wastar([hff,hlm],preferred=[hff,hlm],w=5),lazy_wastar([hff,hlm],preferred=[hff,hlm],w=3),"
        "lazy_wastar([hff,hlm],preferred=[hff,hlm],w=2),lazy_wastar([hff,hlm],preferred=[hff,hlm],w=1)"
        "],repeat_last=true)))",
        "--if-non-unit-cost",
        f"let(hlm1, eval_modify_costs({lm},cost_type=one),let(hff1, eval_modify_costs(ff(),cost_type=one),"
        f"let(hlm2, eval_modify_costs({lm},cost_type=plusone),let(hff2, eval_modify_costs(ff(),cost_type=plusone),"
        "iterated([lazy_greedy([hff1,hlm1],preferred=[hff1,hlm1],cost_type=one,reopen_closed=false),"
        "lazy_greedy([hff2,hlm2],preferred=[hff2,hlm2],reopen_closed=false),"
        "lazy_wastar([hff2,hlm2],preferred=[hff2,hlm2],w=5),lazy_wastar([hff2,hlm2],preferred=[hff2,hlm2],w=3),"
        "lazy_wastar([hff2,hlm2],preferred=[hff2,hlm2],w=2),lazy_wastar([hff2,hlm2],preferred=[hff2,hlm2],w=1)"
        "],repeat_last=true)))))",
        "--always",
    )


#: Fast Downward's aliases (its driver's ``aliases.py``) that a task may name, as search arguments
ALIASES: dict[str, tuple[str, ...]] = {
    "lama-first": (
        "--search",
        "let(hlm, eval_modify_costs(landmark_sum(lm_factory=lm_reasonable_orders_hps(lm_rhw()),pref=false),"
        "cost_type=one),let(hff, eval_modify_costs(ff(),cost_type=one),"
        "lazy_greedy([hff,hlm],preferred=[hff,hlm],cost_type=one,reopen_closed=false)))",
    ),
    "seq-sat-lama-2011": _lama("true"),
    "lama": _lama("false"),
    "seq-opt-lmcut": ("--search", "astar(lmcut())"),
}

#: LAMA's first iteration without the landmark heuristic
_GREEDY_FF = "let(hff, ff(), lazy_greedy([hff], preferred=[hff], cost_type=one, reopen_closed=false))"

SEARCHES = {
    "first": Search("first", ("--search", _GREEDY_FF), restrict=True),
    "lama-first": Search("lama-first", ALIASES["lama-first"], restrict=True),
    "anytime": Search("anytime", ALIASES["seq-sat-lama-2011"], anytime=True),
    "optimal": Search("optimal", ALIASES["seq-opt-lmcut"], axioms=False),
}


def search_named(name: str) -> Search:
    """The search called ``name``, or a Fast Downward configuration; ValueError if neither."""
    found = SEARCHES.get(name)
    if found is not None:
        return found
    if "(" in name and name.endswith(")"):
        return Search(name, ("--search", name))
    raise ValueError(
        f"unknown search '{name}' (one of {', '.join(SEARCHES)}, or a Fast Downward search such as astar(blind()))"
    )


def alias_named(name: str) -> Search:
    """A search by the name of a Fast Downward alias (``lama-first``…); ValueError if unknown."""
    if name not in ALIASES:
        raise ValueError(f"unknown Fast Downward alias '{name}' (known here: {', '.join(ALIASES)})")
    return Search(name, ALIASES[name], anytime=name in ("seq-sat-lama-2011", "lama"))
