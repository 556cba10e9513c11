"""Small kinematic helpers shared by the scripts and the animator (NumPy only, cheap to import)."""

from __future__ import annotations

import numpy as np


def minimum_jerk(s: np.ndarray | float) -> np.ndarray:
    """Minimum-jerk easing 10 s^3 - 15 s^4 + 6 s^5 of a phase s in [0, 1] (clipped).

    The position profile of a human point-to-point reach (Flash & Hogan, 1985): zero velocity
    and acceleration at both ends, a bell-shaped speed in between.
    """
    s = np.clip(np.asarray(s, dtype=float), 0.0, 1.0)
    return s**3 * (10 - 15 * s + 6 * s**2)


def euler_matrix(euler: np.ndarray) -> np.ndarray:
    """(..., 3, 3) rotations R = Rz(yaw) Ry(pitch) Rx(roll) of (..., 3) angles (yaw, pitch, roll) [rad]."""
    euler = np.asarray(euler, dtype=float)
    cy, sy = np.cos(euler[..., 0]), np.sin(euler[..., 0])
    cp, sp = np.cos(euler[..., 1]), np.sin(euler[..., 1])
    cr, sr = np.cos(euler[..., 2]), np.sin(euler[..., 2])
    return np.stack(
        [
            np.stack([cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr], axis=-1),
            np.stack([sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr], axis=-1),
            np.stack([-sp, cp * sr, cp * cr], axis=-1),
        ],
        axis=-2,
    )


def axis_angle(rotation: np.ndarray) -> tuple[np.ndarray, float]:
    """Unit axis (3,) and angle [rad] in [0, pi] of a (3, 3) rotation matrix."""
    rotation = np.asarray(rotation, dtype=float)
    angle = float(np.arccos(np.clip((np.trace(rotation) - 1) / 2, -1.0, 1.0)))
    skew = np.array(
        [rotation[2, 1] - rotation[1, 2], rotation[0, 2] - rotation[2, 0], rotation[1, 0] - rotation[0, 1]]
    )
    if np.linalg.norm(skew) > 1e-9:
        return skew / np.linalg.norm(skew), angle
    if angle < 1e-6:
        return np.array([1.0, 0.0, 0.0]), 0.0
    # A half turn: the axis is the eigenvector of eigenvalue 1, from the symmetric part.
    values, vectors = np.linalg.eigh((rotation + rotation.T) / 2)
    return vectors[:, int(np.argmax(values))], angle
