"""Vehicle logs: what a steer-by-wire AGV records, as CSV with the units in the header (issue 25).

One row per control sample::

    # stablefuzzy vehicle log 1
    # <free comment lines: where it came from>
    time_s,steer_angle_rad,drive_speed_m_per_s,steer_voltage_V,steer_current_A
    0.00,0.0,1.0,0.0,0.0
    …

``steer_voltage_V`` is the command u held over the sample (the amplifier multiplies it by its gain G), the
others are measured at the sample. An optional last column ``drive_torque_N_m`` may follow. Reading checks
everything before any work: the header (file and line), every value finite (file, line, column, value), time
strictly increasing and uniformly sampled (to 1 %), at least :data:`MIN_ROWS` rows — a
:class:`~stablefuzzy.errors.LogFormatError` naming the culprit otherwise.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from stablefuzzy._atomic import atomic_write
from stablefuzzy.errors import LogFormatError

__all__ = ["COLUMNS", "MAGIC", "MIN_ROWS", "VehicleLog", "read_log", "write_log"]

MAGIC = "# stablefuzzy vehicle log 1"
#: The required columns, in order.
COLUMNS = ("time_s", "steer_angle_rad", "drive_speed_m_per_s", "steer_voltage_V", "steer_current_A")
_OPTIONAL = "drive_torque_N_m"
MIN_ROWS = 200


@dataclass(frozen=True, slots=True, eq=False)
class VehicleLog:
    """One log: arrays (n,) in SI units (module docstring); ``drive_torque`` None when not logged."""

    time: NDArray[np.float64]
    steer_angle: NDArray[np.float64]
    drive_speed: NDArray[np.float64]
    steer_voltage: NDArray[np.float64]
    steer_current: NDArray[np.float64]
    drive_torque: NDArray[np.float64] | None = None
    source: str = ""

    @property
    def period(self) -> float:
        """The sample time [s]."""
        return float(np.median(np.diff(self.time)))


def write_log(log: VehicleLog, path: str | os.PathLike[str], *, comments: tuple[str, ...] = ()) -> Path:
    """Write ``log`` as CSV (module docstring), atomically; ``comments`` become ``#`` lines after the magic."""
    cols = [log.time, log.steer_angle, log.drive_speed, log.steer_voltage, log.steer_current]
    names = list(COLUMNS)
    if log.drive_torque is not None:
        cols.append(log.drive_torque)
        names.append(_OPTIONAL)
    data = np.column_stack(cols)
    lines = [MAGIC, *(f"# {c}" for c in comments), ",".join(names)]
    lines += [",".join(repr(float(v)) for v in row) for row in data]
    out = Path(path)
    with atomic_write(out) as fh:
        fh.write("\n".join(lines) + "\n")
    return out


def read_log(path: str | os.PathLike[str]) -> VehicleLog:
    """Read and check a log (module docstring)."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise LogFormatError(f"{p}: cannot read the log ({exc})") from exc
    lines = text.splitlines()
    if not lines or lines[0].strip() != MAGIC:
        raise LogFormatError(f"{p}:1: not a stablefuzzy vehicle log (first line must be {MAGIC!r})")
    k = 1
    while k < len(lines) and lines[k].startswith("#"):
        k += 1
    if k >= len(lines):
        raise LogFormatError(f"{p}: no column header")
    names = [c.strip() for c in lines[k].split(",")]
    if tuple(names[:len(COLUMNS)]) != COLUMNS or names[len(COLUMNS):] not in ([], [_OPTIONAL]):
        raise LogFormatError(f"{p}:{k + 1}: columns must be {','.join(COLUMNS)}[,{_OPTIONAL}], got {lines[k]!r}")
    rows = []
    for j, line in enumerate(lines[k + 1:], start=k + 2):
        if not line.strip():
            continue
        cells = line.split(",")
        if len(cells) != len(names):
            raise LogFormatError(f"{p}:{j}: {len(cells)} values, the header has {len(names)}")
        row = []
        for name, cell in zip(names, cells, strict=True):
            try:
                value = float(cell)
            except ValueError:
                value = math.nan
            if not math.isfinite(value):
                raise LogFormatError(f"{p}:{j}: column {name} = {cell.strip()!r} is not a finite number")
            row.append(value)
        rows.append(row)
    if len(rows) < MIN_ROWS:
        raise LogFormatError(f"{p}: {len(rows)} rows; a log needs at least {MIN_ROWS}")
    data = np.asarray(rows)
    dt = np.diff(data[:, 0])
    if np.any(dt <= 0) or np.ptp(dt) > 0.01 * np.median(dt):
        bad = int(np.argmax((dt <= 0) | (np.abs(dt - np.median(dt)) > 0.005 * np.median(dt))))
        raise LogFormatError(f"{p}:{k + 3 + bad}: time_s = {data[bad + 1, 0]!r}: time must increase in equal steps")
    torque = data[:, 5] if data.shape[1] > 5 else None
    time, angle, speed, volt, cur = (data[:, c].copy() for c in range(5))
    return VehicleLog(time, angle, speed, volt, cur, drive_torque=torque, source=str(p))
