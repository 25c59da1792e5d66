import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

# the CLIs turn on JAX's persistent compilation cache; tests call them in-process and stay hermetic
os.environ.setdefault("JAXSOCCER_COMPILATION_CACHE", "0")
# the suite is compile-bound: JAX's "disable most optimizations" (XLA:CPU's LLVM backend at level 0,
# its expensive passes off; the HLO passes, so the fusions and the arithmetic, are unchanged) cuts
# the compile of each env step; set JAX_DISABLE_MOST_OPTIMIZATIONS=0 to test the optimised build
os.environ.setdefault("JAX_DISABLE_MOST_OPTIMIZATIONS", "1")
