"""The config boundary: pydantic models, safe YAML loading, ``--set`` overrides, errors.

Pydantic lives here and in stage ``Config`` classes only; what flows between stages
at run time are the frozen dataclasses of :mod:`tauframe.core.types`.
"""
