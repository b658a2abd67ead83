"""Gymnasium spaces from an observation layout (that is, from the backend's spec)."""

from __future__ import annotations

import numpy as np
from gymnasium import spaces

from cambrain.core.observation import ObservationLayout


def observation_space(layout: ObservationLayout) -> spaces.Dict:
    """A Dict of one Box per reading (its declared shape, range and dtype) and ``battery``."""
    return spaces.Dict({f.name: spaces.Box(f.low, f.high, f.shape, f.dtype)
                        for f in layout.fields})


def action_space(layout: ObservationLayout) -> spaces.Box:
    """Box(2): left and right wheel speeds, symmetric, in the layout's units."""
    high = layout.action_high
    return spaces.Box(-high, high, (2,), np.float32)
