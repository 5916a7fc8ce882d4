"""``python -m sgeval.envs``: statistics of the generated dynamic grids, or one pair drawn.

::

    python -m sgeval.envs --stats 100 --seed 0     (the table in docs/environments.md)
    python -m sgeval.envs --show seed-3            (a pair, with its shortest routes)
"""

from __future__ import annotations

import sys

from sgeval.envs.generate import main

sys.exit(main())
