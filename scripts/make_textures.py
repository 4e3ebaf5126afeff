"""Draw the mural world's wall textures into assets/textures/ (PNG, committed).

- ``bar``: the paper's mural (Fig. 4b): a white field with one black vertical bar,
  20% of the width, at the centre. 1024x512 (2:1, the 1-D wall).
- ``bars``: several black bars of different widths at irregular places, so that
  every view of the wall is different. 1024x512.
- ``natural``: a smooth, natural-looking grayscale pattern (band-limited noise of
  several scales, fixed seed), 1024x512.
- ``cross``: the 2-D analogue of ``bar``: a black vertical and a black horizontal
  bar, each 20% of the side, crossing at the centre. 512x512 (the 2-D wall).

Run ``python scripts/make_textures.py`` to redraw them; the output is deterministic.
"""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

OUT = Path(__file__).resolve().parents[1] / "assets" / "textures"
WIDE = (512, 1024)  # (height, width) of the 2:1 textures
SQUARE = (512, 512)


def bar(shape=WIDE, left=0.4, width=0.2) -> np.ndarray:
    """White field, one black vertical bar covering [left, left + width) of the width; float in [0, 1]."""
    image = np.ones(shape)
    columns = np.arange(shape[1]) / shape[1]
    image[:, (columns >= left) & (columns < left + width)] = 0.0
    return image


def bars(shape=WIDE) -> np.ndarray:
    """White field with seven black bars of widths 2% to 15% of the width, placed irregularly."""
    image = np.ones(shape)
    columns = np.arange(shape[1]) / shape[1]
    for left, width in [
        (0.04, 0.02),
        (0.13, 0.08),
        (0.31, 0.04),
        (0.45, 0.06),
        (0.60, 0.15),
        (0.83, 0.03),
        (0.91, 0.05),
    ]:
        image[:, (columns >= left) & (columns < left + width)] = 0.0
    return image


def natural(shape=WIDE, seed=4) -> np.ndarray:
    """Smooth band-limited noise: Gaussian-blurred white noise at four scales, 1/f-weighted, stretched to [0.05, 0.95]."""
    rng = np.random.default_rng(seed)
    image = np.zeros(shape)
    for sigma in (64, 32, 16, 8):
        noise = cv2.GaussianBlur(
            rng.standard_normal(shape), (0, 0), sigma, borderType=cv2.BORDER_REFLECT
        )
        image += sigma * noise / noise.std()
    low, high = np.percentile(image, [1, 99])
    return np.clip(0.05 + 0.9 * (image - low) / (high - low), 0.0, 1.0)


def cross(shape=SQUARE, width=0.2) -> np.ndarray:
    """White field with a black vertical and a black horizontal bar, each ``width`` of the side, crossing at the centre."""
    return np.minimum(
        bar(shape, 0.5 - width / 2, width), bar(shape[::-1], 0.5 - width / 2, width).T
    )


TEXTURES = {"bar": bar, "bars": bars, "natural": natural, "cross": cross}


def main() -> None:
    OUT.mkdir(parents=True, exist_ok=True)
    for name, draw in TEXTURES.items():
        gray = np.round(draw() * 255).astype(np.uint8)
        path = OUT / f"{name}.png"
        cv2.imwrite(str(path), cv2.merge([gray, gray, gray]))
        print(f"{path.relative_to(OUT.parents[1])}: {gray.shape[1]}x{gray.shape[0]}")


if __name__ == "__main__":
    main()
