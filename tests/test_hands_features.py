"""Hand-motion features on synthetic tracks with known rotation, aperture and speed."""

import numpy as np
import pytest

from chain_of_modality.errors import SignalError
from chain_of_modality.hands.features import aperture_changes, both_hands_motion, hand_motion
from chain_of_modality.hands.tracks import HandTracks

FPS = 30.0


def tracks_from(thumb, middle, hand_size=None, fps=FPS):
    """Tracks whose right hand has the given (n, 2) tips [px]; the left hand is never seen."""
    n = len(thumb)
    points = np.full((n, 2, 2, 2), np.nan)
    points[:, 1, 0], points[:, 1, 1] = thumb, middle
    confidence = np.full((n, 2), np.nan)
    confidence[np.isfinite(points[:, 1, 0, 0]), 1] = 0.9
    sizes = None
    if hand_size is not None:
        sizes = np.full((n, 2), np.nan)
        sizes[:, 1] = hand_size
    return HandTracks(
        fps=fps,
        width=640,
        height=480,
        source="synthetic",
        times=np.arange(n) / fps,
        points=points,
        confidence=confidence,
        interpolated=np.zeros((n, 2), dtype=bool),
        hand_size=sizes,
    )


def rotating_grip(degrees_per_s, seconds=2.0, start_deg=170.0, radius=60.0):
    """Middle tip circling the thumb; angles as seen on screen (y down, so up is -y)."""
    t = np.arange(int(seconds * FPS) + 1) / FPS
    angle = np.radians(start_deg + degrees_per_s * t)
    thumb = np.stack([320 + 2.0 * t, np.full_like(t, 240.0)], axis=1)
    middle = thumb + radius * np.stack([np.cos(angle), -np.sin(angle)], axis=1)
    return thumb, middle


@pytest.mark.parametrize("rate", [90.0, -90.0])
def test_rotation_sign_and_magnitude(rate):
    # 2 s at 90 deg/s is a half turn, starting at 170 deg so the raw angle wraps past 180.
    motion = hand_motion(tracks_from(*rotating_grip(rate)), "right")
    assert motion.rotation_between(0.0, 2.0) == pytest.approx(np.sign(rate) * 180.0, abs=1.0)
    # The smoother fits lines locally, so even the first and last frames are unbiased.
    np.testing.assert_allclose(motion.rotation_rate_deg_s, rate, atol=1.0)
    np.testing.assert_allclose(motion.aperture_px, 60.0, atol=0.5)
    assert np.all(np.abs(np.diff(motion.angle_deg)) < 10)  # unwrapped: no 360-degree jumps


def test_counterclockwise_on_screen_is_positive():
    # Middle tip straight right of the thumb, then straight above it (smaller y): a quarter turn CCW.
    thumb = np.tile([300.0, 300.0], (31, 1))
    angle = np.radians(np.linspace(0, 90, 31))
    middle = thumb + 50 * np.stack([np.cos(angle), -np.sin(angle)], axis=1)
    motion = hand_motion(tracks_from(thumb, middle), "right", smoothing_s=0)
    assert motion.angle_deg[0] == pytest.approx(0.0, abs=1e-9)
    assert motion.angle_deg[-1] == pytest.approx(90.0, abs=1e-9)
    assert middle[-1, 1] < thumb[-1, 1]  # the end point is higher on screen


def test_gaps_stay_nan_and_do_not_break_rotation():
    thumb, middle = rotating_grip(90.0)
    thumb[25:31] = middle[25:31] = np.nan
    motion = hand_motion(tracks_from(thumb, middle), "right")
    for feature in (motion.aperture_px, motion.angle_deg, motion.rotation_rate_deg_s, motion.speed_px_s):
        assert np.isnan(feature[25:31]).all()
        assert np.isfinite(np.delete(feature, np.arange(25, 31))).all()
    assert motion.rotation_between(0.0, 2.0) == pytest.approx(180.0, abs=1.0)
    assert np.isnan(motion.rotation_between(25 / FPS, 30 / FPS))  # nothing seen in that span


def test_speed_of_grip_centre():
    t = np.arange(60) / FPS
    thumb = np.stack([100 + 30 * t, 200 + 40 * t], axis=1)  # 50 px/s diagonally
    motion = hand_motion(tracks_from(thumb, thumb + [0.0, -50.0]), "right")
    np.testing.assert_allclose(motion.speed_px_s, 50.0, rtol=1e-6)
    assert np.isnan(both_hands_motion(tracks_from(thumb, thumb + 1))["left"].speed_px_s).all()


def aperture_profile():
    """Open (100 px), close to 20 px over 1.0-1.5 s, hold, reopen over 3.0-3.5 s, on a 100 px hand."""
    t = np.arange(int(4.5 * FPS)) / FPS
    aperture = np.interp(t, [0, 1.0, 1.5, 3.0, 3.5, 4.5], [100, 100, 20, 20, 100, 100])
    rng = np.random.default_rng(3)
    thumb = np.stack([300 + 0 * t, 300 + 0 * t], axis=1) + rng.normal(0, 1.0, (len(t), 2))
    middle = thumb + np.stack([np.zeros_like(t), -aperture], axis=1)
    return t, thumb, middle


def test_aperture_closing_and_opening_detected():
    t, thumb, middle = aperture_profile()
    motion = hand_motion(tracks_from(thumb, middle, hand_size=100.0), "right")
    np.testing.assert_allclose(motion.aperture_ratio, motion.aperture_px / 100.0)
    changes = aperture_changes(motion)
    assert [c.kind for c in changes] == ["close", "open"]
    close, reopen = changes
    # Ramps 1.0-1.5 s and 3.0-3.5 s; their 10 %-90 % parts are 1.05-1.45 s and 3.05-3.45 s.
    assert close.start == pytest.approx(1.05, abs=0.05) and close.end == pytest.approx(1.45, abs=0.05)
    assert reopen.start == pytest.approx(3.05, abs=0.05) and reopen.end == pytest.approx(3.45, abs=0.05)
    assert close.aperture_before_px == pytest.approx(100, abs=5)
    assert close.aperture_after_px == pytest.approx(20, abs=5)


def test_jitter_alone_is_no_aperture_change():
    t, thumb, _ = aperture_profile()
    rng = np.random.default_rng(5)
    middle = thumb + [0.0, -80.0] + rng.normal(0, 3.0, thumb.shape)
    assert aperture_changes(hand_motion(tracks_from(thumb, middle), "right")) == []
    with pytest.raises(SignalError, match=r"min_relative_change must lie in \(0, 1\)"):
        aperture_changes(hand_motion(tracks_from(thumb, middle), "right"), min_relative_change=1.5)
