"""``python -m bench.controller`` and the ``udrobot-controller`` console script."""
import sys

from bench.controller.app import main

if __name__ == "__main__":
    sys.exit(main())
