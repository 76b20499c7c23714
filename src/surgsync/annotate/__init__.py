"""The annotation tool: contact correction, phase/step/gesture labels and clip metadata.

The model (``vocabulary``, ``labels``, ``document``, ``store``, ``prefetch``, ``shortcuts``) is pure
Python and is tested without Qt; ``view`` holds the PyQt5 widgets and imports PyQt5 itself.
"""
