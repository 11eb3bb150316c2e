"""The README's and the manual's pictures, from a real run (``make pictures``).

Flies the short mission (``short_scenario``: deploy one capsule 2.5 m from
the base, come back, find it with the camera, land on it, grasp it, bring it
back) with the camera frames kept, and writes into ``--out``:

- ``mission.png``: the altitude with the supervisor's modes, beside the
  flown path in 3-D (the mission's own plots);
- ``camera_frames.png``: the eye-in-hand camera at the key moments (the
  mission's contact sheet).

Each picture carries the command that made it, the package version and the
date. Both are reduced to a palette so they stay small in the repository.
"""

from __future__ import annotations

import argparse
import datetime
import pathlib
import sys
import tempfile

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

WIDTH = 1100  # [px] of each picture


def _footer(img, text: str):
    from PIL import Image, ImageDraw
    out = Image.new("RGB", (img.width, img.height + 22), "white")
    out.paste(img, (0, 0))
    ImageDraw.Draw(out).text((8, img.height + 5), text, fill=(90, 90, 90))
    return out


def _save(img, path: pathlib.Path, text: str) -> pathlib.Path:
    from PIL import Image
    if img.width > WIDTH:
        img = img.resize((WIDTH, round(img.height * WIDTH / img.width)),
                         Image.LANCZOS)
    img = _footer(img.convert("RGB"), text)
    img.quantize(colors=128, method=Image.Quantize.MEDIANCUT).save(
        path, optimize=True)
    return path


def make_pictures(out: pathlib.Path) -> list[pathlib.Path]:
    from PIL import Image

    import drake_quad
    from drake_quad.mission.run import simulate_mission, write_mission_outputs
    from drake_quad.mission.scenario import short_scenario

    run = simulate_mission(short_scenario(save_frames=True), progress=False)
    with tempfile.TemporaryDirectory() as tmp:
        paths = write_mission_outputs(run, pathlib.Path(tmp))
        stamp = (f"make pictures (drake_quad {drake_quad.__version__}, "
                 f"{datetime.date.today():%Y-%m-%d}): the short mission, "
                 f"seed {run.scenario.seed}")
        a = Image.open(paths["altitude_modes.png"]).convert("RGB")
        b = Image.open(paths["path_3d.png"]).convert("RGB")
        b = b.resize((round(b.width * a.height / b.height), a.height),
                     Image.LANCZOS)
        both = Image.new("RGB", (a.width + b.width, a.height), "white")
        both.paste(a, (0, 0))
        both.paste(b, (a.width, 0))
        out.mkdir(parents=True, exist_ok=True)
        written = [_save(both, out / "mission.png", stamp)]
        if "frames.png" in paths:
            written.append(_save(Image.open(paths["frames.png"]),
                                 out / "camera_frames.png", stamp))
    return written


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--out", default=str(ROOT / "docs" / "images"),
                   help="folder of the pictures (default: docs/images)")
    args = p.parse_args(argv)
    for f in make_pictures(pathlib.Path(args.out)):
        print(f"wrote {f} ({f.stat().st_size // 1024} KiB)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
