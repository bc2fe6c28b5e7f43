"""Import of Zemax OpticStudio sequential ``.zmx`` prescriptions, and writing lens TOML files.

:func:`read_zmx` reads the plain records of a sequential file — ``NAME``, ``UNIT``, ``WAVM``/``PWAV``
and per ``SURF``: ``TYPE``, ``CURV``, ``DISZ``, ``GLAS``, ``DIAM``, ``STOP``, ``COAT``, ``CONI`` —
and returns a lens dict in sunsim's format (:mod:`sunsim.optics.prescription`), which
:func:`write_lens_toml` writes out for a person to read and edit. Supported: spherical/flat
``STANDARD`` surfaces, a flat stop, an object at infinity (the object distance is ignored).
Anything else (conics, aspheres, coordinate breaks, mirrors, a stop on a curved surface) is a
:class:`~sunsim.core.errors.ConfigError` naming the ``SURF``, never a silently different lens.

Zemax files carry no sensor package, so unless the file already ends in a flat cover glass one
is inserted (``cover_glass``); the air gap in front of it is shortened so that the image stays
where the file put it (the reduced distance ``Σ t/n`` to the image is kept).
"""

from __future__ import annotations

import json
import math
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from sunsim.core.errors import ConfigError
from sunsim.optics.glass import UnknownGlassError, get_glass

_UNIT_MM = {"MM": 1.0, "CM": 10.0, "IN": 25.4, "METER": 1000.0, "M": 1000.0}
_COATINGS = {"MGF2": "mgf2", "": "uncoated", "NONE": "uncoated"}


@dataclass(frozen=True)
class CoverGlass:
    """Sensor cover glass to add behind an imported lens (lengths in mm)."""

    thickness_mm: float = 0.5
    glass: str = "N-BK7"
    gap_to_sensor_mm: float = 0.7
    semi_aperture_mm: float = 5.0


def _decode(raw: bytes) -> str:
    if raw[:2] in (b"\xff\xfe", b"\xfe\xff"):
        return raw.decode("utf-16")
    if b"\x00" in raw[:200]:
        return raw.decode("utf-16-le")
    try:
        return raw.decode("utf-8-sig")
    except UnicodeDecodeError:
        return raw.decode("latin-1")


def _parse(text: str) -> tuple[dict[str, list[list[str]]], list[dict[str, list[str]]]]:
    """Split a .zmx into header records and one dict of records per SURF block."""
    header: dict[str, list[list[str]]] = {}
    surfaces: list[dict[str, list[str]]] = []
    for line in text.splitlines():
        if not line.strip():
            continue
        indented = line[:1] in (" ", "\t")
        tokens = line.split()
        rec, args = tokens[0].upper(), tokens[1:]
        if rec == "SURF" and not indented:
            surfaces.append({"SURF": args})
        elif indented and surfaces:
            surfaces[-1].setdefault(rec, args)
        else:
            header.setdefault(rec, []).append(args)
    return header, surfaces


def _float(args: list[str], i: int, where: str, file: Path) -> float:
    try:
        return float(args[i])
    except (IndexError, ValueError):
        raise ConfigError(file, [(where, f"expected a number, got {' '.join(args)!r}")]) from None


def _glass(args: list[str], where: str, file: Path) -> Any:
    name = args[0] if args else ""
    if name.upper() in ("", "AIR"):
        return "air"
    if name.upper() == "MIRROR":
        raise ConfigError(file, [(where, "mirrors are not supported (sunsim lenses are refractive)")])
    try:
        get_glass(name)
        return name
    except UnknownGlassError:
        pass
    nd = float(args[3]) if len(args) > 4 else 0.0
    vd = float(args[4]) if len(args) > 4 else 0.0
    if nd > 1.0 and vd > 0.0:
        return {"nd": nd, "vd": vd}
    raise ConfigError(
        file, [(where, f"glass {name!r} is not in sunsim's catalogue and the GLAS record gives no nd/vd")]
    )


def _design_wavelength_nm(header: dict[str, list[list[str]]]) -> float:
    waves = {int(a[0]): float(a[1]) for a in header.get("WAVM", []) if len(a) >= 2}
    primary = int(header.get("PWAV", [["1"]])[0][0])
    return round(waves.get(primary, 0.5875618) * 1000.0, 4)


