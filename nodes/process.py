#!/usr/bin/env python3
"""rosrun surgsync process.py <clip> [--stages ...]: the post-collection pipeline (surgsync.process)."""
import sys

from surgsync.process.pipeline import main

if __name__ == "__main__":
    sys.exit(main())
