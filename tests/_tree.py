"""A folder tree's fingerprint, to show a refused command changed nothing on disk."""

import hashlib
from pathlib import Path


def tree_digest(root) -> dict[str, str]:
    """``{relative path: sha256 of the bytes, or "dir"}`` of everything under ``root``."""
    root = Path(root)
    out = {}
    for path in sorted(root.rglob("*")):
        rel = str(path.relative_to(root))
        if path.is_symlink():
            out[rel] = f"link:{path.readlink()}"
        elif path.is_dir():
            out[rel] = "dir"
        else:
            out[rel] = hashlib.sha256(path.read_bytes()).hexdigest()
    return out
