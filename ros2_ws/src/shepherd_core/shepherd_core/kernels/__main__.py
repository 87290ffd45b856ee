"""``python -m shepherd_core.kernels --warm``."""

import sys

from shepherd_core.kernels import main

sys.exit(main())
