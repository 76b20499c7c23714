"""PyQt5 widgets of the annotation tool (the only part of surgsync.annotate that imports Qt)."""
