"""Left/right identity: labels as evidence, continuity over time as the deciding factor."""

import numpy as np

from chain_of_modality.hands.identity import HandDetection, SideAssigner

LEFT, RIGHT = 0, 1


def hand(x, y, right_probability, size=80.0):
    return HandDetection(palm=np.array([x, y]), size=size, right_probability=right_probability)


def test_labels_decide_without_history():
    assigner = SideAssigner(fps=30)
    assert assigner.assign(0, [hand(100, 200, 0.9), hand(500, 200, 0.2)]) == [RIGHT, LEFT]


def test_two_hands_with_one_label_get_distinct_sides():
    # Both say "right"; the one that says it less firmly becomes the left hand.
    assert SideAssigner(fps=30).assign(0, [hand(100, 200, 0.97), hand(500, 200, 0.99)]) == [LEFT, RIGHT]
    assert SideAssigner(fps=30).assign(0, [hand(500, 200, 0.99), hand(100, 200, 0.97)]) == [RIGHT, LEFT]


def test_sides_survive_label_flips_and_duplicate_labels():
    assigner = SideAssigner(fps=30)
    rng = np.random.default_rng(7)
    left_x, right_x = 150.0, 450.0
    for frame in range(60):
        left_x += 2.0
        right_x -= 2.0  # the hands approach each other but never meet (300 px -> 60 px apart)
        label_left, label_right = 0.05, 0.95
        if frame % 7 == 3:
            label_left, label_right = label_right, label_left  # the classifier swaps them
        elif frame % 7 == 5:
            label_left = 0.9  # both called right
        detections = [hand(right_x, 300, label_right), hand(left_x, 300, label_left)]
        order = rng.permutation(2)  # MediaPipe's output order carries no meaning either
        sides = assigner.assign(frame, [detections[i] for i in order])
        assert [sides[list(order).index(i)] for i in range(2)] == [RIGHT, LEFT], f"frame {frame}"


def test_single_hand_keeps_its_side_through_a_flipped_label():
    assigner = SideAssigner(fps=30)
    assert assigner.assign(0, [hand(300, 300, 0.1)]) == [LEFT]
    assert assigner.assign(1, [hand(304, 301, 0.99)]) == [LEFT]


def test_far_new_hand_takes_the_free_side_and_memory_expires():
    assigner = SideAssigner(fps=30, memory_s=0.5)
    assert assigner.assign(0, [hand(100, 300, 0.9)]) == [RIGHT]
    # A hand appearing 5 hand sizes away is a new hand, whatever its label says.
    assert assigner.assign(1, [hand(500, 300, 0.9)]) == [LEFT]
    # After the memory has expired, a lone hand is placed by its label again.
    assert assigner.assign(40, [hand(100, 300, 0.05)]) == [LEFT]


def test_extra_detections_keep_the_two_most_consistent_with_the_tracks():
    assigner = SideAssigner(fps=30)
    for frame in range(10):
        assert assigner.assign(frame, [hand(150 + frame, 300, 0.1), hand(450 - frame, 300, 0.9)]) == [
            LEFT,
            RIGHT,
        ]
    assert assigner.crowded_frames == 0
    # A confident stranger far from both hands, listed first: dropped, the hands keep their sides.
    stranger = hand(300, 40, 0.99)
    assert assigner.assign(10, [stranger, hand(441, 300, 0.9), hand(160, 300, 0.1)]) == [None, RIGHT, LEFT]
    # The right hand found twice (its copy a hand size off) beside the left: one copy is kept.
    sides = assigner.assign(11, [hand(440, 300, 0.9), hand(161, 300, 0.1), hand(520, 300, 0.9)])
    assert sides == [RIGHT, LEFT, None]
    assert assigner.crowded_frames == 2


def test_a_third_hand_gets_no_side_and_the_two_that_fit_are_kept():
    # MediaPipe's video mode can report a hand twice (tracked, and found again by its palm detector).
    assigner = SideAssigner(fps=30)
    assert assigner.assign(0, [hand(100, 300, 0.1), hand(500, 300, 0.9)]) == [LEFT, RIGHT]
    sides = assigner.assign(1, [hand(503, 300, 0.9), hand(300, 100, 0.5), hand(102, 301, 0.1)])
    assert sides == [RIGHT, None, LEFT]
    # The dropped one left no trace: the next frame's hands still fit the sides they had.
    assert assigner.assign(2, [hand(104, 302, 0.5), hand(505, 300, 0.5)]) == [LEFT, RIGHT]
