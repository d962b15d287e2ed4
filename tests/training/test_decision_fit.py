"""``training.learn.decision.fit_index_weight``: of the weights tried, the one of least template
distance to the truth whose index accuracy stays at the floor."""
import numpy as np
import pytest

from service.inference.decision import choose
from training.learn.decision import INDEX_WEIGHTS, DecisionError, fit_index_weight

POSITIONS = np.array([0.0, 1.0, 2.0, 10.0])
D = np.abs(POSITIONS[:, None] - POSITIONS[None, :])


def _hesitant(n=400, seed=0):
    """Pictures of every node whose classifier leans to the truth but spreads over all."""
    rng = np.random.default_rng(seed)
    labels = rng.choice(4, n)
    logits = rng.normal(0, 1.0, (n, 4))
    logits[np.arange(n), labels] += 1.0
    return logits, labels


def test_the_fit_takes_the_least_distance_at_the_floor_and_reports_every_weight():
    logits, labels = _hesitant()
    argmax = float(np.mean(logits.argmax(1) == labels))
    weight, table = fit_index_weight(logits, labels, 1.0, D, None, floor=argmax)
    assert [row["index_weight"] for row in table] == list(INDEX_WEIGHTS)
    for row in table:  # the table is what the rule does at each weight
        chosen = choose(logits, 1.0, D, None, row["index_weight"])
        assert row["accuracy"] == pytest.approx(np.mean(chosen == labels))
        assert row["distance"] == pytest.approx(np.mean(D[labels, chosen]))
    passing = [row for row in table if row["accuracy"] >= argmax]
    assert passing and weight == min(passing, key=lambda row: row["distance"])["index_weight"]
    plain = table[0]  # w = 0: the distance alone, here less accurate than the arg max
    assert plain["index_weight"] == 0 and plain["accuracy"] < argmax and weight > 0
    chosen = choose(logits, 1.0, D, None, weight)  # nearer the truth than the arg max, as accurate
    assert np.mean(D[labels, chosen]) < np.mean(D[labels, logits.argmax(1)])
    # no floor: the least distance of all
    free, _ = fit_index_weight(logits, labels, 1.0, D, None, floor=0.0)
    assert free == min(table, key=lambda row: row["distance"])["index_weight"]
    # a floor no weight reaches is a named refusal
    with pytest.raises(DecisionError, match="keeps the index accuracy at 100.00 %"):
        fit_index_weight(logits, labels, 1.0, D, None, floor=1.0)
