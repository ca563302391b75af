"""Model files shipped with rmfc (``package://rmfc/...``)."""

from __future__ import annotations

from pathlib import Path

from rmfc.models.chain import make_chain  # noqa: F401  (n-joint chains)

#: Folder holding the model files and the ``package.xml`` of package ``rmfc``.
MODELS_DIR = Path(__file__).resolve().parent

#: The Stanford arm (links ``base``, ``link1``..``link6``, ``hand``; see the URDF header).
STANFORD_ARM_URL = "package://rmfc/stanford_arm.urdf"
#: The 7-joint KUKA iiwa 14-like arm (``generate_iiwa_like.py``; same link and hand names).
IIWA_LIKE_URL = "package://rmfc/iiwa_like.urdf"

_PACKAGE_XML = MODELS_DIR / "package.xml"


def add_rmfc_package(parser) -> None:
    """Register package ``rmfc`` (this folder) on a ``pydrake.multibody.parsing.Parser``.

    Idempotent: does nothing if ``rmfc`` is already registered at this folder.
    """
    package_map = parser.package_map()
    if package_map.Contains("rmfc"):
        if Path(package_map.GetPath("rmfc")).resolve() == MODELS_DIR:
            return
        raise RuntimeError(
            f"package 'rmfc' is already registered at {package_map.GetPath('rmfc')},"
            f" not at {MODELS_DIR}")
    package_map.AddPackageXml(str(_PACKAGE_XML))

