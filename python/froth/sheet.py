"""Contact sheets: rendered frames side by side in a grid, each labelled (docs/reproduction.md's
figures of the paper's sequences, `python -m froth.sheet`)."""

from __future__ import annotations

import argparse
import io
import os
import sys
from pathlib import Path

from froth.frames import RunDirError, write_atomic


def contact_sheet(images: list[str | os.PathLike], labels: list[str], out: str | os.PathLike, columns: int,
                  width: int = 320) -> Path:
    """Writes `images` (PNG) in rows of `columns`, each scaled to `width` pixels wide with its
    label under it, as one PNG at `out` (atomically); returns its path."""
    from PIL import Image, ImageDraw

    if not images or len(labels) != len(images) or columns < 1 or not 16 <= width <= 4096:
        raise ValueError("contact_sheet: images, as many labels, columns >= 1 and a width of 16 to 4096 px")
    cells = []
    for p in images:
        try:
            with Image.open(p) as im:
                im = im.convert("RGB")
                cells.append(im.resize((width, max(1, round(im.height * width / im.width)))))
        except (OSError, ValueError) as e:
            raise RunDirError(f"{p}: not an image froth can read ({e})") from None
    label_h = 18
    cell_h = max(c.height for c in cells) + label_h
    rows = -(-len(cells) // columns)
    sheet = Image.new("RGB", (columns * width, rows * cell_h), "white")
    draw = ImageDraw.Draw(sheet)
    for i, (c, text) in enumerate(zip(cells, labels)):
        x, y = (i % columns) * width, (i // columns) * cell_h
        sheet.paste(c, (x, y))
        draw.text((x + 4, y + c.height + 3), text, fill="black")
    buf = io.BytesIO()
    sheet.save(buf, format="PNG", optimize=True)
    out = Path(out)
    write_atomic(out, buf.getvalue())
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m froth.sheet", description="rendered frames side by side, labelled")
    ap.add_argument("out", help="the sheet's PNG")
    ap.add_argument("items", nargs="+", metavar="IMAGE=LABEL", help="an image and its label")
    ap.add_argument("--columns", type=int, default=4, help="images a row (default 4)")
    ap.add_argument("--width", type=int, default=320, help="pixels of each image's width, 16 to 4096 (default 320)")
    args = ap.parse_args(argv)
    pairs = [item.partition("=") for item in args.items]
    try:
        path = contact_sheet([p for p, _, _ in pairs], [lab for _, _, lab in pairs], args.out, args.columns, args.width)
    except (RunDirError, ValueError, OSError) as e:
        print(f"froth: {e}", file=sys.stderr)
        return 2
    print(path)
    return 0


if __name__ == "__main__":
    sys.exit(main())
