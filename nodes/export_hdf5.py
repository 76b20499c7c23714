#!/usr/bin/env python3
"""rosrun surgsync export_hdf5.py <clip> [--out FILE]: a raw clip as one HDF5 file (surgsync.clip.hdf5)."""
import sys

from surgsync.clip.hdf5 import main

if __name__ == "__main__":
    sys.exit(main())
