"""numba kernels of the explicit cycle: the fused hex8 element pass and the nodal update.

Importing this package compiles (or loads from cache) the kernels; the API never imports it.

numba's on-disk cache keys each function on its own source file only: a kernel that inlines a
function from another file would be loaded stale after that file changed. So the cache lives
in a folder named after a hash of every source file the kernels compile from; any change to
them starts a fresh cache. `WOUNDSIM_NUMBA_CACHE` overrides the parent folder.
"""
import hashlib
import os
from pathlib import Path

import numba

_SOLVER = Path(__file__).resolve().parent.parent
_KERNEL_SOURCES = sorted([*(_SOLVER / "kernels").glob("*.py"), *(_SOLVER / "materials").glob("*.py"),
                          *(_SOLVER / "contact").glob("*.py"), *(_SOLVER / "rigid").glob("*.py"),
                          _SOLVER / "erosion.py", _SOLVER / "analysis" / "penetration.py"])


def _source_hash() -> str:
    digest = hashlib.sha256()
    for path in _KERNEL_SOURCES:
        if path.exists():
            digest.update(path.name.encode())
            digest.update(path.read_bytes())
    return digest.hexdigest()[:16]


CACHE_DIR = Path(os.environ.get("WOUNDSIM_NUMBA_CACHE", Path.home() / ".cache" / "woundsim-numba")) / _source_hash()
numba.config.CACHE_DIR = str(CACHE_DIR)

# compile in a child process if the cache is cold, so that this process runs cached code like
# every later one (solver/kernels/warmup.py says why)
from solver.kernels.warmup import ensure_kernels_cached  # noqa: E402

ensure_kernels_cached(CACHE_DIR)
