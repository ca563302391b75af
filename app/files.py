"""File helpers of the application: every output is written by atomic rename."""

from __future__ import annotations

import contextlib
import os
import tempfile
from pathlib import Path


def write_atomically(path: Path, data: bytes) -> None:
    """Writes to a temporary file beside ``path``, then renames: never half a file.

    A file in a claimed output folder (or one folder below it) is listed in the
    folder's manifest, so that ``--force`` later removes exactly what rmfc wrote."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.")
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)  # mkstemp's 0600 is for the temporary only
        os.replace(tmp, path)
    except BaseException:
        os.unlink(tmp)
        raise
    _list_in_manifest(path)


#: The file in each output folder that names the command that made it, and the list
#: of the files rmfc wrote there (relative paths, one per line).
OWNER_FILE = ".rmfc-owner"
MANIFEST = ".rmfc-files"


def _list_in_manifest(path: Path) -> None:
    if path.name.startswith(".rmfc-"):
        return
    for folder in list(path.parents)[:2]:
        if (folder / OWNER_FILE).is_file():
            with open(folder / MANIFEST, "a") as manifest:  # one short append: atomic
                manifest.write(f"{path.relative_to(folder)}\n")
            return


def _remove_what_rmfc_wrote(out: Path) -> None:
    """Deletes the files the manifest of ``out`` lists (and folders left empty)."""
    manifest = out / MANIFEST
    if not manifest.is_file():
        return
    for name in sorted(set(manifest.read_text().split("\n")) - {""}):
        path = out / name
        if path.is_file() and out in path.parents:
            path.unlink()
            if path.parent != out and not any(path.parent.iterdir()):
                path.parent.rmdir()
    manifest.unlink()


class FolderTaken(ValueError):
    """An output folder that another command made."""


@contextlib.contextmanager
def claimed_folder(out: Path, owner: str, force: bool = False):
    """``claim_folder``, undone if what runs inside fails before writing anything: a
    command that fails to start leaves no empty folder behind."""
    existed = out.exists()
    claim_folder(out, owner, force)
    try:
        yield out
    except BaseException:
        if not existed and {p.name for p in out.iterdir()} <= {OWNER_FILE, MANIFEST}:
            for name in (OWNER_FILE, MANIFEST):
                (out / name).unlink(missing_ok=True)
            out.rmdir()
        raise


def claim_folder(out: Path, owner: str, force: bool = False) -> None:
    """Marks ``out`` as the output of ``owner`` (e.g. ``rmfc paper``).

    A folder that holds files but was made by another command (or not by rmfc) is
    refused unless ``force``: one command never silently replaces another's outputs.
    The same command may write into its own folder again (a sweep resumes there).
    With ``force``, the files rmfc wrote there before are removed first (the run's
    files replace them); files rmfc did not write are kept.
    """
    marker = out / OWNER_FILE
    if out.is_dir() and any(out.iterdir()) and not force:
        made_by = marker.read_text().strip() if marker.is_file() else None
        if made_by != owner:
            what = f"made by `{made_by}`" if made_by else "holds files rmfc did not write"
            raise FolderTaken(f"{out}: {what}, not `{owner}`; give another --out, or --force")
    if force:
        _remove_what_rmfc_wrote(out)
    write_atomically(marker, f"{owner}\n".encode())
