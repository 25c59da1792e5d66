"""User modules imported for their side effects (registering scenarios, reward and spawn hooks,
torsos) before a config is validated: the config's ``env.imports`` and the CLIs' ``--import``."""

from __future__ import annotations

import importlib
import importlib.util
import os
import sys
from typing import Iterable, List

from jaxsoccer.util import trace_cache


def import_modules(names: Iterable[str]) -> List[str]:
    """Import each module name (``mypkg.rewards``, found from the current folder too) or ``.py``
    file path; returns the names. A module that fails to import raises ValueError naming it and
    the reason."""
    done = []
    for name in names:
        if not isinstance(name, str) or not name.strip():
            raise ValueError(f"import {name!r}: give a module name (mypkg.rewards) or a .py file path")
        name = name.strip()
        try:
            if name.endswith(".py") or os.sep in name:
                path = os.path.abspath(name)
                if not os.path.isfile(path):
                    raise FileNotFoundError(f"no file {path}")
                mod_name = os.path.splitext(os.path.basename(path))[0]
                if mod_name not in sys.modules or getattr(sys.modules[mod_name], "__file__", None) != path:
                    spec = importlib.util.spec_from_file_location(mod_name, path)
                    module = importlib.util.module_from_spec(spec)
                    sys.modules[mod_name] = module
                    spec.loader.exec_module(module)
                trace_cache.depends_on(path)
            else:
                if os.getcwd() not in sys.path and "" not in sys.path:
                    sys.path.insert(0, os.getcwd())
                trace_cache.depends_on(importlib.import_module(name))
        except Exception as e:  # any failure of user code: name the module and the cause
            raise ValueError(f"import {name!r} failed: {type(e).__name__}: {e}") from e
        done.append(name)
    return done
