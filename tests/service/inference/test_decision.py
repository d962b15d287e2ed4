"""``service.inference.decision``: the arg max where the classifier is sure, the node closest to
all it hesitates between where it is not; the graph's own distances, symmetric."""
import numpy as np
import pytest

from service.inference.decision import choose, distance_matrix, softmax
from service.inference.model import Prediction

# four nodes on a line at 0, 1, 2, 10: node 1 is central, node 3 an outlier
POSITIONS = np.array([0.0, 1.0, 2.0, 10.0])
D = np.abs(POSITIONS[:, None] - POSITIONS[None, :])


def test_without_distances_it_is_the_arg_max():
    logits = np.random.default_rng(0).normal(size=(20, 4))
    np.testing.assert_array_equal(choose(logits), logits.argmax(axis=1))
    np.testing.assert_array_equal(choose(logits, 2.0, None), logits.argmax(axis=1))


def test_a_sure_classifier_keeps_its_node_a_hesitant_one_gets_the_node_close_to_all():
    sure = np.log(np.array([0.01, 0.01, 0.01, 0.97]))
    assert choose(sure, 1.0, D) == 3  # the outlier itself, when it is the answer
    # 0.4 on the outlier, 0.6 spread over the other three: the arg max says outlier, the expected
    # distance says node 2 (risk of 3: 0.6 * (10 + 9 + 8) / 3 = 5.4; of 2: 0.2 * 3 + 0.4 * 8 = 3.8)
    torn = np.log(np.array([0.2, 0.2, 0.2, 0.4]))
    assert np.argmax(torn) == 3 and choose(torn, 1.0, D) == 2
    risk = softmax(torn) @ D
    assert risk.argmin() == 2 and risk[2] < risk[3]
    # a flat belief: the graph's most central node (least summed distance)
    assert choose(np.zeros(4), 1.0, D) == int(np.argmin(D.sum(axis=0)))
    # a higher temperature spreads the belief, so it moves away from the arg max sooner
    leaning = np.array([0.0, 0.0, 0.0, 1.5])
    assert choose(leaning, 0.5, D) == 3 and choose(leaning, 5.0, D) != 3


def test_rows_are_chosen_one_by_one():
    logits = np.log(np.array([[0.01, 0.01, 0.01, 0.97], [0.2, 0.2, 0.2, 0.4]]))
    np.testing.assert_array_equal(choose(logits, 1.0, D), [3, 2])


def test_the_prediction_answers_with_the_rule_and_keeps_the_arg_max():
    torn = np.log(np.array([0.2, 0.2, 0.2, 0.4], np.float32))
    kappa = np.zeros(100, np.float32)
    plain, deciding = Prediction(torn, kappa), Prediction(torn, kappa, distances=D)
    assert plain.node == plain.argmax == 3 and plain.decision == "argmax"
    assert deciding.node == 2 and deciding.argmax == 3 and deciding.decision == "expected_distance"
    assert deciding.confidence == pytest.approx(0.2) and deciding.probability(3) == pytest.approx(0.4)


class _Graph:
    def __init__(self, initial):
        self.pairwise_error = np.array([[0.0, 1.0], [3.0, 0.0]], np.float32)
        self.pairwise_error_initial = initial


def test_the_distances_are_the_graph_s_before_the_fit_both_ways():
    d = distance_matrix(_Graph(np.array([[0.5, 2.0], [4.0, 0.5]], np.float32)))
    np.testing.assert_allclose(d, [[0.0, 3.0], [3.0, 0.0]])
    np.testing.assert_allclose(distance_matrix(_Graph(None)), [[0.0, 2.0], [2.0, 0.0]])  # an older graph


def test_candidates_keep_the_choice_among_the_most_probable_nodes():
    # belief mostly on the two ends: over all nodes a middle node wins, among the top 2 an end
    ends = np.log(np.array([0.45, 0.05, 0.05, 0.45]))
    assert choose(ends, 1.0, D) in (1, 2)
    assert choose(ends, 1.0, D, candidates=2) in (0, 3)
    assert choose(ends, 1.0, D, candidates=1) == np.argmax(ends)  # one candidate: the arg max
    torn = np.log(np.array([0.2, 0.2, 0.2, 0.4]))
    assert choose(torn, 1.0, D, candidates=4) == choose(torn, 1.0, D) == 2
    logits = np.random.default_rng(1).normal(size=(50, 4)) * 3
    for k in (1, 2, 3):
        picked = choose(logits, 1.0, D, candidates=k)
        top = np.argsort(-logits, axis=1)[:, :k]
        assert all(picked[i] in top[i] for i in range(len(logits)))
    assert Prediction(ends.astype(np.float32), np.zeros(100, np.float32), distances=D, candidates=2).node in (0, 3)


def test_an_index_weight_moves_the_choice_back_towards_the_arg_max():
    torn = np.log(np.array([0.2, 0.2, 0.2, 0.4]))  # arg max 3, expected distance 2 (above)
    assert choose(torn, 1.0, D, index_weight=0.0) == choose(torn, 1.0, D) == 2
    # risk(c) = sum_k p_k D[k, c] + w (1 - p_c): 3.8 + 0.8 w for node 2, 5.4 + 0.6 w for node 3
    assert choose(torn, 1.0, D, index_weight=7.9) == 2 and choose(torn, 1.0, D, index_weight=8.1) == 3
    logits = np.random.default_rng(2).normal(size=(200, 4)) * 2
    np.testing.assert_array_equal(choose(logits, 1.0, D, index_weight=1e6), logits.argmax(axis=1))
    risk = softmax(logits) @ D + 0.5 * (1 - softmax(logits))
    np.testing.assert_array_equal(choose(logits, 1.0, D, index_weight=0.5), risk.argmin(axis=1))
    kappa = np.zeros(100, np.float32)
    assert Prediction(torn.astype(np.float32), kappa, distances=D, index_weight=8.1).node == 3
    assert Prediction(torn.astype(np.float32), kappa, index_weight=8.1).node == 3  # the arg max needs no weight
    with pytest.raises(ValueError, match="index_weight"):
        choose(torn, 1.0, D, index_weight=-1.0)
    with pytest.raises(ValueError, match="index_weight"):
        choose(torn, 1.0, D, index_weight=float("nan"))