def read_zmx(
    path: str | Path,
    *,
    cover_glass: CoverGlass | None = CoverGlass(),
    sensor_reflectance: float = 0.05,
    default_coating: str = "uncoated",
) -> dict[str, Any]:
    """Read a sequential Zemax ``.zmx`` file (UTF-8 or UTF-16) into a sunsim lens dict.

    Parameters
    ----------
    path:
        The ``.zmx`` file.
    cover_glass:
        Cover glass to insert in front of the image surface (None: the file must already end in
        one). Lengths in mm.
    sensor_reflectance:
        Reflectance (0..1) given to the sensor plane (the Zemax image surface).
    default_coating:
        Coating for surfaces without a ``COAT`` record (``COAT MGF2`` becomes ``"mgf2"``).

    Returns
    -------
    dict
        Lens data in sunsim's format (lengths in mm); validate it with
        :func:`sunsim.optics.lens.lens_from_dict` or write it with :func:`write_lens_toml`.

    Raises
    ------
    ConfigError
        For a missing file or anything sunsim cannot represent, naming the ``SURF``.
    """
    file = Path(path)
    if not file.is_file():
        raise ConfigError(file, [("", "file not found")])
    header, blocks = _parse(_decode(file.read_bytes()))
    unit = (header.get("UNIT", [["MM"]])[0] or ["MM"])[0].upper()
    if unit not in _UNIT_MM:
        raise ConfigError(file, [("UNIT", f"unknown lens unit {unit!r} (MM, CM, IN, METER)")])
    scale = _UNIT_MM[unit]
    if len(blocks) < 3:
        raise ConfigError(file, [("SURF", "needs an object surface, at least one lens surface and an image surface")])
    surfaces: list[dict[str, Any]] = []
    for block in blocks[1:]:
        where = f"SURF {block['SURF'][0] if block['SURF'] else '?'}"
        kind = (block.get("TYPE") or ["STANDARD"])[0].upper()
        if kind != "STANDARD":
            raise ConfigError(
                file, [(where, f"surface type {kind} is not supported (only STANDARD spheres and planes)")]
            )
        if "CONI" in block and _float(block["CONI"], 0, where, file) != 0.0:
            raise ConfigError(file, [(where, "conic surfaces are not supported (CONI ≠ 0)")])
        curv = _float(block.get("CURV", ["0"]), 0, where, file) / scale
        disz = (block.get("DISZ") or ["0"])[0]
        thickness = math.inf if disz.upper() == "INFINITY" else _float([disz], 0, where, file) * scale
        semi = _float(block.get("DIAM", ["0"]), 0, where, file) * scale
        coat = (block.get("COAT") or [""])[0].upper()
        surf: dict[str, Any] = {
            "name": " ".join(block["COMM"]) if block.get("COMM") else where.lower(),
            "radius": "inf" if curv == 0.0 else round(1.0 / curv, 10),
            "thickness": thickness,
            "glass": _glass(block.get("GLAS", []), where, file),
            "semi_aperture": semi,
            "coating": _COATINGS.get(coat, default_coating) if coat else default_coating,
        }
        if "STOP" in block:
            if curv != 0.0:
                raise ConfigError(
                    file,
                    [
                        (
                            where,
                            "the stop is on a curved surface; sunsim needs a flat stop surface "
                            "(add a dummy flat surface in the air gap)",
                        )
                    ],
                )
            surf["stop"] = True
        if semi <= 0.0:
            raise ConfigError(file, [(where, "DIAM (clear semi-aperture) is missing or 0")])
        surfaces.append(surf)
    image = surfaces.pop()
    for i, s in enumerate(surfaces):
        if not math.isfinite(s["thickness"]):
            raise ConfigError(file, [(f"SURF {i + 1}", "DISZ is infinite (only the object distance may be)")])
        before = surfaces[i - 1]["glass"] if i > 0 else "air"
        if before == s["glass"]:
            s["coating"] = "uncoated"  # no interface here (stop or dummy surface)
    if cover_glass is not None:
        lam = _design_wavelength_nm(header)
        n = float(get_glass(cover_glass.glass).n(lam))
        gap = surfaces[-1]["thickness"] - cover_glass.thickness_mm / n - cover_glass.gap_to_sensor_mm
        if gap <= 0:
            raise ConfigError(
                file,
                [
                    (
                        "SURF",
                        f"the image is only {surfaces[-1]['thickness']:g} mm behind the last surface: "
                        "no room for the cover glass",
                    )
                ],
            )
        surfaces[-1]["thickness"] = gap
        surfaces += [
            {
                "name": "cover glass front",
                "radius": "inf",
                "thickness": cover_glass.thickness_mm,
                "glass": cover_glass.glass,
                "semi_aperture": cover_glass.semi_aperture_mm,
                "coating": "uncoated",
            },
            {
                "name": "cover glass rear",
                "radius": "inf",
                "thickness": cover_glass.gap_to_sensor_mm,
                "glass": "air",
                "semi_aperture": cover_glass.semi_aperture_mm,
                "coating": "uncoated",
            },
        ]
    surfaces.append(
        {"name": "sensor", "sensor": True, "semi_aperture": image["semi_aperture"], "reflectance": sensor_reflectance}
    )
    widest = max(s["semi_aperture"] for s in surfaces[:-3])
    name = " ".join(header["NAME"][0]) if header.get("NAME") and header["NAME"][0] else file.stem
    return {
        "lens": {
            "name": name,
            "source": f"Zemax file {file.name} (imported by sunsim.optics.zmx)",
            "design_wavelength": _design_wavelength_nm(header),
        },
        "surfaces": surfaces,
        "barrel": {
            "inner_radius": math.ceil(widest * 1.05 * 10) / 10,
            "material": "unknown (import default)",
            "scatter": {"model": "lambertian", "reflectance": 0.04},
        },
    }


