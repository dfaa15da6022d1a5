import sys

from woundsim.cli import main

sys.exit(main())
