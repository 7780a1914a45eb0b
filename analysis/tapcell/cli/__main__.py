"""`python -m tapcell.cli ...`: the tapcell command."""

import sys

from . import main

sys.exit(main())
