import os
import sys

# The NumPy references in tests/reference are imported as `reference.*`.
sys.path.insert(0, os.path.dirname(__file__))
# One BLAS thread: the references are small and a busy 2-core machine makes
# threaded BLAS much slower, never faster.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
