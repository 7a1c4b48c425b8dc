"""Safe results: atomic file writes (:mod:`.atomic`) and the run store with manifests and locks (:mod:`.store`)."""

from stickslip.common.atomic import save_figure, write_bytes, write_json, write_netcdf, write_text
from stickslip.runs.store import (
    MANIFEST,
    FolderLock,
    FolderLockedError,
    ManifestError,
    RunRecord,
    folder_state,
    read_manifest,
)

__all__ = [
    "MANIFEST",
    "FolderLock",
    "FolderLockedError",
    "ManifestError",
    "RunRecord",
    "folder_state",
    "read_manifest",
    "save_figure",
    "write_bytes",
    "write_json",
    "write_netcdf",
    "write_text",
]
