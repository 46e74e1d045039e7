"""``froth video RUN_DIR``: an MP4 of a run's rendered frames (imageio-ffmpeg's own ffmpeg).

Takes the PNGs of one layer written by ``froth render`` (the composite by default), in frame
order, at the scene's frame rate, and encodes them as H.264 (yuv420p, which every player
reads). Layers with transparency are laid over a dark grey. The file is written to a
temporary name and renamed.
"""

from __future__ import annotations

import os
import subprocess
import tempfile
from fractions import Fraction
from pathlib import Path

import numpy as np

from froth.frames import RunDirError, run_scene

BACKGROUND = np.array([24, 24, 28], dtype=np.float32)
# H.264 at constant quality (CRF 10 of 0-51: visually lossless at these sizes).
CRF = 10
# Frame rates ffmpeg's rawvideo input and H.264 take [1/s].
MIN_FPS, MAX_FPS = 0.01, 1000.0


def _frame(p: Path):
    """The RGBA pixels of a rendered frame, or RunDirError naming it."""
    from PIL import Image

    try:
        with Image.open(p) as im:
            return im.convert("RGBA")
    except (OSError, ValueError, Image.DecompressionBombError) as e:
        raise RunDirError(f"{p}: not a PNG image that can be read ({e}); render it again with `froth render --force`") from None


def video(run_dir, layer: str = "composite", camera: str | None = None, out=None, fps: float | None = None,
          render_dir_: str | os.PathLike | None = None) -> tuple[Path, int]:
    """Encodes the rendered frames of `layer` (from RUN_DIR/render, RUN_DIR/render-CAMERA, or
    `render_dir_`, a directory given to `froth render --out`); returns the file and its frame
    count. The MP4 is written to a temporary name beside it and renamed once ffmpeg has
    finished it; when ffmpeg cannot write it (a full disk) the OSError says so and nothing is
    left behind."""
    import imageio_ffmpeg

    from froth.render import LAYERS, camera_name, render_dir

    run_dir = Path(run_dir)
    if not run_dir.is_dir():
        raise RunDirError(f"{run_dir}: no such run directory")
    if layer not in LAYERS:
        raise RunDirError(f"--layer '{layer}': allowed: {', '.join(LAYERS)}")
    src = (Path(render_dir_) if render_dir_ else render_dir(run_dir, camera)) / layer
    frames = sorted(p for p in src.glob("[0-9]*.png") if p.stem.isdigit()) if src.is_dir() else []
    if not frames:
        raise RunDirError(f"{src}: no rendered frames; run `froth render {run_dir}` first")
    rate = fps if fps is not None else run_scene(run_dir).fps
    if not (np.isfinite(rate) and MIN_FPS <= rate <= MAX_FPS):
        raise RunDirError(f"frame rate {rate}: allowed {MIN_FPS:g} to {MAX_FPS:g} frames per second")
    size = _frame(frames[0]).size
    # yuv420p needs even sizes: an odd image gets one more row or column of background.
    even = (size[0] + size[0] % 2, size[1] + size[1] % 2)
    out = Path(out) if out else run_dir / (f"{layer}-{camera_name(camera)}.mp4" if camera else f"{layer}.mp4")
    if not out.name or out.is_dir():
        raise RunDirError(f"--out {str(out)!r}: a directory; give the video file's path (e.g. {out / 'composite.mp4'})")
    if not out.parent.is_dir():
        raise OSError(f"cannot write {out}: no folder {out.parent}")
    tmp = out.with_name(f".{out.stem}.partial.mp4")
    try:
        ffmpeg = imageio_ffmpeg.get_ffmpeg_exe()
    except RuntimeError as e:
        raise OSError(f"cannot write {out}: no ffmpeg ({e})") from None
    cmd = [ffmpeg, "-y", "-v", "error", "-f", "rawvideo", "-vcodec", "rawvideo",
           "-s", f"{even[0]}x{even[1]}", "-pix_fmt", "rgb24", "-r", str(Fraction(rate).limit_denominator(100_000)),
           "-i", "-", "-an", "-vcodec", "libx264", "-pix_fmt", "yuv420p", "-crf", str(CRF), str(tmp)]
    with tempfile.TemporaryFile() as log:
        proc = subprocess.Popen(cmd, stdin=subprocess.PIPE, stdout=subprocess.DEVNULL, stderr=log)

        def failed() -> OSError:
            proc.kill()
            proc.wait()
            log.seek(0)
            why = " ".join(log.read().decode("utf-8", "replace").split())[-300:]
            return OSError(f"cannot write {out}: ffmpeg stopped ({why or f'exit status {proc.returncode}'})")

        try:
            for p in frames:
                im = _frame(p)
                if im.size != size:
                    raise RunDirError(f"{p}: {im.size[0]}x{im.size[1]} pixels, the first frame has {size[0]}x{size[1]}; render the run again with --force")
                a = np.asarray(im, dtype=np.float32)
                alpha = a[..., 3:4] / 255.0
                rgb = np.empty((even[1], even[0], 3), dtype=np.float32)
                rgb[...] = BACKGROUND
                rgb[: size[1], : size[0]] = a[..., :3] * alpha + BACKGROUND * (1.0 - alpha)
                try:
                    proc.stdin.write(np.ascontiguousarray(rgb.round().astype(np.uint8)).tobytes())
                except BrokenPipeError:
                    raise failed() from None
            try:
                proc.stdin.close()
            except BrokenPipeError:
                pass
            if proc.wait() != 0:
                raise failed()
            os.replace(tmp, out)
        except BaseException:
            if proc.poll() is None:
                proc.kill()
                proc.wait()
            tmp.unlink(missing_ok=True)
            raise
    return out, len(frames)
