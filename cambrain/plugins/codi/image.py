"""Pictures of a grown CA-space by cell type (the paper's Figure 4).

Colours follow the CoDi convention: blank black, neuron white, axon red, dendrite green;
input cells yellow and output neurons cyan. Image rows run from north (max y) at the top to
south at the bottom, columns from west to east. A 3-D space is shown as one z slice or, by
default, a projection that keeps the most salient type along z
(output > input > neuron > axon > dendrite > blank).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .growth import Grown

OUTPUT = 5  # display-only code for the output neurons
COLOURS = np.array([
    (0, 0, 0),        # blank
    (255, 255, 255),  # neuron
    (220, 40, 30),    # axon
    (40, 190, 60),    # dendrite
    (255, 210, 0),    # input
    (0, 200, 230),    # output neuron
], dtype=np.uint8)
_SALIENCE = np.array([0, 3, 2, 1, 4, 5])  # by type code
_BY_SALIENCE = np.argsort(_SALIENCE)


def cell_type_image(grown: Grown, index: int = 0, z: int | None = None) -> np.ndarray:
    """``uint8 [Y, X, 3]`` RGB picture of individual ``index`` (no matplotlib needed)."""
    if not 0 <= index < grown.population:
        raise ValueError(f"index {index} is not an individual of a population of "
                         f"{grown.population}")
    if z is not None and (grown.ndim != 3 or not 0 <= z < grown.space[2]):
        raise ValueError(f"z {z} is not a slice of the CA-space {grown.space}")
    types = grown.cell_type[index].astype(np.intp)
    if grown.io is not None:
        types[grown.io.index(grown.io.outputs)] = OUTPUT
    if types.ndim == 3:
        types = _BY_SALIENCE[_SALIENCE[types].max(axis=2)] if z is None else types[:, :, z]
    return COLOURS[types.T[::-1]]


def save_png(path: str | Path, grown: Grown, index: int = 0, z: int | None = None,
             scale: int = 8) -> Path:
    """Write the picture as a PNG, each cell ``scale`` pixels wide (uses matplotlib)."""
    import matplotlib.image as mpimg

    img = cell_type_image(grown, index, z)
    img = np.repeat(np.repeat(img, scale, axis=0), scale, axis=1)
    mpimg.imsave(Path(path), img)
    return Path(path)

