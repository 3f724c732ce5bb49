"""Rendering of the object-pusher arena to an RGB array with Pillow (no display needed)."""

from __future__ import annotations

import numpy as np
from PIL import Image, ImageDraw

BACKGROUND = (245, 245, 240)
WALL = (60, 60, 60)
OBJECT = (110, 110, 200)
OBJECT_OF_INTEREST = (40, 170, 60)
PUSHER = (30, 30, 30)
GOAL = (220, 40, 40)


def render_frame(
    objects: np.ndarray,
    pusher: np.ndarray,
    goal: np.ndarray,
    object_radius: float,
    pusher_radius: float,
    delta: float,
    object_of_interest: int = 0,
    size: int = 256,
) -> np.ndarray:
    """Draw one top-down frame of the arena :math:`[-1, 1]^2`.

    The object of interest is green, the other objects blue, the pusher black, and the goal a
    red square whose half-side is ``delta`` (the rewarded region's radius), as in the paper's
    figure.

    :return: ``uint8`` array of shape ``(size, size, 3)``.
    """
    image = Image.new("RGB", (size, size), BACKGROUND)
    draw = ImageDraw.Draw(image)
    scale = (size - 1) / 2.0

    def px(x: float, y: float) -> tuple[float, float]:
        return ((x + 1.0) * scale, (1.0 - y) * scale)  # y up

    draw.rectangle([0, 0, size - 1, size - 1], outline=WALL, width=max(1, size // 128))
    gx, gy = px(float(goal[0]), float(goal[1]))
    half = delta * scale
    draw.rectangle([gx - half, gy - half, gx + half, gy + half], fill=GOAL)
    for k, (x, y) in enumerate(np.asarray(objects, dtype=np.float64)):
        cx, cy = px(float(x), float(y))
        r = object_radius * scale
        color = OBJECT_OF_INTEREST if k == object_of_interest else OBJECT
        draw.ellipse([cx - r, cy - r, cx + r, cy + r], fill=color)
    cx, cy = px(float(pusher[0]), float(pusher[1]))
    r = pusher_radius * scale
    draw.ellipse([cx - r, cy - r, cx + r, cy + r], fill=PUSHER)
    return np.asarray(image, dtype=np.uint8)
