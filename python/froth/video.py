"""``froth video RUN_DIR``: an MP4 of a run's rendered frames (imageio-ffmpeg's own ffmpeg).

Takes the PNGs of one layer written by ``froth render`` (the composite by default), in frame
order, at the scene's frame rate, and encodes them as H.264 (yuv420p, which every player
reads). Layers with transparency are laid over a dark grey. The file is written to a
temporary name and renamed.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from froth.frames import RunDirError, run_scene

BACKGROUND = np.array([24, 24, 28], dtype=np.float32)


def video(run_dir, layer: str = "composite", camera: str | None = None, out=None, fps: float | None = None,
          render_dir_: str | os.PathLike | None = None) -> tuple[Path, int]:
    """Encodes the rendered frames of `layer` (from RUN_DIR/render, RUN_DIR/render-CAMERA, or
    `render_dir_`, a directory given to `froth render --out`); returns the file and its frame
    count."""
    import imageio_ffmpeg
    from PIL import Image

    from froth.render import LAYERS, render_dir

    run_dir = Path(run_dir)
    if not run_dir.is_dir():
        raise RunDirError(f"{run_dir}: no such run directory")
    if layer not in LAYERS:
        raise RunDirError(f"--layer '{layer}': allowed: {', '.join(LAYERS)}")
    src = (Path(render_dir_) if render_dir_ else render_dir(run_dir, camera)) / layer
    frames = sorted(src.glob("[0-9]*.png"))
    if not frames:
        raise RunDirError(f"{src}: no rendered frames; run `froth render {run_dir}` first")
    rate = fps if fps is not None else run_scene(run_dir).fps
    if not (rate > 0 and np.isfinite(rate)):
        raise RunDirError(f"frame rate {rate}: must be a positive number of frames per second")
    size = Image.open(frames[0]).size
    # yuv420p needs even sizes: an odd image gets one more row or column of background.
    even = (size[0] + size[0] % 2, size[1] + size[1] % 2)
    out = Path(out) if out else run_dir / (f"{layer}-{camera}.mp4" if camera else f"{layer}.mp4")
    tmp = out.with_name(f".{out.stem}.partial.mp4")
    writer = imageio_ffmpeg.write_frames(str(tmp), even, fps=rate, codec="libx264", pix_fmt_out="yuv420p",
                                         quality=8, macro_block_size=1, ffmpeg_log_level="error")
    writer.send(None)
    try:
        for p in frames:
            im = Image.open(p).convert("RGBA")
            if im.size != size:
                raise RunDirError(f"{p}: {im.size[0]}x{im.size[1]} pixels, the first frame has {size[0]}x{size[1]}; render the run again with --force")
            a = np.asarray(im, dtype=np.float32)
            alpha = a[..., 3:4] / 255.0
            rgb = np.empty((even[1], even[0], 3), dtype=np.float32)
            rgb[...] = BACKGROUND
            rgb[: size[1], : size[0]] = a[..., :3] * alpha + BACKGROUND * (1.0 - alpha)
            writer.send(np.ascontiguousarray(rgb.round().astype(np.uint8)))
    except BaseException:
        writer.close()
        tmp.unlink(missing_ok=True)
        raise
    writer.close()
    os.replace(tmp, out)
    return out, len(frames)
