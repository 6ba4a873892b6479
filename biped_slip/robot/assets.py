"""Where the robot description files live, resolved from the installed package.

After ``pip install .`` the top-level ``urdf/`` folder is installed as ``biped_slip/urdf``;
in a source checkout (or an editable install) it is the ``urdf/`` folder beside the package.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from ..errors import UnknownVariantError

_PACKAGE_DIR = Path(__file__).resolve().parents[1]  # biped_slip/


def _find_urdf_dir() -> Path:
    for candidate in (_PACKAGE_DIR / "urdf", _PACKAGE_DIR.parent / "urdf"):
        if (candidate / "kneed_biped_parallel.urdf").is_file():
            return candidate
    return _PACKAGE_DIR / "urdf"


#: Folder holding the URDF and SRDF files of every variant.
URDF_DIR: Path = _find_urdf_dir()


@dataclass(frozen=True)
class VariantFiles:
    """The description files of one robot variant."""

    name: str
    urdf_path: Path
    srdf_path: Path
    description: str
    links: str | None = None  # a series variant's link side: the shipped variant of its links alone


VARIANTS: dict[str, VariantFiles] = {
    name: VariantFiles(
        name=name,
        urdf_path=URDF_DIR / f"kneed_biped_{name}.urdf",
        srdf_path=URDF_DIR / f"kneed_biped_{name}.srdf",
        description=text,
        links=links,
    )
    for name, text, links in (
        ("parallel", "springs parallel to the motors (4 stance coordinates)", None),
        ("nospring", "no springs (4 stance coordinates)", None),
        ("series", "springs in series with the motors (7 stance coordinates)", "nospring"),
        ("torso", "a torso on the hip, four motors, springs parallel to them (5 stance coordinates)", None),
        ("torso_nospring", "a torso on the hip, four motors, no springs (5 stance coordinates)", None),
    )
}


def variant_files(variant: str) -> VariantFiles:
    """Return the description files of ``variant`` (one of :data:`VARIANTS`)."""
    try:
        return VARIANTS[variant]
    except KeyError:
        raise UnknownVariantError(f"unknown variant {variant!r}: valid variants are {', '.join(VARIANTS)}") from None
