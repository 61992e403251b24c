"""Structures and tracks the tests (and the benchmarks) build (stickslip Systems and
excitations; the references that check them import nothing from stickslip)."""

from __future__ import annotations

import numpy as np

from stickslip import (
    Body, BodyPoint, Damper, FrictionElement, Harmonic, HarmonicSum, Spring, System, TrackPoint,
)


def random_structure(rng, n_bodies=3, n_friction=4, pitch=True, delay=0.03, damping=True,
                     kinetic_ratio=1.0, stiffness=2e5, mass=200.0, fs=(0.2, 0.8)):
    """Bodies (bounce, and pitch when ``pitch``) hung from two track inputs (the second
    ``delay`` s behind the first) and from each other by springs, with ``n_friction``
    independent friction elements between random points; limits ``fs`` times the spring force
    scale ``stiffness * 1 cm``."""
    for _ in range(200):
        bodies, elements = [], []
        half = {}
        for i in range(n_bodies):
            L = float(rng.uniform(1.0, 3.0))
            m = float(mass * rng.uniform(0.5, 2.0))
            bodies.append(Body(f"b{i}", m, m * L * L / 12.0 if pitch else None))
            half[f"b{i}"] = L / 2 if pitch else 0.0

        def point(name):
            if name.startswith("track"):
                return TrackPoint(int(name[-1]))
            return BodyPoint(name, float(rng.uniform(-half[name], half[name])))

        def ends(i, name):
            return (BodyPoint(name, half[name]), BodyPoint(name, -half[name])) if pitch else \
                (BodyPoint(name),)

        # each body hangs from the track (body 0) or from an earlier body, at both ends
        for i in range(n_bodies):
            name = f"b{i}"
            for q, p in enumerate(ends(i, name)):
                if i == 0:
                    other = TrackPoint(q % 2)
                else:
                    j = int(rng.integers(0, i + 1))
                    other = TrackPoint(q % 2) if j == i else BodyPoint(
                        f"b{j}", float(rng.uniform(-half[f'b{j}'], half[f'b{j}'])))
                k = float(stiffness * rng.uniform(0.5, 2.0))
                elements.append(Spring(f"k{i}_{q}", p, other, k))
                if damping and rng.uniform() < 0.5:
                    elements.append(Damper(f"c{i}_{q}", p, other, float(0.02 * k * rng.uniform())))
        names = [f"b{i}" for i in range(n_bodies)] + ["track0", "track1"]
        for f in range(n_friction):
            a = names[int(rng.integers(0, n_bodies))]
            b = a
            while b == a:
                b = names[int(rng.integers(0, len(names)))]
            lim = float(stiffness * 0.01 * rng.uniform(*fs))
            elements.append(FrictionElement(f"f{f}", point(a), point(b), lim,
                                            lim * kinetic_ratio))
        try:
            sys_ = System(tuple(bodies), tuple(elements), input_delays=(0.0, delay))
        except Exception:  # noqa: BLE001  (a degenerate draw: try again)
            continue
        if np.linalg.matrix_rank(sys_.friction.W) == n_friction and \
                np.linalg.eigvalsh(sys_.K).min() > 1e-6 * np.abs(sys_.K).max():
            return sys_
    raise RuntimeError("no valid random structure")


def chain(n, mass=100.0, stiffness=1e5, fs=300.0):
    """n bodies in a column, each joined to the one below (the first to the track) by a spring
    and a friction element."""
    bodies = tuple(Body(f"m{i}", mass) for i in range(n))
    elements = []
    for i in range(n):
        below = TrackPoint(0) if i == 0 else BodyPoint(f"m{i - 1}")
        elements.append(Spring(f"k{i}", BodyPoint(f"m{i}"), below, stiffness))
        elements.append(FrictionElement(f"f{i}", BodyPoint(f"m{i}"), below, fs))
    return System(bodies, tuple(elements))


def track_harmonics(n, rms, fmin, fmax, seed=1):
    """A track as n harmonics, log-spaced from fmin to fmax (Hz), amplitudes ~ 1/f scaled to
    the rms (m), random phases."""
    rng = np.random.default_rng(seed)
    f = np.geomspace(fmin, fmax, n) if n > 1 else np.array([fmin])
    a = 1.0 / f
    a *= rms * np.sqrt(2.0) / np.sqrt((a ** 2).sum())
    ph = rng.uniform(0, 2 * np.pi, n)
    return HarmonicSum(tuple(Harmonic(float(ai), float(2 * np.pi * fi), float(p))
                             for ai, fi, p in zip(a, f, ph)))
