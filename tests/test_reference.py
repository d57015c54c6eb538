from __future__ import annotations

import numpy as np
import pytest

from taskqp import Circle
from taskqp.errors import ConfigError


@pytest.mark.parametrize("timing", ["smooth", "constant"])
def test_circle_eq27_and_velocity_is_derivative(timing):
    c = Circle(center=(0.2, 0.3, 0.6), radius=0.1, period=3.0, timing=timing)
    x0, _ = c(0.0)
    assert np.allclose(x0, [0.3, 0.3, 0.6])
    assert np.allclose(c(3.0)[0], [0.3, 0.3, 0.6])
    assert np.allclose(c(1.5)[0], [0.1, 0.3, 0.6])  # half way: obstacle 3's centre
    for t in np.linspace(0.05, 2.95, 30):
        h = 1e-6
        fd = (c(t + h)[0] - c(t - h)[0]) / (2 * h)
        assert np.allclose(c(t)[1], fd, atol=1e-6)
    pts = c.sample(np.linspace(0, 3, 50))
    assert np.allclose(np.linalg.norm(pts[:, :2] - [0.2, 0.3], axis=1), 0.1)


def test_smooth_timing_starts_and_ends_at_rest():
    c = Circle(center=(0, 0, 0), radius=0.1, period=3.0)
    assert np.allclose(c(0.0)[1], 0.0) and np.allclose(c(3.0)[1], 0.0)


def test_constant_timing_enters_obstacle_3_zone_near_0_9_s():
    """With one turn in 3 s at constant speed, the flange is 0.12 m (2 R_s) from obstacle 3's
    centre, where S = 3, at about 0.9 s, as the paper reports."""
    c = Circle(center=(0.2, 0.3, 0.6), radius=0.1, period=3.0, timing="constant")
    ts = np.linspace(0, 1.5, 15001)
    d = np.linalg.norm(c.sample(ts) - [0.1, 0.3, 0.6], axis=1)
    t_enter = ts[np.argmax(d < 0.12)]
    assert 0.85 < t_enter < 0.92


def test_bad_circle():
    with pytest.raises(ConfigError, match="radius"):
        Circle(center=(0, 0, 0), radius=-1.0, period=1.0)
    with pytest.raises(ConfigError, match="timing"):
        Circle(center=(0, 0, 0), radius=1.0, period=1.0, timing="fast")
