"""`python -m worker` = `woundsim-worker`."""
import sys

if __name__ == "__main__":            # not on the re-import in spawned solver processes: keep those light
    from worker.main import main
    sys.exit(main())
