"""The per-frame loop: data types, stage protocols, tracking, tau statistics, supervision.

Core knows nothing of files, commands or experiments: it may import only
:mod:`tauframe.errors`, :mod:`tauframe.config.settings` (the core's own parameter
models) and :mod:`tauframe.extend.registry` (to build stages by name).
"""
