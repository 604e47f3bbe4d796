"""A work order: the rivets an MES asks the inspection head to measure, read from CSV.

The CSV has a header row. Columns (names are case-insensitive, any order):

    serial   aircraft serial (MSN), required
    part     part number of the panel or assembly, required
    rivet    rivet id on the part, required
    image    measure mode: the frame's PNG; a relative path is taken from --image-dir, or
             else from the CSV file's folder
    x_mm     position of the rivet on the part, mm (optional; both x_mm and y_mm or neither)
    y_mm
    scene    capture mode with a simulated camera only: the scene to render (a preset name
             such as proud_150, or a scene JSON object); empty: the camera's configured scene

Everything is checked before anything is sent, so a bad order measures nothing: each problem
names its line (the header is line 1) and the first one found is reported.
"""

import csv
import math
import os
import urllib.parse
from dataclasses import dataclass
from typing import List, Optional

REQUIRED_COLUMNS = ("serial", "part", "rivet")
OPTIONAL_COLUMNS = ("image", "x_mm", "y_mm", "scene")
# MeasurementContext.request_id: "At most 128 characters".
MAX_REQUEST_ID_LENGTH = 128


class WorkOrderError(ValueError):
    """A work order or its flags cannot be used; the message says where and why."""


@dataclass(frozen=True)
class Rivet:
    line: int  # line of the CSV file, the header being line 1
    serial: str
    part: str
    rivet: str
    request_id: str
    image_path: Optional[str] = None  # measure mode only
    x_mm: Optional[float] = None
    y_mm: Optional[float] = None
    scene: str = ""


def _key_part(text: str) -> str:
    # Percent-encode '/' (and '%' and anything outside [A-Za-z0-9_.-~]) so that the key stays
    # unambiguous: serial "A/B" with part "C" must not give the key of serial "A", part "B/C".
    return urllib.parse.quote(text, safe="")


def request_id(order_id: str, serial: str, part: str, rivet: str) -> str:
    """The idempotency key of one rivet of one order: `{order}/{serial}/{part}/{rivet}`.

    Deterministic, so that re-running the same order (after a crash, a lost answer, a timeout)
    replays what is stored instead of storing the rivet twice. Re-measuring a rivet for real
    (after rework) therefore needs a new order id.
    """
    return "/".join(_key_part(p) for p in (order_id, serial, part, rivet))


def _parse_mm(value: str, column: str, line: int) -> Optional[float]:
    if value == "":
        return None
    try:
        number = float(value)
    except ValueError:
        raise WorkOrderError(f"line {line}: {column} '{value}' is not a number (mm)") from None
    if not math.isfinite(number):
        raise WorkOrderError(f"line {line}: {column} '{value}' must be a finite number (mm)")
    return number


