"""Noisy semantic observations (eq. (1)-(3)) and Lemma 3.4's Chernoff bound."""

import numpy as np
import pytest

from pmc_kit.rl.sensing import Sensor, chernoff_bound

APS = ("A", "B", "C", "T")


@pytest.mark.parametrize("p1,n", [(0.8, 15), (0.8, 40), (0.7, 60), (0.9, 10)])
def test_majority_vote_error_below_chernoff_bound(grid10, p1, n):
    """Empirical P(L_H(pi) != L*(pi)) after n observations of each region, over many
    independent sensors, is below exp(-n p1 (1 - 1/(2 p1))^2 / 2) with margin."""
    trials = 300
    errors = total = 0
    rng = np.random.default_rng(1234 + n)
    for _ in range(trials):
        sensor = Sensor(grid10, APS, p1=p1, rng=rng)
        for _ in range(n):
            sensor.sense()
        errors += sensor.errors()
        total += len(sensor.regions)
    rate = errors / total
    bound = chernoff_bound(n, p1)
    # binomial standard error of the estimate, 4 sigma of slack below the bound
    se = np.sqrt(bound * (1 - bound) / total)
    assert rate <= bound - 4 * se or rate == 0, (rate, bound)
    assert bound < 1


def test_error_rate_decreases_to_zero(grid10):
    rng = np.random.default_rng(7)
    rates = []
    for n in (1, 5, 25, 125):
        errs = 0
        for _ in range(100):
            s = Sensor(grid10, APS, p1=0.8, rng=rng)
            for _ in range(n):
                s.sense()
            errs += s.errors()
        rates.append(errs / (100 * 8))
    assert rates[0] > rates[-1] and rates[-1] < 0.01
    assert rates[0] == pytest.approx(0.2, abs=0.05)  # one observation: wrong w.p. 1 - p1


def test_unlabelled_regions_never_mislabelled(grid10):
    s = Sensor(grid10, APS, p1=0.55, rng=np.random.default_rng(0))
    assert len(s.regions) == 8  # A, B, T and five C cells
    for _ in range(50):
        s.sense()
        est = s.estimated_letters()
        unl = np.ones(grid10.num_states, bool)
        unl[s.regions] = False
        assert not est[unl].any()
        assert (est[s.regions] != 0).all()  # a labelled region always reports something
        # one proposition per report (Assumption 2.3)
        assert all(bin(int(x)).count("1") == 1 for x in est[s.regions])


def test_wrong_reports_are_uniform_over_the_other_propositions(grid10):
    s = Sensor(grid10, APS, p1=0.6, rng=np.random.default_rng(3))
    for _ in range(6000):
        s.sense()
    a_region = int(np.flatnonzero(grid10.labels["A"])[0])
    row = s.counts[list(s.regions).index(a_region)]
    let = dict(zip(s.alphabet.tolist(), row.tolist()))
    assert let[1] / 6000 == pytest.approx(0.6, abs=0.03)  # A is bit 0
    for other in (2, 4, 8):
        assert let[other] / 6000 == pytest.approx(0.4 / 3, abs=0.03)


def test_radius_sensing_only_sees_nearby_regions(grid10):
    s = Sensor(grid10, APS, p1=1.0, rng=np.random.default_rng(0), radius=1)
    start = int(grid10.initial[0])  # (4, 1): only B = (5, 2) is within distance 1
    s.sense(start)
    est = s.estimated_labels()
    assert est["B"].sum() == 1 and est["A"].sum() == 0 and est["C"].sum() == 0
    assert s.observations == 1


def test_single_proposition_sensor_is_exact(grid10):
    s = Sensor(grid10, ("T",), p1=0.6, rng=np.random.default_rng(0))
    for _ in range(20):
        s.sense()
    assert s.errors() == 0 and s.counts.sum() == 20
