"""``python -m hair.cli``."""

import sys

from hair.cli import main

sys.exit(main())
