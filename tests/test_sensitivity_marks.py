"""Sensitivity agreement, entry by entry (issue 12: "agree within 125.54 %" while seat-off vs thigh length was -0.199
by the NLP and +1.832 by re-solves). Pure functions: no solve."""

from __future__ import annotations

import pytest

from solver.sensitivity import AGREE_WITHIN, agreement, mark


def test_opposite_signs_are_marked_with_the_reason():
    m = mark(1.832, -0.199, "seat_off_s")
    assert m["agree"] is False and m["reason"].startswith("opposite signs: seat-off is where the seat force crosses")
    peak = mark(0.3, -0.31, "peak_torque_Nm:knee")
    assert peak["agree"] is False and "local maximum" in peak["reason"]


@pytest.mark.parametrize(
    ("fd", "nlp", "agree"),
    [(0.50, 0.49, True), (0.5, 0.3, False), (0.001, -0.004, True), (None, 0.4, False), (0.4, float("nan"), False)],
)
def test_each_entry_is_judged(fd, nlp, agree):
    assert mark(fd, nlp, "peak_grf_N")["agree"] is agree


def test_the_summary_counts_only_agreeing_rows_as_agreement():
    fd = {"length:thigh": {"seat_off_s": 1.832, "peak_grf_N": 0.50}, "mass:shank": {"seat_off_s": 0.1, "peak_grf_N": 0.2}}
    nlp = {"length:thigh": {"seat_off_s": -0.199, "peak_grf_N": 0.52}, "mass:shank": {"seat_off_s": 0.1, "peak_grf_N": 0.2}}
    ag = agreement(fd, nlp)
    assert (ag["entries"], ag["agreeing"], ag["disagreeing"]) == (4, 3, 1)
    assert ag["max_relative_difference_agreeing"] == pytest.approx(0.02 / 0.52)
    assert ag["max_relative_difference_agreeing"] <= AGREE_WITHIN
    assert ag["marks"]["length:thigh"]["seat_off_s"]["agree"] is False


def test_the_page_text_never_sums_a_disagreement_up_as_agreement():
    from app.api.routes.sensitivity import agreement_text

    fd = {"length:thigh": {"seat_off_s": 1.832}, "mass:shank": {"seat_off_s": 0.1}}
    nlp = {"length:thigh": {"seat_off_s": -0.199}, "mass:shank": {"seat_off_s": 0.1}}
    text = agreement_text({"agreement": agreement(fd, nlp)})
    assert text == ("The two methods agree within 0.0 % on 1 of 2 entries; 1 disagree and are marked ⚠ "
                    "(the reason is beside each).")
    assert "not compared" in agreement_text({})
