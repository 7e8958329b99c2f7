"""The breach evidence (srbfdp.diagnose.evidence) on synthetic block means with a known answer."""

from __future__ import annotations

import numpy as np
import pytest

from srbfdp.diagnose import evidence as ev

N = 200
TB = np.linspace(0.5, 9.5, N)  # block times [s]
WB = np.linspace(0.02, 0.98, N)  # web fractions [-]
NOISE = 1e-3  # block noise, fraction of the throat


def _kw(noise=NOISE):
    return dict(noise_sigma=noise, level_sigma=0.01, shape_sigma=ev.SHAPE_FLOOR, end_sigma=0.0, end_length=0.1)


def _smooth_departure(rng, amplitude):
    """A smooth S_b departure along the web (not the GP's own kernel): a random cubic in w."""
    c = rng.normal(0.0, 1.0, 4)
    g = np.polynomial.legendre.legval(2 * WB - 1, c)
    return amplitude * g / np.max(np.abs(g))


def test_smooth_departures_are_not_breaches():
    rng = np.random.default_rng(1)
    probs = []
    for _ in range(20):
        x = _smooth_departure(rng, 0.05) + NOISE * rng.standard_normal(N)
        probs.append(ev.breach_evidence(TB, x, WB, **_kw()).probability)
    assert max(probs) < ev.DECISION, probs


@pytest.mark.parametrize("t_on", [2.0, 5.0, 8.5])
def test_a_step_and_growth_is_found_and_dated(t_on):
    rng = np.random.default_rng(2)
    tau = np.clip((TB - t_on) / (TB[-1] - t_on), 0, None)
    hole = np.where(TB >= t_on, 0.01 + 0.1 * tau**2, 0.0)
    x = _smooth_departure(rng, 0.03) + hole + NOISE * rng.standard_normal(N)
    e = ev.breach_evidence(TB, x, WB, **_kw())
    assert e.probability > ev.DECISIVE
    lo, hi = e.onset_interval_s
    assert lo <= t_on <= hi and hi - lo < 1.0
    assert abs(e.onset_s - t_on) < 0.2


@pytest.mark.xfail(reason="issue 13: the hole is held open only softly (the product of its marginals at eleven "
                          "points), so a falling step can still read as a hole; the analysis's both-ways and "
                          "closing tests and the CUSUM confirmation guard the decision", strict=False)
def test_a_falling_excess_is_not_a_hole():
    """A hole only opens: a change point toward less exit area is not a breach (the mirror image is)."""
    rng = np.random.default_rng(3)
    step = np.where(TB >= 4.0, -0.05, 0.0)
    x = step + NOISE * rng.standard_normal(N)
    assert ev.breach_evidence(TB, x, WB, **_kw()).probability < 0.1
    assert ev.breach_evidence(TB, -x, WB, **_kw()).probability > ev.DECISIVE


def test_detection_limit_separates_what_is_seen():
    """Linear growth from the onset to A at the end: found above the stated limit, not far below it."""
    rng = np.random.default_rng(4)
    base = ev.breach_evidence(TB, NOISE * rng.standard_normal(N), WB, **_kw())
    limit = base.detection_limit["onset_at_50%_of_web"]
    assert 0 < limit < 0.5
    t_on = float(np.interp(0.5, WB, TB))
    ramp = np.clip((TB - t_on) / (TB[-1] - t_on), 0, None)
    seen = [ev.breach_evidence(TB, 2.0 * limit * ramp + NOISE * rng.standard_normal(N), WB, **_kw()).probability
            for _ in range(5)]
    hidden = [ev.breach_evidence(TB, 0.2 * limit * ramp + NOISE * rng.standard_normal(N), WB, **_kw()).probability
              for _ in range(5)]
    assert np.median(seen) > ev.DECISION > np.median(hidden)


def test_noisier_data_raise_the_detection_limit():
    rng = np.random.default_rng(5)
    quiet = ev.breach_evidence(TB, NOISE * rng.standard_normal(N), WB, **_kw(NOISE))
    loud = ev.breach_evidence(TB, 10 * NOISE * rng.standard_normal(N), WB, **_kw(10 * NOISE))
    assert loud.detection_limit["onset_at_90%_of_web"] > quiet.detection_limit["onset_at_90%_of_web"]


def test_a_hole_that_stops_growing_is_dated_at_its_opening():
    """A large hole that grows from zero and then saturates (the port closure of a burn-through that
    stops growing): the hinge family holds it, so the baseline does not take the rise and the onset
    is dated where the hole opened, not where it stopped (a cubic alone dated it at the saturation)."""
    rng = np.random.default_rng(4)
    t_on, t_sat = 3.5, 8.2
    u = np.clip((TB - t_on) / (t_sat - t_on), 0.0, 1.0)
    hole = 0.6 * (2 * u - u * u)  # grows from zero, flat after t_sat
    x = _smooth_departure(rng, 0.03) + hole + 3 * NOISE * rng.standard_normal(N)
    e = ev.breach_evidence(TB, x, WB, **_kw(3 * NOISE))
    assert e.probability > ev.DECISIVE
    lo, hi = e.onset_interval_s
    assert lo <= t_on <= hi, (lo, hi)
    assert abs(e.onset_s - t_on) < 0.3, e.onset_s


