"""``python -m sgeval.cli``."""

import sys

from sgeval.cli.main import main

sys.exit(main())
