"""``python3 -m surgsync.clip <clip>...``: check clips against the raw clip format."""
import sys

from .validate import main

sys.exit(main())
