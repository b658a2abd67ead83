"""A behaviour module's picture of its insides (a CoDi module's CA-space), as an image.

The module's plugin owns the picture and its colours: a module that implements
:class:`cambrain.core.interfaces.HasCellImage` gives ``cell_type_image()``, an RGB (or RGBA)
uint8 array; this plugin only logs it. Modules without it (the programmed ones) log nothing.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from cambrain.core.interfaces import HasCellImage
from cambrain.core.run import GuardedModule


def cell_image(module: Any) -> np.ndarray | None:
    """An RGB uint8 image of the module's insides, or None if it has none to show."""
    inner = module.inner if isinstance(module, GuardedModule) else module
    if not isinstance(inner, HasCellImage):
        return None
    raw = np.asarray(inner.cell_type_image())
    if raw.ndim == 3 and raw.shape[-1] in (3, 4):
        return raw.astype(np.uint8, copy=False)
    raise ValueError(f"cell_type_image() gave an array of shape {raw.shape}; "
                     "expected [H, W, 3] RGB colours (the module's plugin chooses them)")
