import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

# the CLIs turn on JAX's persistent compilation cache; tests call them in-process and stay hermetic
os.environ.setdefault("JAXSOCCER_COMPILATION_CACHE", "0")
