"""A left-right symmetric vehicle: mirror friction elements switch at the same instants.

The three-piece wagon's left and right side frames get the same rail profile, so in exact
arithmetic the left and right wedges are mirror images: each event of a left wedge has its
right twin at the same instant, and the left and right side frames move alike. In floating
point the twins' roots are a rounding apart, found jointly or one after the other -- the
degenerate case a per-element event rule can get wrong (static = kinetic friction, so a
breakaway starts with zero relative acceleration).
"""

from __future__ import annotations

import numpy as np
import pytest

from builders import track_harmonics
from stickslip import Exact, simulate
from stickslip.model.vehicles import three_piece_wagon

T_END = 10.0


def track():
    """The freight benchmark's track: 40 harmonics 0.5-20 Hz, 3 mm rms."""
    return track_harmonics(40, 0.003, 0.5, 20.0)


def mirror_index(names):
    swap = {"left": "right", "right": "left"}
    out = []
    for n in names:
        side = "left" if "left" in n else "right"
        out.append(names.index(n.replace(side, swap[side])))
    return out


def assert_matched(events, reference, element_of):
    """Each event has one in ``reference`` of the same kind, on element ``element_of[j]``,
    within 1e-9 s."""
    for e in events:
        same = reference[(reference["element"] == element_of[e["element"]])
                         & (reference["kind"] == e["kind"])]
        assert np.min(np.abs(same["t"] - e["t"])) <= 1e-9, e


@pytest.mark.parametrize("damping", ["variable", "constant"])
@pytest.mark.parametrize("dt_out", [1e-3, 2e-3])
def test_mirror_wedges_switch_together(damping, dt_out):
    w = three_piece_wagon(damping=damping)
    res = simulate(w, track(), Exact(dt_out=dt_out), t_span=T_END)
    assert res.stats.n_events > 5000  # a run full of stick-slip (not a trivial pass)
    assert_matched(res.events, res.events, mirror_index(list(w.friction_names)))
    # the side frames' bounce and pitch, left against right (DOFs named by their bodies)
    desc = list(w.dof_descriptions)
    for a_, b_ in (("front_left", "front_right"), ("rear_left", "rear_right")):
        ia = [i for i, d in enumerate(desc) if d.startswith(a_ + " ")]
        ib = [i for i, d in enumerate(desc) if d.startswith(b_ + " ")]
        assert len(ia) == len(ib) == 2
        assert np.abs(res.q[:, ia] - res.q[:, ib]).max() <= 1e-12


def net_switches(ev):
    """The events less the switches undone at the same instant (a twin pair that breaks away,
    comes to rest and breaks away again within 1e-9 s: a stick of zero duration, which moves
    nothing): per element, an event that reverses the one before it at the same instant
    cancels it."""
    kept = []
    for j in np.unique(ev["element"]):
        stack = []
        for e in ev[ev["element"] == j]:
            if stack and abs(stack[-1]["t"] - e["t"]) <= 1e-9 and stack[-1]["kind"] != e["kind"]:
                stack.pop()
            else:
                stack.append(e)
        kept.extend(stack)
    return kept


def test_mirror_wedges_without_rows():
    """Without rows the cells end elsewhere and the rear a-wedges' twin breakaways at
    t = 9.510035 s are found one selection after the other: the first one's velocity must stay
    a known root through the second selection at that instant (it once read a rounding-level
    deceleration as "comes to rest", and the twins alternated between stick and slip until the
    Zeno guard stopped the run). The same switches as with rows (up to sticks of zero duration
    at one instant), the twins still mirrored, and the same final state."""
    w = three_piece_wagon()
    bare = simulate(w, track(), Exact(), t_span=T_END, record=False)
    rows = simulate(w, track(), Exact(), t_span=T_END)
    a, b = net_switches(bare.events), net_switches(rows.events)
    assert len(a) == len(b) > 5000
    ev = rows.events
    for e in a:
        same = ev[(ev["element"] == e["element"]) & (ev["kind"] == e["kind"])]
        assert np.min(np.abs(same["t"] - e["t"])) <= 1e-9, e
    mirror = mirror_index(list(w.friction_names))
    ev = bare.events
    for e in ev:
        twin = ev[(ev["element"] == mirror[e["element"]]) & (ev["kind"] == e["kind"])]
        assert np.min(np.abs(twin["t"] - e["t"])) <= 1e-9, e
    assert np.abs(bare.q[-1] - rows.q[-1]).max() <= 1e-12
    assert np.abs(bare.v[-1] - rows.v[-1]).max() <= 1e-10
