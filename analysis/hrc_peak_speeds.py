"""Per-marker peak speeds of Vicon CSV trials, before and after `glitches_as_gaps`.

For each `*.csv` in DIR (default: the shipped selection, diagrams/data/humans/hrc; the
whole set of 22 trials: the data set named in diagrams/data/humans/README.md) prints
one row per trial: every segment's peak speed [m/s] between consecutive valid samples (over
the elapsed time, across gaps), how many samples the glitch rule made gaps at MAX_SPEED,
and the peak afterwards. The table behind DEFAULT_GLITCH_SPEED (erg_drake/humans/glitches.py).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from erg_drake.humans.glitches import DEFAULT_GLITCH_SPEED, glitches_as_gaps
from erg_drake.humans.vicon import read_vicon_csv
from erg_drake.resources import diagrams_dir

HRC = diagrams_dir() / "data" / "humans" / "hrc"


def table(directory: Path, max_speed: float) -> list[str]:
    out = []
    for path in sorted(directory.glob("*.csv")):
        data = read_vicon_csv(path)
        _, report = glitches_as_gaps(data, max_speed)
        if not out:
            out.append(f"{'trial':24s} " + " ".join(f"{n[:10]:>10s}" for n in data.names)
                       + "   max  gaps  after")
        peaks = " ".join(f"{v:10.2f}" for v in report.peak_speed_in)
        out.append(f"{path.stem:24s} {peaks} {np.max(report.peak_speed_in):5.1f} "
                   f"{report.total:5d} {np.max(report.peak_speed_out):6.2f}")
    return out


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("directory", nargs="?", type=Path, default=HRC)
    parser.add_argument("--max-speed", type=float, default=DEFAULT_GLITCH_SPEED, help="[m/s]")
    args = parser.parse_args(argv)
    print("\n".join(table(args.directory, args.max_speed)))


if __name__ == "__main__":
    main()
