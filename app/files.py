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
            name = path.relative_to(folder).as_posix()
            if name not in _listed(folder):  # a file rewritten (results.jsonl) is listed once
                with open(folder / MANIFEST, "a") as manifest:  # one short append: atomic
                    manifest.write(f"{name}\n")
            return


def _listed(out: Path) -> set:
    """The relative paths the manifest of ``out`` lists."""
    manifest = out / MANIFEST
    return set(manifest.read_text().split("\n")) - {""} if manifest.is_file() else set()


def _remove_what_rmfc_wrote(out: Path, keep: frozenset = frozenset()) -> None:
    """Deletes the files the manifest of ``out`` lists, but those in ``keep`` (and the
    folders left empty); the manifest then lists only the kept files."""
    listed = _listed(out)
    for name in sorted(listed - keep):
        path = out / name
        if path.is_file() and out in path.parents:
            path.unlink()
            if path.parent != out and not any(path.parent.iterdir()):
                path.parent.rmdir()
    kept = sorted(name for name in listed & keep if (out / name).is_file())
    if kept:
        write_atomically(out / MANIFEST, "".join(f"{name}\n" for name in kept).encode())
    else:
        (out / MANIFEST).unlink(missing_ok=True)


class FolderTaken(ValueError):
    """An output folder that another command made."""


@contextlib.contextmanager
def claimed_folder(out: Path, owner: str, force: bool = False, keep: frozenset = frozenset()):
    """``claim_folder``, undone if what runs inside fails before writing anything: a
    command that fails to start leaves no empty folder behind."""
    existed = out.exists()
    claim_folder(out, owner, force, keep)
    try:
        yield out
    except BaseException:
        if not existed and {p.name for p in out.iterdir()} <= {OWNER_FILE, MANIFEST}:
            for name in (OWNER_FILE, MANIFEST):
                (out / name).unlink(missing_ok=True)
            out.rmdir()
        raise


def claim_folder(out: Path, owner: str, force: bool = False, keep: frozenset = frozenset()) -> None:
    """Marks ``out`` as the output of ``owner`` (e.g. ``rmfc paper``).

    A folder that holds files but was made by another command (or not by rmfc) is
    refused unless ``force``: one command never silently replaces another's outputs.
    The same command may write into its own folder again. Either way the files rmfc
    wrote there before are removed first, so that the folder never describes two runs;
    only the same command without ``force`` keeps those in ``keep`` (relative paths: a
    sweep's finished runs, which it resumes from). Files rmfc did not write are kept.
    """
    marker = out / OWNER_FILE
    made_by = marker.read_text().strip() if marker.is_file() else None
    if out.is_dir() and any(out.iterdir()) and not force and made_by != owner:
        what = f"made by `{made_by}`" if made_by else "holds files rmfc did not write"
        raise FolderTaken(f"{out}: {what}, not `{owner}`; give another --out, or --force")
    _remove_what_rmfc_wrote(out, keep if made_by == owner and not force else frozenset())
    write_atomically(marker, f"{owner}\n".encode())
