"""surgsync.clip.order: the frame order checks the toolbox runs when it opens a clip."""
from surgsync.clip.order import index_gap_problem, stamp_order_problem


def test_contiguous_indices_and_increasing_stamps_are_no_problem():
    assert index_gap_problem([0, 1, 2]) == [] and index_gap_problem([]) == []
    assert stamp_order_problem([0, 1, 2], [10, 20, 30]) == []


def test_an_index_gap_names_the_missing_frames():
    assert index_gap_problem([0, 1, 4]) == ["frame indices are not contiguous from 0 (3 frames, missing [2, 3])"]
    assert index_gap_problem([1, 2]) == ["frame indices are not contiguous from 0 (2 frames, missing [0])"]


def test_a_repeated_or_earlier_left_stamp_names_the_first_frame():
    assert stamp_order_problem([0, 1, 2, 3], [10, 20, 20, 15]) == [
        "left image stamps go backwards or repeat at frame 2 (+0.000 ms after frame 1; 2 such frame(s))"]
