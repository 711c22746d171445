import sys

from .main import EXIT_INTERRUPTED, main

try:
    code = main()
except KeyboardInterrupt:  # a signal held back by a folder swap, landing as main reports the first
    code = EXIT_INTERRUPTED
sys.exit(code)
