"""python3 -m surgsync.audit <clip>: see surgsync.audit.cli."""
import sys

from .cli import main

sys.exit(main())
