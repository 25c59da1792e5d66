"""HFO's own client API over jaxsoccer: ``from jaxsoccer.hfo import *`` gives the HFO constants and
:class:`HFOEnvironment` (:mod:`.facade`). Sits above the env (it builds one); nothing imports it.
"""

from jaxsoccer.hfo.facade import *  # noqa: F401,F403  (HFO's API is a star import: ``from hfo import *``)
from jaxsoccer.hfo.facade import __all__  # noqa: F401
