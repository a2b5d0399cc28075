"""PyInstaller entry point: the same as the ``xmodal`` console script."""

import multiprocessing
import sys

from app.main import main

if __name__ == "__main__":
    # the live reconstruction runs in a spawned child process; in a frozen build the child is this executable
    # again, and freeze_support() makes it run the child's work instead of opening another window
    multiprocessing.freeze_support()
    sys.exit(main())
