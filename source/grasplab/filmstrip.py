"""A row of labelled frames: the phases of a grasp side by side."""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:  # matplotlib loads only when a filmstrip is drawn: graded runs never pay for it
    from matplotlib.figure import Figure

PHASES = ("pre-grasp", "grasp", "closed", "lifted")


def filmstrip(frames: Mapping[str, np.ndarray], *, title: str | None = None, panel_width: float = 3.2) -> Figure:
    """A matplotlib figure with one panel per frame, in the mapping's order, labelled by key.

    Args:
        frames: label -> RGB image (H, W, 3).
        title: optional figure title.
        panel_width: inches per panel.
    """
    if not frames:
        raise ValueError("filmstrip needs at least one frame; pass e.g. {'pre-grasp': image}")
    from matplotlib.figure import Figure
    fig = Figure(figsize=(panel_width * len(frames), panel_width * 0.8), layout="constrained")
    axes = fig.subplots(1, len(frames), squeeze=False)[0]
    for ax, (label, image) in zip(axes, frames.items(), strict=True):
        ax.imshow(image)
        ax.set_title(label)
        ax.set_axis_off()
    if title:
        fig.suptitle(title)
    return fig
