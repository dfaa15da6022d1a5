"""numba kernels of the explicit cycle: the fused hex8 element pass and the nodal update.

Importing this package compiles (or loads from cache) the kernels; the API never imports it.

numba's on-disk cache keys each function on its own source file only: a kernel that inlines a
function from another file would be loaded stale after that file changed. So the cache lives
in a folder named after a hash of every source file the kernels compile from; any change to
them starts a fresh cache. The hash also takes the folder the sources lie in and each file's
modification time and size, because numba files its cache under a hash of the source folder's
path and drops an entry whose file's time or size changed: a second checkout of the same sources
(a CI clone), or a file rewritten with the same text (git stash, checkout), would otherwise find
the warm-up's marker (warmup.py) and still compile in the process. `WOUNDSIM_NUMBA_CACHE`
overrides the parent folder.
"""
import hashlib
import os
from pathlib import Path

import numba

SOLVER_DIR = Path(__file__).resolve().parent.parent


def kernel_sources(solver_dir: Path) -> list[Path]:
    """The source files the kernels compile from (inlined callees included)."""
    return sorted([*(solver_dir / "kernels").glob("*.py"), *(solver_dir / "materials").glob("*.py"),
                   *(solver_dir / "contact").glob("*.py"), *(solver_dir / "rigid").glob("*.py"),
                   solver_dir / "erosion.py", solver_dir / "cycle_step.py", solver_dir / "analysis" / "penetration.py",
                   solver_dir / "analysis" / "stressed_zone.py"])


def source_hash(solver_dir: Path = SOLVER_DIR) -> str:
    """Name of the cache folder: the kernel sources' text, their folder, their times and sizes."""
    digest = hashlib.sha256(str(solver_dir).encode())
    for path in kernel_sources(solver_dir):
        if path.exists():
            stat = path.stat()
            digest.update(f"{path.name} {stat.st_mtime_ns} {stat.st_size}".encode())
            digest.update(path.read_bytes())
    return digest.hexdigest()[:16]


CACHE_DIR = Path(os.environ.get("WOUNDSIM_NUMBA_CACHE", Path.home() / ".cache" / "woundsim-numba")) / source_hash()
numba.config.CACHE_DIR = str(CACHE_DIR)

# compile in a child process if the cache is cold, so that this process runs cached code like
# every later one (solver/kernels/warmup.py says why)
from solver.kernels.warmup import ensure_kernels_cached  # noqa: E402

ensure_kernels_cached(CACHE_DIR)
