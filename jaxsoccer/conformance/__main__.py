"""``python -m jaxsoccer.conformance``: see :mod:`jaxsoccer.conformance.cli`."""

import sys

from jaxsoccer.conformance.cli import main

sys.exit(main())
