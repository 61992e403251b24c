"""Property-based tests (Hypothesis): random structures under every treatment keep their
invariants (`property_checks.check`). ``STICKSLIP_FUZZ_EXAMPLES`` sets the number of examples
(default 10 in the suite; ``benchmarks/fuzz.py`` runs thousands with a summary)."""

from __future__ import annotations

import os

from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

import property_checks
from property_checks import check, structure, track
from stickslip import Exact, simulate

EXAMPLES = int(os.environ.get("STICKSLIP_FUZZ_EXAMPLES", "10"))


@settings(max_examples=EXAMPLES, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 2 ** 30), n_bodies=st.integers(1, 3), n_friction=st.integers(1, 4),
       pitch=st.booleans(), damping=st.booleans(), kinetic_ratio=st.sampled_from([1.0, 0.7]),
       loaded=st.booleans(), kind=st.sampled_from(["harmonic", "spline"]))
def test_random_structures_keep_their_invariants(seed, n_bodies, n_friction, pitch, damping,
                                                 kinetic_ratio, loaded, kind):
    # independent friction elements: at most one per DOF
    assume(n_friction <= n_bodies * (2 if pitch else 1))
    check(seed, n_bodies, n_friction, pitch, damping, kinetic_ratio, loaded, kind)


# draws the long fuzz profile (benchmarks/fuzz.py) found failing, kept as regressions
FOUND = [
    # an element touching down from lift-off while moving was taken as starting at rest: the
    # closed form found a false "comes to rest" root 0.1 ms later (its velocity back at the
    # touchdown value) and slipped it against its velocity; 4.3 mm off DOP853 and Karnopp
    dict(seed=436487150, n_bodies=3, n_friction=3, pitch=False, damping=False,
         kinetic_ratio=0.7, loaded=True, kind="harmonic"),
    # Karnopp held the relative velocity at its band's edge, where it entered: rounding
    # crossed the discontinuity every step, 10^7 steps for 0.7 s at eta = 1e-4 (now 12 345)
    dict(seed=6010909, n_bodies=1, n_friction=1, pitch=False, damping=True,
         kinetic_ratio=1.0, loaded=True, kind="harmonic"),
    # an element reversing and sticking again 80 us later (t = 0.7926 s): the reference's
    # enumeration restarted on its velocity's zero at the reversal without deciding, for 25
    # minutes; it now gives up (no verdict) and Karnopp's convergence holds Exact to account
    dict(seed=833399700, n_bodies=3, n_friction=2, pitch=True, damping=False,
         kinetic_ratio=1.0, loaded=False, kind="spline"),
    # a lifted element touching down while moving (1.7 m/s, its normal force rising at
    # 92 kN/s): at the contact event its normal force was -1.3e-10 N, beyond the selection's
    # 64 roundings; judged lifted again, the contact fired again at once: "chattering"
    dict(seed=745677493, n_bodies=3, n_friction=2, pitch=False, damping=False,
         kinetic_ratio=1.0, loaded=True, kind="harmonic"),
    # element 1 sticks for 123 us (t = 0.06878 s): the reference's steps passed the root pair
    # unseen (2.3e-8 m off Exact, which its DOP853 propagation matched to 4e-16 m, the same 86
    # events); with its steps 20 times shorter it finds the stick, 1.3e-12 m from Exact
    dict(seed=177324748, n_bodies=2, n_friction=3, pitch=True, damping=True,
         kinetic_ratio=1.0, loaded=False, kind="spline"),
]
# (the draws whose DOP853 cross-check stopped as false chattering, reported "unavailable",
# are tests/integrate/test_loaded_friction.py::test_numerical_propagation_sees_a_slip_... and
# ::test_numerical_propagation_fires_only_what_falls_from_a_wrong_start)


def test_draws_the_fuzz_found():
    for kw in FOUND:
        check(**kw)


def test_an_undecided_reference_gives_no_verdict_and_karnopp_still_judges(monkeypatch):
    # whether the enumeration decides FOUND[2] hangs on its own rounding: it gave up with the
    # numpy and scipy of 2026-12-21, and decides (5e-15 m from Exact, which
    # test_draws_the_fuzz_found holds to 1e-8) with numpy 2.4.6 and scipy 1.17.1. Its giving
    # up is forced here, so that the no-verdict path is what this test runs
    def undecided(self, *args, **kwargs):
        raise RuntimeError("reference: 201 restarts without a mode change (forced)")

    monkeypatch.setattr(property_checks.Reference, "solve", undecided)
    out = check(**FOUND[2])
    assert str(out["vs_reference"]).startswith("unavailable (reference: ")
    # Karnopp at eta = 1e-6 within 1e-7 m of Exact over the whole run, the re-stick included
    assert out["karnopp_errors"][1] <= 1e-7


def test_a_touchdown_a_rounding_below_zero_regains_contact():
    # FOUND[3]: the lifted element f0 touches down at t = 0.9784 s and slips on; the same
    # events as the DOP853 propagation (a numerical integration of the same law)
    kw = dict(FOUND[3])
    exc, _ = track(kw["seed"], kw.pop("kind"))
    sy = structure(**kw)
    ex = simulate(sy, exc, Exact(), t_span=1.0)
    num = simulate(sy, exc, Exact(propagation="numerical"), t_span=1.0, rtol=1e-12, atol=1e-14)
    assert [(int(e["element"]), str(e["kind"])) for e in ex.events] == \
        [(int(e["element"]), str(e["kind"])) for e in num.events]
    assert abs(ex.events["t"] - num.events["t"]).max() < 1e-9
    touch = [e for e in ex.events if e["t"] > 0.97 and e["element"] == 0]
    assert [str(e["kind"]) for e in touch] == ["slip"]