def parse_work_order(
    text: str,
    order_id: str,
    mode: str,
    base_dir: str = ".",
    image_dir: Optional[str] = None,
    check_files: bool = True,
) -> List[Rivet]:
    """Parses and checks a work order. `mode` is "capture" or "measure".

    In measure mode each rivet needs a frame: its `image` cell, or, when the CSV has no image
    column, `image_dir/RIVET.png`. Relative image cells are taken from `image_dir` when given,
    else from `base_dir` (the CSV's folder). `check_files` checks that every frame exists.
    """
    if mode not in ("capture", "measure"):
        raise WorkOrderError(f"--mode '{mode}' must be capture or measure")
    if not order_id or not order_id.strip():
        raise WorkOrderError("--order-id must not be empty: it makes the idempotency keys")
    lines = text.splitlines()
    if not lines or not lines[0].strip():
        raise WorkOrderError("line 1: the work order is empty; it needs a header row: serial,part,rivet")
    reader = csv.reader(lines, strict=True)
    rows = []  # (line, fields); a quoted cell may span lines, so the reader counts them
    try:
        for fields in reader:
            rows.append((reader.line_num, fields))
    except csv.Error as error:
        raise WorkOrderError(f"line {reader.line_num}: not valid CSV ({error})") from None

    header = [name.strip().lower() for name in rows[0][1]]
    known = REQUIRED_COLUMNS + OPTIONAL_COLUMNS
    for name in header:
        if name not in known:
            raise WorkOrderError(
                f"line 1: unknown column '{name}'; the columns are {', '.join(known)}"
            )
    for name in set(header):
        if header.count(name) > 1:
            raise WorkOrderError(f"line 1: column '{name}' appears twice")
    missing = [name for name in REQUIRED_COLUMNS if name not in header]
    if missing:
        raise WorkOrderError(
            f"line 1: missing column(s) {', '.join(missing)}; the header must name serial, part and rivet"
        )
    if ("x_mm" in header) != ("y_mm" in header):
        raise WorkOrderError("line 1: give both x_mm and y_mm columns, or neither")
    has_image = "image" in header
    if mode == "measure" and not has_image and not image_dir:
        raise WorkOrderError(
            "measure mode needs a frame per rivet: add an image column to the work order, "
            "or give --image-dir (frames named RIVET.png)"
        )

    rivets: List[Rivet] = []
    seen_keys = {}
    seen_frames = {}
    for line, row in rows[1:]:
        if not row or all(cell.strip() == "" for cell in row):
            continue  # blank lines (often the last one) carry nothing
        if len(row) != len(header):
            raise WorkOrderError(f"line {line}: {len(row)} field(s), the header has {len(header)}")
        cells = {name: cell.strip() for name, cell in zip(header, row)}
        for name in REQUIRED_COLUMNS:
            if not cells[name]:
                raise WorkOrderError(f"line {line}: {name} is empty")
        x_mm = _parse_mm(cells.get("x_mm", ""), "x_mm", line)
        y_mm = _parse_mm(cells.get("y_mm", ""), "y_mm", line)
        if (x_mm is None) != (y_mm is None):
            raise WorkOrderError(f"line {line}: give both x_mm and y_mm, or neither")

        key = request_id(order_id, cells["serial"], cells["part"], cells["rivet"])
        if len(key) > MAX_REQUEST_ID_LENGTH:
            raise WorkOrderError(
                f"line {line}: the idempotency key '{key}' has {len(key)} characters, the server takes "
                f"at most {MAX_REQUEST_ID_LENGTH}; use a shorter --order-id"
            )
        if key in seen_keys:
            # The same key twice would make the second row a silent replay of the first.
            raise WorkOrderError(
                f"line {line}: serial {cells['serial']}, part {cells['part']}, rivet {cells['rivet']} "
                f"is already on line {seen_keys[key]}"
            )
        seen_keys[key] = line

        image_path = None
        if mode == "measure":
            if has_image:
                if not cells["image"]:
                    raise WorkOrderError(f"line {line}: image is empty (measure mode needs a frame)")
                image_path = os.path.join(image_dir or base_dir, cells["image"])
            else:
                image_path = os.path.join(image_dir, cells["rivet"] + ".png")
                if image_path in seen_frames:
                    raise WorkOrderError(
                        f"line {line}: rivet {cells['rivet']} is also on line {seen_frames[image_path]}, "
                        f"and both would be measured from {image_path}; add an image column"
                    )
                seen_frames[image_path] = line
            if check_files and not os.path.isfile(image_path):
                raise WorkOrderError(f"line {line}: frame '{image_path}' does not exist or is not a file")

        rivets.append(
            Rivet(
                line=line,
                serial=cells["serial"],
                part=cells["part"],
                rivet=cells["rivet"],
                request_id=key,
                image_path=image_path,
                x_mm=x_mm,
                y_mm=y_mm,
                scene=cells.get("scene", ""),
            )
        )
    if not rivets:
        raise WorkOrderError("the work order has a header but no rivets")
    return rivets


def read_work_order(path: str, order_id: str, mode: str, image_dir: Optional[str] = None) -> List[Rivet]:
    """parse_work_order on a file; relative frames are taken from the file's folder."""
    try:
        # utf-8-sig: a spreadsheet's CSV export often starts with a byte-order mark.
        with open(path, encoding="utf-8-sig", newline="") as f:
            text = f.read()
    except OSError as error:
        raise WorkOrderError(f"cannot read work order '{path}': {error.strerror}") from None
    except UnicodeDecodeError as error:
        raise WorkOrderError(f"work order '{path}' is not UTF-8 text ({error.reason})") from None
    return parse_work_order(text, order_id, mode, base_dir=os.path.dirname(path) or ".", image_dir=image_dir)
