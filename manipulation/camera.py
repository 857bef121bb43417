"""Rendering the wrist camera's RGB-D observation, and saving it as PNG."""

from __future__ import annotations

from pathlib import Path

import numpy as np


def require_camera(station) -> None:
    """Refuse a station built without the wrist camera (nothing to render)."""
    if station.camera is None:
        raise ValueError("this station was built without a camera (StationOptions.camera=None)")


def render_rgbd(station, context) -> tuple[np.ndarray, np.ndarray]:
    """The camera's current RGB (H x W x 3, uint8) and depth (H x W, float32 m) images.

    Depth outside the camera's depth range is +inf (Drake's convention).
    """
    require_camera(station)
    sensor_context = station.camera.GetMyContextFromRoot(context)
    rgba = station.camera.color_image_output_port().Eval(sensor_context).data
    depth = station.camera.depth_image_32F_output_port().Eval(sensor_context).data
    return np.array(rgba[:, :, :3], dtype=np.uint8), np.array(depth[:, :, 0], dtype=np.float32)


def save_rgbd_png(rgb: np.ndarray, depth: np.ndarray, path: str | Path) -> Path:
    """Save RGB and a colour-mapped depth image side by side as one PNG."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig, axes = plt.subplots(1, 2, figsize=(6, 3.2), dpi=100)
    axes[0].imshow(rgb)
    axes[0].set_title("RGB")
    finite = np.where(np.isfinite(depth), depth, np.nan)
    im = axes[1].imshow(finite, cmap="viridis")
    axes[1].set_title("depth (m)")
    fig.colorbar(im, ax=axes[1], fraction=0.046)
    for ax in axes:
        ax.axis("off")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path
