"""``python -m sleigh.cli``."""

import sys

from sleigh.cli.app import main

sys.exit(main())
