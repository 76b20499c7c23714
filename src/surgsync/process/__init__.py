"""Post-collection toolbox: derived modalities under <clip>/preprocess/<stage>/.

Stages (one module each): rectify, reproject, depth, flow, quality. ``pipeline.main`` is the
``process.py`` command line; ``process_clip`` runs stages from Python.
"""