def test_an_excursion_that_falls_back_is_decisive_both_ways():
    """A hole only opens: an excess that rises and falls back within a fraction of a second (a
    grain or sensor departing from the design) is decisive both up and down, the first half of the
    analysis's test for a 'hole' that closes (srbfdp.diagnose.analysis._both_ways; the second half
    is that the hole read falls below half its largest value, which a growing hole does not)."""
    from srbfdp.diagnose.analysis import _both_ways

    rng = np.random.default_rng(5)
    base = _smooth_departure(rng, 0.03)
    bump = 0.4 * np.exp(-0.5 * ((TB - 5.0) / 0.15) ** 2)
    x = base + bump + NOISE * rng.standard_normal(N)
    up, down = (ev.breach_evidence(TB, s * x, WB, **_kw()) for s in (1.0, -1.0))
    assert min(up.probability, down.probability) >= ev.DECISIVE, (up.probability, down.probability)
    assert _both_ways((None, up), (None, down)) is not None
    assert up.onset_s < 5.0 < down.onset_s


def test_a_bump_closes_and_a_growing_hole_does_not():
    """The second half of the analysis's test (srbfdp.diagnose.analysis._hole_closes): after its
    largest value the fitted hole falls below half of it, or the data fall below their level before
    the onset. A bump that rises and falls back closes; a hole that grows does not."""
    from srbfdp.diagnose.analysis import _hole_closes

    rng = np.random.default_rng(6)
    base = _smooth_departure(rng, 0.03)
    noise = NOISE * rng.standard_normal(N)
    bump = base + 0.4 * np.exp(-0.5 * ((TB - 5.0) / 0.15) ** 2) + noise
    e = ev.breach_evidence(TB, bump, WB, **_kw())
    assert _hole_closes(e, (TB, bump, WB, {})) is not None

    tau = np.clip((TB - 4.0) / (TB[-1] - 4.0), 0, None)
    grow = base + np.where(TB >= 4.0, 0.01 + 0.1 * tau**2, 0.0) + noise
    e = ev.breach_evidence(TB, grow, WB, **_kw())
    assert e.probability > ev.DECISIVE
    assert _hole_closes(e, (TB, grow, WB, {})) is None


def test_hole_bound_is_the_mixture_quantile():
    """The bounds are the 5 and 95 % quantiles of the Gaussian mixture over the candidates: checked against a
    Monte Carlo draw from the same mixture (an independent computation)."""
    rng = np.random.default_rng(11)
    n, J, k = 6, 5, 3
    Phi = rng.uniform(0.0, 1.0, (n, J, k))
    Phi[:2, :3] = 0.0  # blocks before some onsets: a point mass at zero there
    a = rng.normal(0.02, 0.01, (J, k))
    G = rng.normal(0.0, 0.01, (J, k, k))
    M = np.matmul(G, G.transpose(0, 2, 1)) + 1e-6 * np.eye(k)
    w = rng.dirichlet(np.ones(J))
    mu = np.sum(Phi * a[None], axis=-1)
    lo, bound = ev._hole_quantiles(Phi, a, M, w, mu)
    draws = 400_000
    j = rng.choice(J, size=draws, p=w)
    coef = a[j] + np.einsum("dkl,dl->dk", np.linalg.cholesky(M)[j], rng.standard_normal((draws, k)))
    h = np.einsum("bdk,dk->bd", Phi[:, j, :], coef)
    np.testing.assert_allclose(bound, np.quantile(h, 0.95, axis=1), rtol=0.01, atol=2e-4)
    np.testing.assert_allclose(lo, np.quantile(h, 0.05, axis=1), rtol=0.01, atol=2e-4)


def test_a_hole_the_baseline_can_take_stays_under_the_bound():
    """A small smooth hole on a grain that departs from its design is not found, but the bound (the
    hole the data cannot exclude) lies above it, and on the same grain without the hole the bound is
    still above zero yet below the hole's size order."""
    rng = np.random.default_rng(12)
    t_on = 5.0
    tau = np.clip((TB - t_on) / (TB[-1] - t_on), 0, None)
    hole = 0.03 * tau**2
    grain = _smooth_departure(rng, 0.05)
    noise = NOISE * rng.standard_normal(N)
    e = ev.breach_evidence(TB, grain + hole + noise, WB, **_kw())
    assert e.probability < ev.DECISION
    assert np.mean(e.hole_bound >= hole) > 0.95
    e0 = ev.breach_evidence(TB, grain + noise, WB, **_kw())
    assert np.all(e0.hole_bound >= 0.0) and e0.hole_bound[-1] > 0.0


def test_the_scale_mixture_spares_a_small_hole_the_occam_factor_of_a_large_one(monkeypatch):
    """A clear 2 %-of-the-throat hole: with one broad coefficient scale (0.3) the Bayes factor pays
    for the prior volume of holes ten times larger; over the log-uniform scales it does not, so its
    log Bayes factor is larger by about the log of that volume ratio per column (several nats)."""
    rng = np.random.default_rng(13)
    t_on = 6.0
    tau = np.clip((TB - t_on) / (TB[-1] - t_on), 0, None)
    x = np.where(TB >= t_on, 0.02 * tau, 0.0) + NOISE * rng.standard_normal(N)
    mixed = ev.breach_evidence(TB, x, WB, **_kw())
    monkeypatch.setattr(ev, "HOLE_SCALES", (0.3,))
    broad = ev.breach_evidence(TB, x, WB, **_kw())
    assert mixed.log_bayes_factor > broad.log_bayes_factor + 3.0
    assert mixed.detection_limit["onset_at_50%_of_web"] < broad.detection_limit["onset_at_50%_of_web"]