_BARE_KEY = re.compile(r"^[A-Za-z0-9_-]+$")


def _toml_key(key: str) -> str:
    return key if _BARE_KEY.match(key) else json.dumps(key)


def _toml_value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, float)):
        if isinstance(value, float) and math.isinf(value):
            return "inf" if value > 0 else "-inf"
        if isinstance(value, float) and math.isnan(value):
            return "nan"
        return repr(value)
    if isinstance(value, str):
        return json.dumps(value, ensure_ascii=False)
    if isinstance(value, dict):
        return "{ " + ", ".join(f"{_toml_key(k)} = {_toml_value(v)}" for k, v in value.items()) + " }"
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    raise TypeError(f"cannot write {type(value).__name__} to TOML")


def _is_table_array(value: Any) -> bool:
    return isinstance(value, list) and bool(value) and all(isinstance(v, dict) for v in value)


def _as_table(value: Any, top: bool) -> bool:
    """Whether ``value`` is written as a ``[table]`` (True) rather than inline."""
    if not isinstance(value, dict):
        return False
    return top or any(isinstance(v, dict) or _is_table_array(v) for v in value.values())


def _emit(table: dict[str, Any], prefix: str, out: list[str]) -> None:
    """Top level: dicts become ``[tables]``, lists of dicts ``[[arrays of tables]]``. Below that,
    dicts holding tables become ``[sub.tables]``; other dicts and all lists are written inline."""
    top = not prefix
    for k, v in table.items():
        if not _as_table(v, top) and not (top and _is_table_array(v)):
            out.append(f"{_toml_key(k)} = {_toml_value(v)}")
    for k, v in table.items():
        name = f"{prefix}.{_toml_key(k)}" if prefix else _toml_key(k)
        if _as_table(v, top):
            if not v or any(not _as_table(x, False) for x in v.values()):
                out += ["", f"[{name}]"]
            _emit(v, name, out)
        elif top and _is_table_array(v):
            for item in v:
                out += ["", f"[[{name}]]"]
                _emit(item, name, out)


def write_lens_toml(data: dict[str, Any], path: str | Path, comment: str | None = None) -> Path:
    """Write a lens dict as a TOML lens file (one ``[[surfaces]]`` table per surface).

    ``comment`` (optional, may span lines) is written at the top as ``#`` lines. Returns the path.
    """
    out = [f"# {line}".rstrip() for line in comment.splitlines()] + [""] if comment else []
    body: list[str] = []
    _emit(data, "", body)
    while body and not body[0]:
        body.pop(0)
    target = Path(path)
    target.write_text("\n".join(out + body) + "\n", encoding="utf-8")
    return target
