"""Pointing calibrated per person (hair.estimation.actions.PointingCalibration): what 5 pointings at known
targets buy, on the project's own pointing model.

    python tools/bench_pointing_calibration.py [--people 13] [--cases 0:4.8 4:1.5]

The geometry is that of the study docs/robot.md cites (27 targets 1.5-3.5 m away: 9 bearings from -40 to
+40 degrees, at 1.5, 2.5 and 3.5 m, at heights 0.8-1.4 m), the eyes at 1.6 m. Each pointing is the
scripted worker's (hair.sim.aiming.scattered: the eye-target line turned by a Rayleigh angle of scale
POINT_SIGMA_DEG, 4.8 degrees, by default). Each person also carries a systematic yaw and pitch error of their
own, drawn N(0, bias) per axis. With bias 0 and scatter 4.8 this is the scripted worker exactly; the other
default case (bias 4, scatter 1.5) is a model of people whose error is mostly their own, not a measurement. Each person points at 5 targets to calibrate and then at every target
twice. Reported: top-1 (the nearest target to the ray is the one aimed at) and the median angle off
the target, uncalibrated, offset only, and offset and gain.

Writes docs/pointing_calibration.json; docs/calibration.md shows it.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from hair.estimation.actions import PointingCalibration
from hair.human.model import POINT_SIGMA_DEG
from hair.sim.aiming import scattered

EYE = np.array([0.0, 0.0, 1.6])
TARGETS = np.array([[d * math.cos(math.radians(b)), d * math.sin(math.radians(b)), h]
                    for d, h in ((1.5, 0.8), (2.5, 1.1), (3.5, 1.4)) for b in np.linspace(-40, 40, 9)])
CALIBRATION = (0, 8, 13, 18, 26)  # five targets spread over the bearings and the distances


def _turn(d: np.ndarray, yaw: float, pitch: float) -> np.ndarray:
    y, p = math.atan2(d[1], d[0]) + yaw, math.atan2(d[2], math.hypot(d[0], d[1])) + pitch
    return np.array([math.cos(p) * math.cos(y), math.cos(p) * math.sin(y), math.sin(p)])


def _point(target: np.ndarray, bias: tuple[float, float], scatter_deg: float, rng: np.random.Generator) -> np.ndarray:
    line = (target - EYE) / np.linalg.norm(target - EYE)
    return np.array([EYE, _turn(scattered(line, math.radians(scatter_deg), rng), *bias)])


def _scores(rays: list[np.ndarray], aimed: list[int]) -> tuple[list[bool], list[float]]:
    to = TARGETS - EYE
    to = to / np.linalg.norm(to, axis=1, keepdims=True)
    hits, angles = [], []
    for ray, k in zip(rays, aimed):
        cos = to @ ray[1]
        hits.append(int(np.argmax(cos)) == k)
        angles.append(math.degrees(math.acos(min(1.0, float(cos[k])))))
    return hits, angles


def study(people: int, bias_deg: float, scatter_deg: float = POINT_SIGMA_DEG, seed: int = 0) -> dict[str, dict[str, float]]:
    rng = np.random.default_rng(seed)
    out: dict[str, tuple[list, list]] = {"uncalibrated": ([], []), "offset only": ([], []), "offset and gain": ([], [])}
    for _ in range(people):
        bias = tuple(rng.normal(0.0, math.radians(bias_deg), 2)) if bias_deg > 0 else (0.0, 0.0)
        cal_rays = np.array([_point(TARGETS[k], bias, scatter_deg, rng) for k in CALIBRATION])
        full = PointingCalibration.fit(cal_rays, TARGETS[list(CALIBRATION)])
        offset = _offset_only(cal_rays, TARGETS[list(CALIBRATION)])
        aimed = [k for k in range(len(TARGETS)) for _ in range(2)]
        rays = [_point(TARGETS[k], bias, scatter_deg, rng) for k in aimed]
        for name, fix in (("uncalibrated", None), ("offset only", offset), ("offset and gain", full)):
            hits, angles = _scores([r if fix is None else fix.correct(r) for r in rays], aimed)
            out[name][0].extend(hits)
            out[name][1].extend(angles)
    return {name: {"top1": round(float(np.mean(h)), 3), "median_deg": round(float(np.median(a)), 2)}
            for name, (h, a) in out.items()}


def _offset_only(rays: np.ndarray, targets: np.ndarray) -> PointingCalibration:
    """The mean yaw and pitch error alone (gain 1): what a one-parameter-per-axis calibration fits."""
    full = PointingCalibration.fit(rays, targets)
    mean = [PointingCalibration.fit(rays[k:k + 1], targets[k:k + 1]) for k in range(len(rays))]
    return PointingCalibration(full.yaw_ref, full.pitch_ref, 1.0, 1.0, float(np.mean([m.yaw_offset for m in mean])),
                               float(np.mean([m.pitch_offset for m in mean])))


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--people", type=int, default=13)
    parser.add_argument("--cases", nargs="+", default=[f"0:{POINT_SIGMA_DEG:g}", "4:1.5"], metavar="BIAS:SCATTER",
                        help="per-person bias and per-pointing scatter [deg] (default: the scripted worker, 0:4.8, "
                             "and a person whose error is their own, 4:1.5)")
    parser.add_argument("-o", "--out", default=str(ROOT / "docs" / "pointing_calibration.json"))
    args = parser.parse_args()
    cases = [tuple(map(float, c.split(":"))) for c in args.cases]
    result = {f"bias {b:g}, scatter {s:g} deg": study(args.people, b, s) for b, s in cases}
    Path(args.out).write_text(json.dumps({"people": args.people, "targets": len(TARGETS), "scatter_deg": POINT_SIGMA_DEG,
                                          "results": result}, indent=1) + "\n")
    for name, rows in result.items():
        for how, r in rows.items():
            print(f"{name:<26} {how:<16} top-1 {r['top1']:.2f}  median {r['median_deg']:.1f} deg")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
