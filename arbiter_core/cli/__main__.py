import sys

from arbiter_core.cli import main

sys.exit(main())
