"""``python -m jaxsoccer.hfo_server``: HFO's launcher (``bin/HFO``'s flags) serving a jaxsoccer game
to unmodified HFO agent scripts; see :mod:`jaxsoccer.hfo.server`."""

import sys

from jaxsoccer.hfo.server import main

if __name__ == "__main__":
    sys.exit(main())
