"""Model files shipped with rmfc (``package://rmfc/...``)."""

from __future__ import annotations

import importlib.metadata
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



#: The package name that example-robot-data's URDFs use in their ``package://`` URLs.
EXAMPLE_ROBOT_DATA = "example-robot-data"


def example_robot_data_path() -> Path:
    """The folder of the ``example-robot-data`` wheel's models (a dependency of rmfc)."""
    try:
        distribution = importlib.metadata.distribution(EXAMPLE_ROBOT_DATA)
    except importlib.metadata.PackageNotFoundError:
        raise RuntimeError(f"{EXAMPLE_ROBOT_DATA} is not installed: pip install {EXAMPLE_ROBOT_DATA}") from None
    # The wheel is a cmeel prefix; its package.xml names another package, so the
    # folder is registered under the name the URDFs use.
    return Path(distribution.locate_file(f"cmeel.prefix/share/{EXAMPLE_ROBOT_DATA}"))


def add_model_packages(parser) -> None:
    """Registers ``rmfc`` and ``example-robot-data`` (Panda, UR5, ...) on ``parser``."""
    add_rmfc_package(parser)
    package_map = parser.package_map()
    if not package_map.Contains(EXAMPLE_ROBOT_DATA):
        package_map.Add(EXAMPLE_ROBOT_DATA, str(example_robot_data_path()))
