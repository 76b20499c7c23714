"""`make demo`'s figures (scripts/demo.sh): what each stage achieved, printed as short lines."""
