"""IdentityVote: a stable answer over a stream of per-window answers."""

from __future__ import annotations

import pytest

from aim_mav.identify import UNKNOWN, Identification, IdentityVote


def _a(name: str, conf: float = 0.9) -> Identification:
    return Identification(name=name, confidence=conf, best_match=name, distance=1.0, distance_threshold=5.0, n_windows=1)


def test_unknown_until_enough_votes_then_majority() -> None:
    v = IdentityVote(window=5, min_votes=3)
    assert v.update(_a("dji_mini2")).name == UNKNOWN
    assert v.update(_a("dji_mini2")).name == UNKNOWN
    r = v.update(_a("dji_mini2", 0.7))
    assert (r.name, r.n_votes, r.share) == ("dji_mini2", 3, 1.0)
    assert r.confidence == pytest.approx((0.9 + 0.9 + 0.7) / 3)


def test_stray_windows_do_not_flip_the_answer() -> None:
    v = IdentityVote(window=5, min_votes=3)
    for _ in range(5):
        v.update(_a("dji_mini2"))
    assert v.update(_a("dji_spark")).name == "dji_mini2"
    assert v.update(_a("dji_spark")).name == "dji_mini2"      # 3 mini2 / 2 spark
    r = v.update(_a("dji_spark"))                            # 2 mini2 / 3 spark: a majority
    assert (r.name, r.share) == ("dji_spark", 0.6)


def test_no_majority_keeps_the_current_answer_while_it_has_votes() -> None:
    v = IdentityVote(window=4, min_votes=2)
    for n in ("a", "a", "a", "b"):
        v.update(_a(n))
    assert v.result().name == "a"
    r = v.update(_a("c"))            # window a, a, b, c: no majority, a keeps it
    assert r.name == "a" and r.share == 0.5
    v.update(_a("b"))                # a, b, c, b
    r = v.update(_a("c"))            # b, c, b, c: a has no votes left, nobody a majority
    assert r.name == UNKNOWN


def test_unknown_answers_vote_too() -> None:
    v = IdentityVote(window=3, min_votes=1)
    v.update(_a("dji_mini2"))
    v.update(_a(UNKNOWN))
    assert v.update(_a(UNKNOWN)).name == UNKNOWN
    v.reset()
    assert v.result().n_votes == 0


@pytest.mark.parametrize("kw, match", [(dict(window=0), "window"), (dict(min_share=1.0), "min_share"),
                                       (dict(window=3, min_votes=4), "min_votes")])
def test_bad_parameters(kw, match) -> None:
    with pytest.raises(ValueError, match=match):
        IdentityVote(**kw)

